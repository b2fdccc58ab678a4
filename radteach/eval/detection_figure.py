"""A figure of test frames with two detectors' boxes side by side (camera-only against fusion).

Per frame one row of panels: the camera image with the first detector's boxes, the same image with
the second's, and the radar pseudo-image the fusion detector read (its depth / velocity / SNR channels
as RGB). Ground-truth boxes are drawn thin in green (grey where flagged ``ignore``), detections at or
above ``min_score`` in the detector's colour with their score. Dark frames are shown brightened by a
display gain (written on the panel): the detectors saw the raw image; only the figure is brightened.

Which frames: those of one result group (e.g. an environment) with at least one ground-truth box,
evenly spaced; ``group=None`` picks the darkest group of the dataset (lowest mean pixel value), so the
figure shows the frames where the camera has least light without naming an environment.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from radteach.data.fusion_frames import FusionFrames, collate_detection
from radteach.errors import ConfigError

COLOURS = ((40, 40, 255), (255, 200, 0), (0, 200, 255))
"""BGR of the first, second (third) detector's boxes: red, cyan, orange."""
TRUTH, IGNORED = (0, 220, 0), (150, 150, 150)


def group_indices(dataset: FusionFrames) -> dict[str, list[int]]:
    """The dataset's item indices per result group."""
    out: dict[str, list[int]] = {}
    for n, (k, _) in enumerate(dataset.index):
        out.setdefault(dataset.sessions[k].group, []).append(n)
    return out


def darkest_group(dataset: FusionFrames) -> str:
    """The group whose camera frames have the lowest mean pixel value."""
    means: dict[str, list[float]] = {}
    for s in dataset.sessions:
        means.setdefault(s.group, []).append(float(s.frames.mean()))
    return min(means, key=lambda g: float(np.mean(means[g])))


def pick_frames(dataset: FusionFrames, group: str | None = None, frames: int = 4) -> tuple[str, list[int]]:
    """``frames`` evenly spaced items of ``group`` (default `darkest_group`) that have a ground-truth box."""
    group = darkest_group(dataset) if group is None else group
    by_group = group_indices(dataset)
    if group not in by_group:
        raise ConfigError(f"detection figure: group {group!r} is not in the data, expected one of {sorted(by_group)}")
    with_box = [n for n in by_group[group] if len(dataset.sessions[dataset.index[n][0]].boxes[dataset.index[n][1]])]
    pool = with_box or by_group[group]
    k = max(1, min(int(frames), len(pool)))
    return group, [pool[int(i)] for i in np.linspace(0, len(pool) - 1, k + 2)[1:-1].round()]


@torch.no_grad()
def detect_items(system: Any, dataset: FusionFrames, indices: Sequence[int]) -> list[dict[str, np.ndarray]]:
    """Per item the boxes, scores and labels of ``system.detections`` (eval mode, restored after)."""
    batch = collate_detection([dataset[n] for n in indices])
    was_training = system.training
    system.eval()
    device = next(system.parameters()).device
    moved = {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}
    try:
        dets = system.detections(moved)
    finally:
        system.train(was_training)
    return [{k: v.detach().cpu().numpy() for k, v in d.items()} for d in dets]


def display_gain(images: Sequence[np.ndarray], max_gain: float = 32.0) -> float:
    """Brightening that maps the 99th percentile of uint8 ``images`` to 230, between 1 and ``max_gain``."""
    p99 = float(np.percentile(np.concatenate([im.reshape(-1) for im in images]), 99))
    return float(np.clip(230.0 / max(p99, 1.0), 1.0, max_gain))


