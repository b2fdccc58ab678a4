"""`radteach bench teacher`: frames/s of the whole camera teacher at 320×240 on this machine's cores.

Simulates (or reuses from the cache) one indoor_normal session with three people, runs the default
teacher (or the parts named by Hydra overrides after ``--``) over its frames and reports frames/s of
the whole `Teacher.run` (frame decoding, detector, pose, ground projection, tracker, activity) and the
seconds spent in each model. Target: ≥ 15 frames/s (real time for a 15 fps camera).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import torch

from radteach.bench import parse_args, write_json
from radteach.config import compose
from radteach.tasks.common import build_teacher, simulated_sessions


class _Timed:
    """Wraps a model's method and adds up the seconds spent in it."""

    def __init__(self, inner, method: str):
        self.inner, self.method, self.seconds = inner, method, 0.0

    def __getattr__(self, name):
        attr = getattr(self.inner, name)
        if name != self.method:
            return attr

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return attr(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t0

        return timed


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="radteach bench teacher", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--frames", type=int, default=300, help="frames to run (default 300: 20 s at 15 fps)")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    parser.add_argument(
        "overrides", nargs="*", help="Hydra overrides of evaluate_teacher.yaml, e.g. teacher/detector=hog"
    )
    args = parse_args(parser, argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    cfg = compose("evaluate_teacher", ["sim.num_people=3", "seeds=[9100]", *args.overrides])
    from radteach.io.session import load_session

    session = load_session(simulated_sessions(cfg, [9100])[0])
    teacher = build_teacher(cfg.teacher)
    teacher.detector = _Timed(teacher.detector, "detect")
    teacher.pose = _Timed(teacher.pose, "estimate")
    teacher.activity = _Timed(teacher.activity, "classify")
    n = min(args.frames, session.num_camera_frames)
    t0 = time.perf_counter()
    tracks = teacher.run(session, stop=n)
    total = time.perf_counter() - t0
    result = {
        "frames": n,
        "seconds": total,
        "frames_per_s": n / total,
        "detector_s": teacher.detector.seconds,
        "pose_s": teacher.pose.seconds,
        "activity_s": teacher.activity.seconds,
        "rows": len(tracks),
        "tracks": int(tracks.track_ids().size),
        "size": list(session.camera_size),
        "threads": torch.get_num_threads(),
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "teacher": {k: cfg.teacher[k]._target_ for k in ("detector", "pose", "activity")},
    }
    for k, v in result.items():
        print(f"{k:14s} {v:.3f}" if isinstance(v, float) else f"{k:14s} {v}")
    write_json(args.json, result)
    return 0
