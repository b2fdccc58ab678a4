"""Metrics of the camera teacher's detector and pose estimator against the simulator's camera truth.

- `det_ap50`: COCO-style average precision of person boxes at IoU 0.5. Detections of all frames
  are ranked by score; in each frame a detection takes, greedily in score order, the unmatched truth
  box of highest IoU ≥ 0.5 (true positive); failing that, if it overlaps an *ignored* truth (a
  person too little visible, CameraTruth's ``ignore``) by IoU ≥ 0.5 it is neither a true nor a
  false positive (an ignored truth may absorb several); otherwise it is a false positive. Ignored
  truths are not counted as people to find. AP is the mean, over the 101 recall levels 0, 0.01, …,
  1, of the precision envelope (the highest precision at that recall or more), as in pycocotools.
- `pose_pck`: the percentage of correct keypoints. A keypoint counts when its truth visibility is
  ≥ 1 (in the image, seen or hidden behind someone) and is correct when its pixel error is below
  ``alpha`` × the person's torso diameter: the larger of the distances left shoulder – right hip
  and right shoulder – left hip of the truth (the LSP / FLIC convention; scale-free, so small far
  people count as much as near ones).
- `evaluate_detection_pose`: both over a set of frames through a detector and a pose estimator,
  the pose measured on the detected boxes matched (IoU ≥ 0.5) to non-ignored truths.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from radteach.camera.types import Detections
from radteach.coco import COCO17_NAMES
from radteach.errors import DataFormatError

_LS, _RS, _LH, _RH = (COCO17_NAMES.index(n) for n in ("left_shoulder", "right_shoulder", "left_hip", "right_hip"))
RECALL_LEVELS = np.linspace(0.0, 1.0, 101)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU ``[n, m]`` of boxes ``a [n, 4]`` and ``b [m, 4]`` (x0, y0, x1, y1)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=2)
    area_a = np.prod(np.clip(a[:, 2:] - a[:, :2], 0, None), axis=1)
    area_b = np.prod(np.clip(b[:, 2:] - b[:, :2], 0, None), axis=1)
    union = area_a[:, None] + area_b[None, :] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def match_frame(
    boxes: np.ndarray, scores: np.ndarray, truth: np.ndarray, ignore: np.ndarray, iou_threshold: float = 0.5
) -> np.ndarray:
    """Per detection the index of the truth it is matched to (−1 false positive, −2 matched to an ignored
    truth), by the greedy COCO rule in score order."""
    n = len(boxes)
    result = np.full(n, -1, dtype=np.int64)
    if n == 0 or len(truth) == 0:
        return result
    iou = box_iou(boxes, truth)
    taken = np.zeros(len(truth), dtype=bool)
    ignore = np.asarray(ignore, dtype=bool)
    for d in np.argsort(-np.asarray(scores), kind="stable"):
        cand = np.where(~ignore & ~taken & (iou[d] >= iou_threshold), iou[d], -1.0)
        best = int(np.argmax(cand))
        if cand[best] >= 0:
            result[d] = best
            taken[best] = True
        elif np.any(ignore & (iou[d] >= iou_threshold)):
            result[d] = -2
    return result


def det_ap50(
    pred: Sequence[Detections], truth_boxes: Sequence[np.ndarray], truth_ignore: Sequence[np.ndarray]
) -> float:
    """COCO-style AP at IoU 0.5 over frames (one `Detections`, truth boxes ``[m, 4]`` and ignore
    flags ``[m]`` per frame); NaN when no frame holds a non-ignored truth."""
    if not (len(pred) == len(truth_boxes) == len(truth_ignore)):
        raise DataFormatError(
            f"det_ap50: {len(pred)} predictions, {len(truth_boxes)} truth boxes, {len(truth_ignore)} ignore flags; "
            "expected one of each per frame"
        )
    all_scores, all_tp = [], []
    num_truth = 0
    for det, tb, ti in zip(pred, truth_boxes, truth_ignore, strict=True):
        tb = np.asarray(tb, dtype=np.float64).reshape(-1, 4)
        ti = np.asarray(ti, dtype=bool).reshape(-1)
        num_truth += int(np.count_nonzero(~ti))
        m = match_frame(det.boxes, det.scores, tb, ti)
        counted = m != -2
        all_scores.append(det.scores[counted])
        all_tp.append(m[counted] >= 0)
    if num_truth == 0:
        return float("nan")
    scores = np.concatenate(all_scores) if all_scores else np.zeros(0)
    tp = np.concatenate(all_tp) if all_tp else np.zeros(0, bool)
    order = np.argsort(-scores, kind="mergesort")
    tp = tp[order]
    ctp = np.cumsum(tp)
    cfp = np.cumsum(~tp)
    recall = ctp / num_truth
    precision = ctp / np.maximum(ctp + cfp, 1)
    if len(precision) == 0:
        return 0.0
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    # precision at each recall level: the envelope at the first rank reaching it (0 if never reached)
    idx = np.searchsorted(recall, RECALL_LEVELS, side="left")
    p = np.zeros(len(RECALL_LEVELS))
    reached = idx < len(envelope)
    p[reached] = envelope[idx[reached]]
    return float(np.mean(p))


def torso_diameter(truth: np.ndarray) -> np.ndarray:
    """``[n]`` px: max(|left_shoulder − right_hip|, |right_shoulder − left_hip|) of ``truth [n, 17, ≥2]``."""
    t = np.asarray(truth, dtype=np.float64)
    d1 = np.linalg.norm(t[:, _LS, :2] - t[:, _RH, :2], axis=1)
    d2 = np.linalg.norm(t[:, _RS, :2] - t[:, _LH, :2], axis=1)
    return np.maximum(d1, d2)


def pose_pck(pred: np.ndarray, truth: np.ndarray, alpha: float = 0.2) -> float:
    """Share of truth keypoints with visibility ≥ 1 whose predicted (u, v) lies within ``alpha`` × the torso
    diameter; ``pred [n, 17, ≥2]``, ``truth [n, 17, 3]`` (u, v, visibility). NaN when none counts."""
    pred = np.asarray(pred, dtype=np.float64)
    truth = np.asarray(truth, dtype=np.float64)
    if pred.ndim != 3 or truth.ndim != 3 or pred.shape[:2] != truth.shape[:2] or truth.shape[2] < 3:
        raise DataFormatError(
            f"pose_pck: pred {list(pred.shape)} and truth {list(truth.shape)}, expected [n, 17, 3] each"
        )
    counted = truth[:, :, 2] >= 1
    if not counted.any():
        return float("nan")
    err = np.linalg.norm(pred[:, :, :2] - truth[:, :, :2], axis=2)
    correct = err < alpha * torso_diameter(truth)[:, None]
    return float(np.count_nonzero(correct & counted) / np.count_nonzero(counted))


def evaluate_detection_pose(
    frames: Sequence[np.ndarray] | np.ndarray,
    truth: Any,
    detector: Any,
    pose: Any | None = None,
    batch_size: int = 8,
    alpha: float = 0.2,
) -> dict[str, float]:
    """Run ``detector`` (and ``pose`` on its boxes) over ``frames`` and score them against ``truth``.

    truth: CameraTruth-like (``frame`` indices into ``frames``, ``box``, ``keypoints``, ``ignore``).
    Returns ``det_ap50``, ``pose_pck`` (on detections matched to non-ignored truths), the counts and
    ``fps`` (frames per second of detector + pose, wall clock, this process).
    """
    rows_of: list[list[int]] = [[] for _ in range(len(frames))]
    for r, f in enumerate(np.asarray(truth.frame)):
        rows_of[int(f)].append(r)
    dets: list[Detections] = []
    kps: list[np.ndarray] = []
    t0 = time.perf_counter()
    for start in range(0, len(frames), batch_size):
        batch = [frames[k] for k in range(start, min(start + batch_size, len(frames)))]
        d = detector.detect(batch)
        dets.extend(d)
        if pose is not None:
            kps.extend(pose.estimate(batch, d))
    elapsed = time.perf_counter() - t0
    tb = [truth.box[r] for r in rows_of]
    ti = [truth.ignore[r] for r in rows_of]
    out = {
        "det_ap50": det_ap50(dets, tb, ti),
        "frames": float(len(frames)),
        "truth_people": float(sum(int(np.count_nonzero(~i)) for i in ti)),
        "fps": len(frames) / max(elapsed, 1e-9),
    }
    if pose is not None:
        pred_kp, true_kp = [], []
        for k, rows in enumerate(rows_of):
            if not rows or not len(dets[k]):
                continue
            m = match_frame(dets[k].boxes, dets[k].scores, truth.box[rows], truth.ignore[rows])
            for d in np.flatnonzero(m >= 0):
                pred_kp.append(kps[k][d])
                true_kp.append(truth.keypoints[rows[m[d]]])
        out["pose_matched"] = float(len(pred_kp))
        out["pose_pck"] = pose_pck(np.array(pred_kp), np.array(true_kp), alpha) if pred_kp else float("nan")
    return out
