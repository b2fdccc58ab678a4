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

from radteach.data.fusion_frames import FusionFrames, points_in_boxes
from radteach.eval.detection_figure import detect_items
from radteach.eval.teacher_metrics import box_iou
from radteach.tasks.fusion_det import SPLITS, _load_sessions, doppler_frames, load_detector

MIN_SCORE, MIN_IOU = 0.3, 0.5


def points_inside(boxes: np.ndarray, radar) -> np.ndarray:
    """Radar points (`ProjectedPoints`) inside each box."""
    return points_in_boxes(boxes, radar.col, radar.row).sum(axis=1)


def detections(run: Path, student: str, dataset: FusionFrames, batch: int = 16) -> list[np.ndarray]:
    """Per item the boxes of ``student`` from ``run`` with score >= MIN_SCORE."""
    system = load_detector(run, student)
    out = []
    for start in range(0, len(dataset), batch):
        for d in detect_items(system, dataset, range(start, min(start + batch, len(dataset)))):
            out.append(d["boxes"][d["scores"] >= MIN_SCORE])
    return out


def session_rows(dataset: FusionFrames, dets: dict[str, list[np.ndarray]]) -> dict[str, dict[str, list]]:
    """Per session: box heights, radar points in each box, each detector's best IoU per box, and the count of its
    false positives (``fp_<tag>``)."""
    out: dict[str, dict] = {}
    for n, (k, i) in enumerate(dataset.index):
        s = dataset.sessions[k]
        truth = s.boxes[i][~s.ignore[i]]
        row = out.setdefault(s.name, {"h": [], "pts": [], **{t: [] for t in dets}, **{f"fp_{t}": 0 for t in dets}})
        row["h"] += list(truth[:, 3] - truth[:, 1])
        row["pts"] += list(points_inside(truth, s.radar[i]))
        for tag, per_item in dets.items():
            iou = np.zeros((len(truth) + 1, len(per_item[n]) + 1))  # a zero row and column: max of nothing is 0
            iou[:-1, :-1] = box_iou(truth, per_item[n])
            row[tag] += list(iou[:-1].max(axis=1))
            row[f"fp_{tag}"] += int((iou[:, :-1].max(axis=0) < MIN_IOU).sum())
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
            f"| {r['fp_cam']} / {r['fp_fus']} |"
        )


def split_coverage(sessions: dict[str, list]) -> None:
    print("\n| split | sessions | person boxes | without a radar point |\n|---|---:|---:|---:|")
    for split in SPLITS:
        pts = [
            n
            for s in sessions[split]
            for i in range(len(s))
            for n in points_inside(s.boxes[i][~s.ignore[i]], s.radar[i])
        ]
        print(f"| {split} | {len(sessions[split])} | {len(pts)} | {np.mean(np.array(pts) == 0) if pts else 0:.3f} |")


def main(argv: list[str]) -> None:
    if len(argv) not in (2, 4):
        sys.exit(__doc__)
    fusion_run, camera_run = Path(argv[0]), Path(argv[1])
    fusion, camera = argv[2:4] if len(argv) == 4 else ("rv_yolox", "yolox")
    torch.set_num_threads(1)
    cfg = OmegaConf.load(fusion_run / "config.yaml")
    sessions = _load_sessions(cfg)[0]  # every split once: the test split for detection, all for the coverage
    dataset = FusionFrames(sessions["test"], doppler_frames=doppler_frames(cfg))
    dets = {"fus": detections(fusion_run, fusion, dataset), "cam": detections(camera_run, camera, dataset)}
    print_sessions(session_rows(dataset, dets), fusion, camera)
    split_coverage(sessions)


if __name__ == "__main__":
    main(sys.argv[1:])
