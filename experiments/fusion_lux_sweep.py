"""How dark must the room be before fusion pays? Finished fusion_det runs tested on their own test scenes of one
environment re-rendered at other illuminances (experiments/fusion_tables.md, session 19).

``python experiments/fusion_lux_sweep.py OUT.json RUN:STUDENT[:CKPT] [...] --lux 0.1 0.2 0.5 1 2
[--env indoor_dark] [--png FILE]`` (CKPT: default ``RUN/STUDENT/checkpoints/best.ckpt``)

Only the environment's ``lux`` changes: the scenes (people, paths, room) are those of each run's test seeds and the
radar data are the same at every light level (the simulator's radar does not depend on light), so a change in AP
is the camera image's alone. Runs of one draw share test seeds; runs of several draws may be mixed. OUT.json maps
each run's spec to ``{lux: {"AP50": .., "AP": ..}}``; ``--png`` plots AP50 against lux, the mean over the runs of
each student with the runs as dots.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import lightning as L
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from radteach.config import config_dir, to_settings
from radteach.data.fusion_frames import DetectionTargets, FusionFrames, collate_detection, load_fusion_session
from radteach.data.radar_image import RadarImageSettings
from radteach.eval.camera_truth import camera_truth
from radteach.io.session import load_ground_truth, load_session
from radteach.radar.frame_points import FramePoints
from radteach.systems.fusion_detection import FusionDetectionSystem
from radteach.tasks.common import simulated_sessions
from radteach.tasks.fusion_det import doppler_frames, load_detector, proposal_settings, session_seeds
from radteach.tasks.prepare_points import prepare_points


def test_sessions(cfg: DictConfig, env: DictConfig) -> list:
    """The run's test scenes in ``env`` as `FusionSession`s (simulated and prepared into the run's cache)."""
    fd = cfg.fusion_det
    seeds = session_seeds(int(fd.sessions.first_seed), OmegaConf.to_container(fd.sessions, resolve=True))["test"]
    paths = simulated_sessions(cfg, seeds, env=env, progress=False)
    cache = Path(str(cfg.cache_dir)).expanduser() / "frame_points"
    radar = OmegaConf.to_container(cfg.radar, resolve=True)
    points = prepare_points(paths, radar, cache, workers=1, keep_rd=doppler_frames(cfg) > 0)
    settings = to_settings(RadarImageSettings, fd.radar_image, "fusion_det.radar_image")
    proposals = proposal_settings(cfg)
    out = []
    for path, frame_points in zip(paths, points, strict=True):
        session = load_session(path)
        targets = DetectionTargets.from_truth(camera_truth(session, load_ground_truth(session)))
        out.append(
            load_fusion_session(
                session,
                FramePoints.load(frame_points),
                targets,
                settings,
                frame_stride=int(fd.frame_stride),
                group=f"{env.lux} lx",
                proposals=proposals,
            )
        )
    return out


def scene_key(cfg: DictConfig, lux: float) -> str:
    """What `test_sessions` reads from a run's config, with the light level: runs whose keys agree share scenes."""
    fd = cfg.fusion_det
    parts = {"lux": lux, "sim": cfg.sim, "radar": cfg.radar, "sessions": fd.sessions, "frame_stride": fd.frame_stride,
             "radar_image": fd.radar_image, "radar_proposals": fd.get("radar_proposals"),
             "doppler_frames": doppler_frames(cfg)}
    return json.dumps(OmegaConf.to_container(OmegaConf.create(parts), resolve=True), sort_keys=True)


def test_ap(system: FusionDetectionSystem, cfg: DictConfig, sessions: list) -> dict[str, float]:
    """Pooled AP50 and AP of a loaded detector on ``sessions``."""
    loader = DataLoader(
        FusionFrames(sessions, doppler_frames=doppler_frames(cfg)), batch_size=8, collate_fn=collate_detection
    )
    L.Trainer(logger=False, enable_progress_bar=False, enable_checkpointing=False).test(system, loader, verbose=False)
    metrics = system.last_metrics["test"]
    return {"AP50": float(metrics["AP50"]), "AP": float(metrics["AP"])}


def plot(results: dict[str, dict[str, dict[str, float]]], path: Path) -> None:
    """AP50 against lux (log axis): each student's mean over its runs, the runs as dots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_student: dict[str, list[dict[str, dict[str, float]]]] = defaultdict(list)
    for key, per_lux in results.items():
        by_student[key.split(":")[1]].append(per_lux)
    fig, ax = plt.subplots(figsize=(6, 4))
    for student, runs in sorted(by_student.items()):
        lux = sorted({float(x) for r in runs for x in r})
        ap50 = np.array([[r[str(x)]["AP50"] for x in lux] for r in runs])
        (line,) = ax.plot(lux, ap50.mean(axis=0), marker="o", label=f"{student} (mean of {len(runs)})")
        ax.scatter(np.tile(lux, len(runs)), ap50.ravel(), s=10, alpha=0.4, color=line.get_color())
    ax.set_xscale("log")
    ax.set_xlabel("illuminance (lx)")
    ax.set_ylabel("AP50")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("runs", nargs="+", help="RUN_DIR:STUDENT[:CKPT]")
    parser.add_argument("--lux", type=float, nargs="+", required=True)
    parser.add_argument("--env", default="indoor_dark", help="the environment re-rendered (default indoor_dark)")
    parser.add_argument("--png", type=Path)
    args = parser.parse_args()
    for path in (args.out, args.png):
        if path is not None and path.exists():
            raise SystemExit(f"{path}: exists; choose another name (radteach never overwrites a file)")
    torch.set_num_threads(1)
    results: dict[str, dict[str, dict[str, float]]] = {}
    sessions: dict[str, list] = {}  # scene_key → test sessions, shared by the runs of a draw
    for spec in args.runs:
        run, student, *ckpt = spec.split(":")
        system = load_detector(Path(run), student, checkpoint=Path(ckpt[0]) if ckpt else None).eval()
        cfg = OmegaConf.load(Path(run) / "config.yaml")
        results[spec] = {}
        for lux in args.lux:
            key = scene_key(cfg, lux)
            if key not in sessions:
                env = OmegaConf.load(config_dir() / "env" / f"{args.env}.yaml")
                env.lux = lux
                sessions[key] = test_sessions(cfg, env)
            ap = results[spec][str(lux)] = test_ap(system, cfg, sessions[key])
            print(f"{spec} {lux:g} lx: AP50 {ap['AP50']:.3f} AP {ap['AP']:.3f}")
    args.out.write_text(json.dumps(results, indent=1))
    if args.png is not None:
        plot(results, args.png)


if __name__ == "__main__":
    main()
