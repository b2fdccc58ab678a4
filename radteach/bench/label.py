"""`radteach bench label`: the labeler's throughput, and the whole per-session preparation.

Uses one simulated indoor_normal session (from the cache, 60 s, three people): times the radar DSP
(`track_frames`), the camera teacher and `Labeler.run` on it, and reports labeled radar samples per
second of the labeler alone and of the whole chain (DSP + teacher + labeler, one process). Hydra overrides
of ``train +exp=har_indoor`` after ``--`` change the session, the cache or the labeler (``label.assign=paper``).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import torch

from radteach.bench import parse_args, write_json
from radteach.config import compose, to_settings
from radteach.tasks.common import build_teacher, simulated_sessions


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="radteach bench label", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=60.0, help="session length (s)")
    parser.add_argument("--repeats", type=int, default=5, help="labeler runs timed")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. cache_dir=DIR label.assign=paper")
    args = parse_args(parser, argv)
    if args.threads:
        torch.set_num_threads(args.threads)

    from radteach.io.session import load_session
    from radteach.label.align import RadarTracks
    from radteach.label.labeler import Labeler, LabelSettings
    from radteach.radar.pipeline import RadarSettings
    from radteach.radar.track_frames import track_frames

    cfg = compose("train", ["+exp=har_indoor", f"sim.duration_s={args.duration}", "sim.num_people=3", *args.overrides])
    session = load_session(simulated_sessions(cfg, [9200])[0])
    t0 = time.perf_counter()
    tf = track_frames(
        session.radar_cfg,
        session.radar_frames(),
        session.radar_times,
        session.calibration,
        to_settings(RadarSettings, cfg.radar, "radar"),
    )
    t_dsp = time.perf_counter() - t0
    teacher = build_teacher(cfg.teacher)
    t0 = time.perf_counter()
    camera = teacher.run(session)
    t_teacher = time.perf_counter() - t0
    radar = RadarTracks.from_columns(tf.columns(), where=session.name)
    labeler = Labeler(to_settings(LabelSettings, cfg.label, "label"))
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        labeled = labeler.run(radar, camera, where=session.name)
        times.append(time.perf_counter() - t0)
    t_label = min(times)
    result = {
        "session_s": args.duration,
        "radar_frames": session.num_radar_frames,
        "camera_frames": session.num_camera_frames,
        "radar_track_frames": len(tf),
        "labeled_samples": len(labeled),
        "dsp_s": t_dsp,
        "teacher_s": t_teacher,
        "labeler_s": t_label,
        "labeler_samples_per_s": len(labeled) / t_label,
        "chain_samples_per_s": len(labeled) / (t_dsp + t_teacher + t_label),
        "assign": str(cfg.label.assign),
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
    }
    for k, v in result.items():
        print(f"{k:22s} {v:.3f}" if isinstance(v, float) else f"{k:22s} {v}")
    write_json(args.json, result)
    return 0
