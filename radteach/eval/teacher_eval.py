"""Measure a camera teacher on simulated sessions against their ground truth.

Per session, the teacher runs as it would on a real recording; a frame hook keeps its raw
detections and poses. Then, per frame, truth and predictions are matched greedily by IoU ≥ 0.5:
detections give AP50 (`teacher_metrics.det_ap50`), the poses of matched detections give PCK@0.2
(`teacher_metrics.pose_pck`), and the tracked rows of `CameraTracks` give the activity accuracy
and the ground-position error of the teacher's output.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from radteach.camera.teacher import Teacher
from radteach.camera.types import COCO17_EDGES, CameraTracks, Detections
from radteach.eval.camera_truth import CameraTruth
from radteach.eval.teacher_metrics import box_iou, det_ap50, pose_pck
from radteach.io.session import Session


def greedy_match(iou: np.ndarray, threshold: float = 0.5) -> list[tuple[int, int]]:
    """Pairs (row, column) taken in order of decreasing IoU, each row and column once, IoU ≥ threshold."""
    pairs = []
    if iou.size == 0:
        return pairs
    used_r, used_c = set(), set()
    for flat in np.argsort(-iou, axis=None, kind="stable"):
        r, c = np.unravel_index(flat, iou.shape)
        if iou[r, c] < threshold:
            break
        if r in used_r or c in used_c:
            continue
        used_r.add(r)
        used_c.add(c)
        pairs.append((int(r), int(c)))
    return pairs


@dataclass
class SessionResult:
    """What one session contributed to the teacher's metrics."""

    detections: list[Detections] = field(default_factory=list)
    truth_boxes: list[np.ndarray] = field(default_factory=list)
    truth_ignore: list[np.ndarray] = field(default_factory=list)
    pose_pred: list[np.ndarray] = field(default_factory=list)
    pose_true: list[np.ndarray] = field(default_factory=list)
    act_pred: list[int] = field(default_factory=list)
    act_true: list[int] = field(default_factory=list)
    ground_error_m: list[float] = field(default_factory=list)
    truth_people_frames: int = 0
    examples: list[np.ndarray] = field(default_factory=list)


def draw_frame(img: np.ndarray, det: Detections, kp: np.ndarray, truth_boxes: np.ndarray) -> np.ndarray:
    """A copy of ``img`` (2× size) with truth boxes (blue), detections (green) and skeletons (red)."""
    out = cv2.resize(img, None, fx=2, fy=2, interpolation=cv2.INTER_LINEAR)
    for b in truth_boxes:
        cv2.rectangle(out, tuple(int(2 * v) for v in b[:2]), tuple(int(2 * v) for v in b[2:]), (255, 80, 0), 1)
    for b, s, k in zip(det.boxes, det.scores, kp, strict=True):
        cv2.rectangle(out, tuple(int(2 * v) for v in b[:2]), tuple(int(2 * v) for v in b[2:]), (0, 200, 0), 2)
        cv2.putText(out, f"{s:.2f}", (int(2 * b[0]), int(2 * b[1]) - 3), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 200, 0))
        for a, c in COCO17_EDGES:
            if k[a, 2] > 0.2 and k[c, 2] > 0.2:
                cv2.line(
                    out, (int(2 * k[a, 0]), int(2 * k[a, 1])), (int(2 * k[c, 0]), int(2 * k[c, 1])), (0, 0, 255), 2
                )
    return out


def evaluate_session(
    teacher: Teacher,
    session: Session,
    truth: CameraTruth,
    example_frames: tuple[int, ...] = (),
    stop: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[SessionResult, CameraTracks]:
    """Run ``teacher`` on ``session`` and collect what its metrics need (see the module docstring)."""
    res = SessionResult()

    def hook(index: int, t: float, img: np.ndarray, det: Detections, kp: np.ndarray) -> None:
        rows = truth.rows_of_frame(index)
        res.detections.append(det)
        res.truth_boxes.append(truth.box[rows])
        res.truth_ignore.append(truth.ignore[rows])
        keep = rows[~truth.ignore[rows]]
        for r, c in greedy_match(box_iou(truth.box[keep], det.boxes)):
            res.pose_pred.append(kp[c])
            res.pose_true.append(truth.keypoints[keep[r]])
        if index in example_frames:
            res.examples.append(draw_frame(img, det, kp, truth.box[rows]))

    tracks = teacher.run(session, progress=progress, on_frame=hook, stop=stop)
    counted = ~truth.ignore if stop is None else ~truth.ignore & (truth.frame < stop)
    res.truth_people_frames += int(counted.sum())
    for r, c in match_tracks(tracks, truth, stop):
        res.act_true.append(int(truth.activity[r]))
        res.act_pred.append(int(tracks.activity[c]))
        res.ground_error_m.append(float(np.linalg.norm(tracks.ground[c] - truth.ground[r])))
    return res, tracks


def match_tracks(tracks: CameraTracks, truth: CameraTruth, stop: int | None = None) -> np.ndarray:
    """int64 [M, 2]: (truth row, track row) pairs, frame by frame (`greedy_match` at IoU 0.5) over the
    truth's non-ignored people in frames ``< stop`` (all by default)."""
    pairs = []
    frames = np.unique(truth.frame if stop is None else truth.frame[truth.frame < stop])
    for frame in frames:
        rows = truth.rows_of_frame(frame)
        rows = rows[~truth.ignore[rows]]
        pred = np.flatnonzero(tracks.frame == frame)
        pairs += [(rows[r], pred[c]) for r, c in greedy_match(box_iou(truth.box[rows], tracks.box[pred]))]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def summarise(results: list[SessionResult], num_classes: int) -> tuple[dict[str, float], np.ndarray]:
    """metrics.json keys (``teacher/det_ap50``, ``teacher/pose_pck``, ``teacher/act_acc``, ...) and the
    activity confusion matrix ``[true, predicted]``."""
    dets = [d for r in results for d in r.detections]
    boxes = [b for r in results for b in r.truth_boxes]
    ignore = [i for r in results for i in r.truth_ignore]
    pred = np.array([p for r in results for p in r.act_pred], dtype=np.int64)
    true = np.array([p for r in results for p in r.act_true], dtype=np.int64)
    confusion = np.zeros((num_classes, num_classes), dtype=np.int64)
    np.add.at(confusion, (true, pred), 1)
    pose_p = [p for r in results for p in r.pose_pred]
    pose_t = [p for r in results for p in r.pose_true]
    ground = np.array([g for r in results for g in r.ground_error_m])
    people = sum(r.truth_people_frames for r in results)
    metrics = {
        "teacher/det_ap50": float(det_ap50(dets, boxes, ignore)),
        "teacher/pose_pck": float(pose_pck(np.array(pose_p), np.array(pose_t))) if pose_p else 0.0,
        "teacher/act_acc": float(np.mean(pred == true)) if len(true) else 0.0,
        "teacher/coverage": len(true) / people if people else 0.0,
        "teacher/ground_error_median_m": float(np.median(ground)) if len(ground) else float("nan"),
        "teacher/frames": float(len(dets)),
        "teacher/person_frames": float(people),
    }
    return metrics, confusion
