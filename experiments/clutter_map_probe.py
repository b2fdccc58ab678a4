"""How many people the radar sees, and how much clutter, under each static-clutter treatment.

For simulated sessions (with ground truth): the share of true person-frames in the radar's view that have a
radar point within 0.6 m of the person's pelvis on the floor (all of them, and those falling or in an
"unknown" activity, which stand or lie still), the points per frame, and the share of points within 0.6 m
of a person. Variants: the mean over loops removed (`radar.clutter_removal`, the default), nothing removed,
and the running static map (`radar.clutter_map_s` = 2, 5, 10 s).

    python experiments/clutter_map_probe.py SESSION_DIR[,SESSION_DIR...]
"""

import sys

import numpy as np

from radteach.eval.camera_truth import interpolate_joints
from radteach.eval.label_truth import in_radar_view
from radteach.io.session import load_ground_truth, load_session
from radteach.radar.frame_points import capture_points
from radteach.radar.pipeline import RadarSettings
from radteach.sim.skeleton import JOINT

STILL = (2, 3)  # falling, unknown
VARIANTS = {
    "loops": {"clutter_removal": True},
    "none": {"clutter_removal": False},
    **{f"map {tau:g} s": {"clutter_removal": False, "clutter_map_s": tau} for tau in (2.0, 5.0, 10.0)},
}


def main(paths: list[str]) -> None:
    for name, kw in VARIANTS.items():
        n = dict(person_frames=0, hit=0, still=0, still_hit=0, points=0, near=0, frames=0)
        for path in paths:
            s = load_session(path)
            fp = capture_points(s.radar_cfg, s.radar_frames(), s.radar_times, RadarSettings(**kw))
            joints, act = interpolate_joints(load_ground_truth(s), fp.t)
            pelvis = joints[:, :, JOINT["pelvis"], :2]
            present = (act >= 0) & in_radar_view(s, np.nan_to_num(pelvis))
            rot, pos = s.calibration.R_world_radar, np.asarray(s.calibration.radar_pose.position)
            for i in range(len(fp)):
                p = fp.frame(i)
                xy = (np.column_stack([p["x"], p["y"], p["z"]]) @ rot.T + pos)[:, :2]
                n["frames"] += 1
                n["points"] += len(p)
                people = np.flatnonzero(present[i])
                if not len(people):
                    continue
                d = np.linalg.norm(xy[:, None] - pelvis[i, people][None], axis=2)  # [points, people]
                hit = (d < 0.6).any(axis=0)
                still = np.isin(act[i, people], STILL)
                n["person_frames"] += len(people)
                n["hit"] += int(hit.sum())
                n["still"] += int(still.sum())
                n["still_hit"] += int((hit & still).sum())
                n["near"] += int((d.min(axis=1) < 0.6).sum()) if len(p) else 0
        print(
            f"{name:9s} person-frames with a point {n['hit'] / n['person_frames']:.3f} "
            f"(falling/unknown {n['still_hit'] / max(1, n['still']):.3f}), "
            f"points/frame {n['points'] / n['frames']:.1f}, "
            f"share near a person {n['near'] / max(1, n['points']):.3f}",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1].split(","))
