"""`radteach evaluate-teacher env=<env>`: the camera teacher against the simulator's ground truth.

Writes into the run folder: ``metrics.json`` (``teacher/det_ap50``, ``teacher/pose_pck``,
``teacher/act_acc``, coverage, median ground-position error), ``confusion_activity.png``, a few
frames with truth boxes (blue), detections (green) and skeletons (red), and the resolved config.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from radteach.config import run_hydra_task
from radteach.tasks.common import build_teacher, simulated_sessions
from radteach.tasks.train import run_folder


def evaluate_teacher(cfg: DictConfig, progress: bool = True) -> dict[str, float]:
    """The task function: composed config in, metrics out (also written to metrics.json)."""
    from rich.progress import Progress

    from radteach.eval.camera_truth import camera_truth
    from radteach.eval.figures import save_confusion
    from radteach.eval.teacher_eval import evaluate_session, summarise
    from radteach.io.session import load_ground_truth, load_session

    out = run_folder(cfg)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    teacher = build_teacher(cfg.teacher)
    paths = simulated_sessions(cfg, list(cfg.seeds), progress=progress)
    stop = int(cfg.max_frames) if cfg.get("max_frames") else None
    results = []
    with Progress(disable=not progress) as bar:
        for k, path in enumerate(paths):
            session = load_session(path)
            n = session.num_camera_frames if stop is None else min(stop, session.num_camera_frames)
            task = bar.add_task(f"teacher {session.name}", total=n)
            examples = tuple(np.linspace(0, n - 1, int(cfg.examples) + 2)[1:-1].astype(int)) if k == 0 else ()
            truth = camera_truth(session, load_ground_truth(session), frames=np.arange(n))
            res, _ = evaluate_session(
                teacher,
                session,
                truth,
                examples,
                stop=stop,
                progress=lambda done, total, t=task: bar.update(t, completed=done),
            )
            results.append(res)
    classes = tuple(teacher.activity.classes)
    metrics, confusion = summarise(results, len(classes))
    save_confusion(confusion, classes, out / "confusion_activity.png", title="camera teacher activity")
    for i, img in enumerate(results[0].examples if results else []):
        cv2.imwrite(str(out / f"example_{i}.png"), img)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True))
    if progress:
        for key, value in metrics.items():
            print(f"{key:32s} {value:.4f}")
    return metrics


def main(argv: list[str]) -> int:
    return run_hydra_task("evaluate_teacher", evaluate_teacher, argv)
