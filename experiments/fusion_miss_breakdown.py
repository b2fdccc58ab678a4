"""Where a fusion detector gains or loses against camera-only, box by box (experiments/fusion_tables.md, run 11).

``python experiments/fusion_miss_breakdown.py FUSION_RUN CAMERA_RUN [FUSION_STUDENT CAMERA_STUDENT]``
(default rv_yolox, yolox) loads each run's best checkpoint, detects on the fusion run's test sessions (its
config.yaml and cache; simulated or prepared where missing) and prints per test session: person boxes, the
share with no radar point inside, the median box height, each detector's recall (a detection of score >= 0.3
with IoU >= 0.5), the boxes only the camera-only detector finds ("lost") and only the fusion one finds
("gained"), and each detector's false positives. Then, per split of the fusion run, the share of person boxes
without a radar point: a fusion detector trained where every person has points learns to need them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from radteach.data.fusion_frames import FusionFrames
from radteach.eval.detection_figure import detect_items
from radteach.tasks.fusion_det import SPLITS, _load_sessions, doppler_frames, load_detector

MIN_SCORE, MIN_IOU = 0.3, 0.5


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[len(a), len(b)] IoU of x0, y0, x1, y1 boxes."""
    lo, hi = np.maximum(a[:, None, :2], b[None, :, :2]), np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(hi - lo, 0, None), axis=2)
    area = lambda z: np.prod(z[:, 2:] - z[:, :2], axis=1)  # noqa: E731
    return inter / (area(a)[:, None] + area(b)[None, :] - inter)


def points_inside(boxes: np.ndarray, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """Radar points (pixel col, row) inside each box."""
    return np.array([((col >= b[0]) & (col <= b[2]) & (row >= b[1]) & (row <= b[3])).sum() for b in boxes], int)


def detections(run: Path, student: str, dataset: FusionFrames, batch: int = 16) -> list[np.ndarray]:
    """Per item the boxes of ``student`` from ``run`` with score >= MIN_SCORE."""
    system = load_detector(run, student)
    out = []
    for start in range(0, len(dataset), batch):
        for d in detect_items(system, dataset, range(start, min(start + batch, len(dataset)))):
            out.append(d["boxes"][d["scores"] >= MIN_SCORE])
    return out


def session_rows(dataset: FusionFrames, dets: dict[str, list[np.ndarray]]) -> dict[str, dict[str, list]]:
    """Per session: box heights, radar points in each box, each detector's best IoU per box and its false
    positives."""
    out: dict[str, dict[str, list]] = {}
    for n, (k, i) in enumerate(dataset.index):
        s = dataset.sessions[k]
        truth = s.boxes[i][~s.ignore[i]]
        row = out.setdefault(s.name, {"h": [], "pts": [], **{t: [] for t in dets}, **{f"fp_{t}": [0] for t in dets}})
        row["h"] += list(truth[:, 3] - truth[:, 1])
        row["pts"] += list(points_inside(truth, s.radar[i].col, s.radar[i].row))
        for tag, per_item in dets.items():
            iou = box_iou(truth, per_item[n]) if len(truth) and len(per_item[n]) else np.zeros((len(truth), 0))
            row[tag] += list(iou.max(axis=1) if iou.shape[1] else np.zeros(len(truth)))
            row[f"fp_{tag}"][0] += int((iou.max(axis=0) < MIN_IOU).sum() if len(truth) else len(per_item[n]))
    return out


def print_sessions(rows: dict[str, dict[str, list]], fusion: str, camera: str) -> None:
    print(
        f"| test session | boxes | no radar point | median height px | {camera} recall | {fusion} recall "
        f"| lost | gained | false positives {camera} / {fusion} |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, r in sorted(rows.items()):
        cam, fus, pts = np.array(r["cam"]) >= MIN_IOU, np.array(r["fus"]) >= MIN_IOU, np.array(r["pts"])
        print(
            f"| {name} | {len(pts)} | {(pts == 0).mean():.3f} | {np.median(r['h']):.0f} | {cam.mean():.3f} "
            f"| {fus.mean():.3f} | {(cam & ~fus).sum()} | {(fus & ~cam).sum()} "
            f"| {r['fp_cam'][0]} / {r['fp_fus'][0]} |"
        )


def split_coverage(cfg) -> None:
    print("\n| split | sessions | person boxes | without a radar point |\n|---|---:|---:|---:|")
    for split in SPLITS:
        sessions = _load_sessions(cfg, (split,))[0][split]
        pts = [
            n
            for s in sessions
            for i in range(len(s))
            for n in points_inside(s.boxes[i][~s.ignore[i]], s.radar[i].col, s.radar[i].row)
        ]
        print(f"| {split} | {len(sessions)} | {len(pts)} | {np.mean(np.array(pts) == 0) if pts else 0:.3f} |")


def main(argv: list[str]) -> None:
    if len(argv) not in (2, 4):
        sys.exit(__doc__)
    fusion_run, camera_run = Path(argv[0]), Path(argv[1])
    fusion, camera = argv[2:4] if len(argv) == 4 else ("rv_yolox", "yolox")
    torch.set_num_threads(1)
    cfg = OmegaConf.load(fusion_run / "config.yaml")
    dataset = FusionFrames(_load_sessions(cfg, ("test",))[0]["test"], doppler_frames=doppler_frames(cfg))
    dets = {"fus": detections(fusion_run, fusion, dataset), "cam": detections(camera_run, camera, dataset)}
    print_sessions(session_rows(dataset, dets), fusion, camera)
    split_coverage(cfg)


if __name__ == "__main__":
    main(sys.argv[1:])