def _label(img: np.ndarray, text: str, y: int = 12) -> None:
    cv2.putText(img, text, (3, y), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(img, text, (3, y), cv2.FONT_HERSHEY_SIMPLEX, 0.36, (255, 255, 255), 1, cv2.LINE_AA)


def _boxes(img: np.ndarray, boxes: np.ndarray, colour: tuple[int, int, int], scores: np.ndarray | None = None) -> None:
    for k, b in enumerate(np.asarray(boxes).reshape(-1, 4).round().astype(int)):
        cv2.rectangle(img, (b[0], b[1]), (b[2], b[3]), colour, 1)
        if scores is not None:
            cv2.putText(
                img, f"{scores[k]:.2f}", (b[0], max(b[1] - 2, 8)), cv2.FONT_HERSHEY_SIMPLEX, 0.3, colour, 1, cv2.LINE_AA
            )


def detection_figure(
    dataset: FusionFrames,
    indices: Sequence[int],
    detections: Mapping[str, Sequence[Mapping[str, np.ndarray]]],
    min_score: float = 0.3,
    gain: float | None = None,
) -> np.ndarray:
    """uint8 BGR image: per item of ``indices`` a row (one panel per detector of ``detections`` — name →
    per item ``boxes`` / ``scores`` — then the radar pseudo-image); ``gain``: display brightening
    (default `display_gain`)."""
    if not indices:
        raise ConfigError("detection figure: no frames given, expected at least one")
    items = [dataset[n] for n in indices]
    cams = [
        np.ascontiguousarray((it["image"].numpy().transpose(1, 2, 0)[..., ::-1] * 255).round().astype(np.uint8))
        for it in items
    ]
    gain = display_gain(cams) if gain is None else float(gain)
    rows = []
    for r, (it, cam) in enumerate(zip(items, cams, strict=True)):
        shown = np.clip(cam.astype(np.float32) * gain, 0, 255).astype(np.uint8)
        truth, ignore = it["boxes"].numpy(), it["ignore"].numpy().astype(bool)
        meta = it["meta"]
        panels = []
        for d, (name, dets) in enumerate(detections.items()):
            p = shown.copy()
            _boxes(p, truth[~ignore], TRUTH)
            _boxes(p, truth[ignore], IGNORED)
            keep = np.asarray(dets[r]["scores"]) >= min_score
            _boxes(
                p, np.asarray(dets[r]["boxes"])[keep], COLOURS[d % len(COLOURS)], np.asarray(dets[r]["scores"])[keep]
            )
            _label(p, f"{name}: {int(keep.sum())} boxes >= {min_score:g}")
            note = f"frame {meta['frame']}" + (f", image shown x{gain:.1f}" if gain != 1 else "")
            _label(p, note, p.shape[0] - 6)
            panels.append(p)
        radar = np.ascontiguousarray((it["radar_image"].numpy().transpose(1, 2, 0)[..., ::-1] * 255).astype(np.uint8))
        _boxes(radar, truth[~ignore], TRUTH)
        _label(radar, f"radar image: {len(it['radar_points'])} points (R depth, G vel., B SNR)")
        _label(radar, str(meta["session"]), radar.shape[0] - 6)
        panels.append(radar)
        rows.append(np.hstack(panels))
        rows.append(np.full((2, rows[-1].shape[1], 3), 255, np.uint8))
    return np.vstack(rows[:-1])


def save_detection_figure(
    systems: Mapping[str, Any],
    dataset: FusionFrames,
    path: Path,
    group: str | None = None,
    frames: int = 4,
    min_score: float = 0.3,
) -> dict[str, Any]:
    """Pick frames (`pick_frames`), run every system of ``systems`` (name → `FusionDetectionSystem`) on them,
    and write `detection_figure` as a PNG at ``path``. Returns the group, the frames and the gain."""
    group, indices = pick_frames(dataset, group, frames)
    detections = {name: detect_items(system, dataset, indices) for name, system in systems.items()}
    cams = [dataset.sessions[dataset.index[n][0]].frames[dataset.index[n][1]] for n in indices]
    gain = display_gain(cams)
    image = detection_figure(dataset, indices, detections, min_score, gain)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise OSError(f"{path}: OpenCV could not write the PNG")
    return {"group": group, "indices": list(indices), "gain": gain, "path": str(path)}
