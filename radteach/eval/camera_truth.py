"""What the camera truly saw in a simulated session: per camera frame and person, the box, COCO-17
keypoints, activity and floor position, from the simulator's ground truth and the calibration.

Only evaluation and the training of the synthetic teacher (on its own training sessions) use this;
the teacher itself never does. Joints are interpolated linearly from the ground-truth rate to the
camera's frame times (reference clock) and projected with the session's calibration.

Box: the extent of the projected joints, each padded by the projected radius of the thickest body
segment at it (the renderer's capsules), clipped to the image. Keypoint visibility follows COCO:
2 visible, 1 in the image but hidden behind another person (from the renderer's label map), 0 out of
the image. ``ignore`` marks people too little visible to be expected of a detector (fewer than
``min_visible_px`` own pixels in view, or most of the body out of the image): AP neither rewards nor
punishes detections of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radteach.io.session import GroundTruth, Session
from radteach.sim import skeleton
from radteach.sim.camera import body_label_map
from radteach.sim.session_writer import camera_model

_SEG_A = np.array([a for a, _ in skeleton.SEGMENT_JOINTS])
_SEG_B = np.array([b for _, b in skeleton.SEGMENT_JOINTS])
_SEG_R = np.array([s.radius_m for s in skeleton.SEGMENTS])
# Per joint: the radius of the thickest segment that ends at it (0.05 m where none does).
JOINT_RADIUS_M = np.full(skeleton.NUM_JOINTS, 0.05)
for _j in range(skeleton.NUM_JOINTS):
    _r = _SEG_R[(_SEG_A == _j) | (_SEG_B == _j)]
    if _r.size:
        JOINT_RADIUS_M[_j] = _r.max()


@dataclass
class CameraTruth:
    """One row per (camera frame, person present).

    frame: int64 [N]; t: float64 [N] reference clock (s); person_id: int64 [N].
    box: float32 [N, 4] x0, y0, x1, y1 (px, clipped to the image).
    keypoints: float32 [N, 17, 3] u, v (px, unclipped) and COCO visibility 0/1/2.
    activity: int64 [N], index into ``activities``.
    ground: float64 [N, 2], world x, y of the pelvis (m).
    visible_px: int64 [N], pixels where this person is the nearest surface.
    ignore: bool [N], too little visible to count for or against a detector.
    activities: the class names.
    """

    frame: np.ndarray
    t: np.ndarray
    person_id: np.ndarray
    box: np.ndarray
    keypoints: np.ndarray
    activity: np.ndarray
    ground: np.ndarray
    visible_px: np.ndarray
    ignore: np.ndarray
    activities: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.frame)

    def rows_of_frame(self, frame: int) -> np.ndarray:
        return np.flatnonzero(self.frame == frame)


def interpolate_joints(gt: GroundTruth, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joints ``float64 [F, P, J, 3]`` (NaN where absent) and activity ``int64 [F, P]`` (−1) at ``times``."""
    times = np.asarray(times, dtype=np.float64)
    i1 = np.clip(np.searchsorted(gt.t, times), 1, len(gt.t) - 1)
    i0 = i1 - 1
    w = np.clip((times - gt.t[i0]) / (gt.t[i1] - gt.t[i0]), 0.0, 1.0)[:, None, None, None]
    j = gt.joints.astype(np.float64)
    joints = (1 - w) * j[i0] + w * j[i1]
    outside = (times < gt.t[0]) | (times > gt.t[-1])
    joints[outside] = np.nan
    nearest = np.where(w[:, 0, 0, 0] < 0.5, i0, i1)
    activity = gt.activity[nearest].copy()
    activity[outside] = -1
    activity[~np.all(np.isfinite(joints), axis=(2, 3))] = -1
    return joints, activity


def camera_truth(
    session: Session,
    gt: GroundTruth,
    frames: np.ndarray | None = None,
    min_visible_px: int = 40,
    min_in_image: float = 0.5,
) -> CameraTruth:
    """The ground truth of ``frames`` (default all) of ``session`` as the camera saw it."""
    calib = session.calibration
    width, height = session.camera_size
    frames = np.arange(session.num_camera_frames) if frames is None else np.asarray(frames, dtype=np.int64)
    joints_all, act_all = interpolate_joints(gt, session.camera_times[frames])
    cam = camera_model(calib)
    f_px = 0.5 * (calib.K[0, 0] + calib.K[1, 1])
    rows: dict[str, list] = {k: [] for k in ("frame", "t", "pid", "box", "kp", "act", "ground", "vis", "ignore")}
    for k, frame in enumerate(frames):
        present = np.flatnonzero(act_all[k] >= 0)
        if present.size == 0:
            continue
        joints = joints_all[k, present]  # [p, J, 3]
        labels = body_label_map(cam, joints)
        pc = calib.world_to_camera(joints)  # [p, J, 3]
        uv = calib.project(pc)
        for i, p in enumerate(present):
            z = pc[i, :, 2]
            if np.any(~np.isfinite(uv[i])) or np.any(z <= 0.05):
                continue  # partly behind the camera: not a person the camera sees whole
            pad = f_px * JOINT_RADIUS_M / z
            lo = (uv[i] - pad[:, None]).min(axis=0)
            hi = (uv[i] + pad[:, None]).max(axis=0)
            full_area = float(np.prod(hi - lo))
            box = np.array([max(lo[0], 0), max(lo[1], 0), min(hi[0], width), min(hi[1], height)])
            if box[2] <= box[0] or box[3] <= box[1]:
                continue
            in_image = float(np.prod(box[2:] - box[:2])) / max(full_area, 1e-9)
            visible = int(np.count_nonzero(labels == i))
            kp_uv = uv[i, :17]
            inside = (kp_uv[:, 0] >= 0) & (kp_uv[:, 0] < width) & (kp_uv[:, 1] >= 0) & (kp_uv[:, 1] < height)
            vis = np.where(inside, 2, 0)
            ku = np.clip(np.round(kp_uv).astype(int), [0, 0], [width - 1, height - 1])
            hidden = inside & (labels[ku[:, 1], ku[:, 0]] >= 0) & (labels[ku[:, 1], ku[:, 0]] != i)
            vis[hidden] = 1
            rows["frame"].append(frame)
            rows["t"].append(session.camera_times[frame])
            rows["pid"].append(gt.person_id[p])
            rows["box"].append(box)
            rows["kp"].append(np.column_stack([kp_uv, vis]))
            rows["act"].append(act_all[k, p])
            rows["ground"].append(joints[i, skeleton.JOINT["pelvis"], :2])
            rows["vis"].append(visible)
            rows["ignore"].append(visible < min_visible_px or in_image < min_in_image)
    n = len(rows["frame"])
    return CameraTruth(
        frame=np.asarray(rows["frame"], dtype=np.int64),
        t=np.asarray(rows["t"], dtype=np.float64),
        person_id=np.asarray(rows["pid"], dtype=np.int64),
        box=np.asarray(rows["box"], dtype=np.float32).reshape(n, 4),
        keypoints=np.asarray(rows["kp"], dtype=np.float32).reshape(n, 17, 3),
        activity=np.asarray(rows["act"], dtype=np.int64),
        ground=np.asarray(rows["ground"], dtype=np.float64).reshape(n, 2),
        visible_px=np.asarray(rows["vis"], dtype=np.int64),
        ignore=np.asarray(rows["ignore"], dtype=bool),
        activities=tuple(gt.activities),
    )
