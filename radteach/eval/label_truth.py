"""Ground truth for radar track frames and camera tracks, and the labeler's metrics against it.

Only evaluation uses this. A radar track row belongs to the person whose pelvis, on the floor, is
nearest to the track's position at that time, within ``max_distance_m``; a camera track row to the
true person whose box it overlaps best (IoU ≥ 0.5, `teacher_eval.greedy_match`).

Metrics (`label_metrics`):
- ``assoc_precision``: share of labeled radar rows whose camera track shows the same person;
- ``assoc_recall``: share of radar rows that could have been labeled (their person is also in a
  camera track at that time) that were labeled with a camera track of that person;
- ``label_acc``: share of labeled radar rows whose label is their person's true activity;
- ``coverage``: share of true person × radar frame pairs in the radar's view (present, within the
  field of view and range) that got a labeled radar row of that person.
"""

from __future__ import annotations

import numpy as np

from radteach.camera.types import CameraTracks
from radteach.eval.camera_truth import CameraTruth, interpolate_joints
from radteach.eval.teacher_eval import greedy_match
from radteach.eval.teacher_metrics import box_iou
from radteach.io.session import GroundTruth, Session
from radteach.sim.skeleton import JOINT

PELVIS = JOINT["pelvis"]


def radar_rows_truth(
    t: np.ndarray, xy: np.ndarray, gt: GroundTruth, max_distance_m: float = 0.6
) -> tuple[np.ndarray, np.ndarray]:
    """Per radar row (times ``t [N]``, world positions ``xy [N, 2]``): (person id, activity), −1 for none."""
    joints, activity = interpolate_joints(gt, t)
    pelvis = joints[:, :, PELVIS, :2]  # [N, P, 2]
    d = np.linalg.norm(pelvis - np.asarray(xy)[:, None, :], axis=-1)
    d = np.where(np.isfinite(d), d, np.inf)
    best = np.argmin(d, axis=1) if d.shape[1] else np.zeros(len(t), dtype=np.int64)
    ok = d[np.arange(len(t)), best] <= max_distance_m if d.shape[1] else np.zeros(len(t), bool)
    person = np.where(ok, gt.person_id[best] if d.shape[1] else -1, -1)
    act = np.where(ok, activity[np.arange(len(t)), best] if d.shape[1] else -1, -1)
    return person.astype(np.int64), act.astype(np.int64)


def camera_rows_person(tracks: CameraTracks, truth: CameraTruth) -> np.ndarray:
    """Per camera track row: the true person id it shows, −1 for none."""
    person = np.full(len(tracks), -1, dtype=np.int64)
    for frame in np.unique(tracks.frame):
        pred = np.flatnonzero(tracks.frame == frame)
        rows = truth.rows_of_frame(frame)
        for r, c in greedy_match(box_iou(truth.box[rows], tracks.box[pred])):
            person[pred[c]] = truth.person_id[rows[r]]
    return person


def in_radar_view(session: Session, xy_world: np.ndarray, fov_deg: float = 60.0) -> np.ndarray:
    """bool [...]: floor points within ±``fov_deg`` of the boresight and the cfg's maximum range."""
    calib = session.calibration
    p = np.concatenate([np.asarray(xy_world, dtype=np.float64), np.zeros((*np.shape(xy_world)[:-1], 1))], axis=-1)
    r = calib.world_to_radar(p)
    rng = np.hypot(r[..., 0], r[..., 1])
    az = np.degrees(np.arctan2(r[..., 0], r[..., 1]))
    return (np.abs(az) <= fov_deg) & (rng <= session.radar_cfg.max_range_m) & (r[..., 1] > 0)


def label_metrics(
    session: Session,
    gt: GroundTruth,
    radar_t: np.ndarray,
    radar_frame: np.ndarray,
    radar_xy: np.ndarray,
    labeled: np.ndarray,
    label: np.ndarray,
    camera_track: np.ndarray,
    tracks: CameraTracks,
    truth: CameraTruth,
) -> dict[str, float]:
    """Counts for the metrics of the module docstring, from one session (sum them over sessions).

    radar_*: all radar track rows; labeled: bool per row; label, camera_track: per row (any value
    where not labeled).
    """
    person, act = radar_rows_truth(radar_t, radar_xy, gt)
    cam_person = camera_rows_person(tracks, truth)

    def cam_person_at(track_id: int, t: float) -> int:
        rows = np.flatnonzero(tracks.track_id == track_id)
        if rows.size == 0:
            return -1
        return int(cam_person[rows[np.argmin(np.abs(tracks.t[rows] - t))]])

    dt = np.median(np.diff(session.camera_times)) if session.num_camera_frames > 1 else 0.1
    out = {"labeled": 0, "assoc_correct": 0, "label_correct": 0, "possible": 0, "possible_hit": 0}
    for i in range(len(radar_t)):
        near = np.abs(tracks.t - radar_t[i]) <= dt
        people_here = set(cam_person[near][cam_person[near] >= 0].tolist())
        possible = person[i] >= 0 and person[i] in people_here
        same = bool(labeled[i]) and person[i] >= 0 and cam_person_at(int(camera_track[i]), radar_t[i]) == person[i]
        if labeled[i]:
            out["labeled"] += 1
            out["assoc_correct"] += int(same)
            out["label_correct"] += int(act[i] >= 0 and label[i] == act[i])
        if possible:
            out["possible"] += 1
            out["possible_hit"] += int(same)
    # Coverage over true person x radar frame pairs in view.
    joints, activity = interpolate_joints(gt, session.radar_times)
    pelvis = joints[:, :, PELVIS, :2]
    present = (activity >= 0) & in_radar_view(session, np.nan_to_num(pelvis))
    covered = set(
        zip(radar_frame[labeled & (person >= 0)].tolist(), person[labeled & (person >= 0)].tolist(), strict=True)
    )
    pid = gt.person_id
    out["in_view"] = int(present.sum())
    out["covered"] = sum((int(f), int(pid[p])) in covered for f, p in zip(*np.nonzero(present), strict=True))
    return {k: float(v) for k, v in out.items()}


def summarise_label_counts(counts: list[dict[str, float]], prefix: str = "label") -> dict[str, float]:
    """The four metrics from summed per-session counts."""
    tot = {k: sum(c[k] for c in counts) for k in counts[0]} if counts else {}

    def ratio(a: str, b: str) -> float:
        return tot[a] / tot[b] if tot.get(b) else 0.0

    return {
        f"{prefix}/assoc_precision": ratio("assoc_correct", "labeled"),
        f"{prefix}/assoc_recall": ratio("possible_hit", "possible"),
        f"{prefix}/label_acc": ratio("label_correct", "labeled"),
        f"{prefix}/coverage": ratio("covered", "in_view"),
        f"{prefix}/labeled_rows": tot.get("labeled", 0.0),
    }
