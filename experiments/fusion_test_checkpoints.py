"""Test saved checkpoints of a finished fusion_det run on its test sessions (experiments/fusion_tables.md, sessions
15–16): the pooled metrics of each, the AP50 / AP of each test session of a group, and the false alarms on test
sessions with no person in view (boxes of score >= 0.3 per frame).

``python experiments/fusion_test_checkpoints.py RUN_DIR STUDENT OUT.json CKPT [CKPT ...] [--group G]``
(a run trained with ``callbacks.checkpoint.save_top_k=-1 "callbacks.checkpoint.filename='ep{epoch}'"`` keeps every
epoch's checkpoint). OUT.json maps each checkpoint's file stem to ``<student>/test/...`` metrics like metrics.json's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import lightning as L
import numpy as np
import torch
from omegaconf import OmegaConf
from torch.utils.data import DataLoader

from radteach.data.fusion_frames import FusionFrames, collate_detection
from radteach.systems.fusion_detection import FusionDetectionSystem
from radteach.tasks.fusion_det import _load_sessions, doppler_frames, load_detector

MIN_SCORE = 0.3  # as the detection figure's boxes


def test(system: FusionDetectionSystem, loader: DataLoader) -> dict[str, float]:
    L.Trainer(logger=False, enable_progress_bar=False, enable_checkpointing=False).test(system, loader, verbose=False)
    return dict(system.last_metrics["test"])


def false_alarms(system: FusionDetectionSystem, loader: DataLoader) -> float:
    """Boxes of score >= MIN_SCORE per frame."""
    counts = []
    with torch.no_grad():
        for batch in loader:
            counts += [int((d["scores"] >= MIN_SCORE).sum()) for d in system.detections(batch)]
    return float(np.mean(counts))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("student")
    parser.add_argument("out", type=Path)
    parser.add_argument("ckpts", type=Path, nargs="+")
    parser.add_argument("--group", help="also AP50 / AP per test session of this group (environment)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = OmegaConf.load(args.run / "config.yaml")
    sessions = _load_sessions(cfg, ("test",))[0]["test"]

    def loader(of: list) -> DataLoader:
        return DataLoader(
            FusionFrames(of, doppler_frames=doppler_frames(cfg)), batch_size=8, collate_fn=collate_detection
        )

    pooled = loader(sessions)
    each = {s.name: loader([s]) for s in sessions}
    results = {}
    for ckpt in args.ckpts:
        system = load_detector(args.run, args.student, checkpoint=ckpt).eval()
        metrics = {f"{args.student}/test/{k}": float(v) for k, v in test(system, pooled).items()}
        print(f"{ckpt}: AP50 {metrics[f'{args.student}/test/AP50']:.3f} AP {metrics[f'{args.student}/test/AP']:.3f}")
        for s in sessions:
            one = each[s.name]
            if not any(len(b) for b in s.boxes):
                alarms = false_alarms(system, one)
                metrics[f"{args.student}/test/{s.name}/false_alarms_per_frame"] = alarms
                print(f"  {s.name}: no person in view, {alarms:.2f} boxes of score >= {MIN_SCORE} a frame")
            elif s.group == args.group:
                m = test(system, one)
                metrics.update({f"{args.student}/test/{s.name}/{k}": float(m[k]) for k in ("AP50", "AP")})
                print(f"  {s.name}: AP50 {m['AP50']:.3f} AP {m['AP']:.3f}")
        results[ckpt.stem] = metrics
    args.out.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
