"""`radteach bench dsp`: frames/s of every radar stage and of the whole chain ADC cube → tracks.

Runs on one thread (BLAS/OpenMP pools limited to 1, scipy.fft workers=1) on the IWR6843ISK
profile (3 TX × 4 RX, 64 loops, 256 samples) with frames of walking point-scatterer targets, and
compares the FFT stages with bare ``scipy.fft.fft`` calls of the same sizes. ``--memory`` also
runs ``radteach dsp`` over a generated capture of ``--memory-gb`` GB and reports its peak memory.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.fft
from threadpoolctl import threadpool_limits

from radteach.bench import parse_args, write_json
from radteach.io import dca1000, ti_cfg
from radteach.profiles import DEFAULT_PROFILE
from radteach.radar import fft
from radteach.radar.arrays import virtual_array
from radteach.radar.cluster import cluster_points
from radteach.radar.pipeline import RadarPipeline
from radteach.radar.pointcloud import make_points
from radteach.radar.track import Tracker
from radteach.sim.point_targets import SceneSettings, moving_targets


def _time_per_call(func: Callable[[int], object], calls: int) -> float:
    """Mean seconds per call of ``func(i)`` over ``calls`` calls (after one warm-up call)."""
    func(0)
    start = time.perf_counter()
    for i in range(calls):
        func(i)
    return (time.perf_counter() - start) / calls


def bench_stages(cfg: ti_cfg.RadarConfig, frames: list[np.ndarray], calls: int) -> dict[str, dict[str, float]]:
    """Seconds per frame of each stage, of the whole chain, and of bare FFTs of the same sizes."""
    pipe = RadarPipeline(cfg)
    s = pipe.settings
    n = len(frames)
    ranged = [pipe.range_stage(f) for f in frames]
    dopplered = [pipe.doppler_stage(r) for r in ranged]
    detected = [pipe.detect_stage(p) for _, p in dopplered]
    angles = [pipe.angle_stage(rd, r, d) for (rd, _), r, (d, _) in zip(dopplered, ranged, detected, strict=True)]
    points = [
        make_points(pipe.range_m[d[:, 1]], pipe.velocity_mps[d[:, 0]], ux, uz, snr, 0, 0.0)
        for (d, snr), (ux, uz) in zip(detected, angles, strict=True)
    ]
    clustered = [cluster_points(p, s.cluster)[0] for p in points]
    raw_spec = [fft.range_fft(f, pipe.range_fft_size, s.range_window) for f in frames]
    period = cfg.frame_period_s
    tracker, chain_tracker = Tracker(s.tracker), Tracker(s.tracker)
    clock = itertools.count(1)  # strictly increasing frame times across warm-up and timed calls

    def chain(i: int) -> None:
        t = next(clock) * period
        chain_tracker.update(pipe.process(frames[i % n], i, t).clusters, t)
    dense_settings = dataclasses.replace(s, cfar=dataclasses.replace(s.cfar, pfa=1e-3, peak_grouping=False))
    dense_pipe, dense_tracker = RadarPipeline(cfg, dense_settings), Tracker(s.tracker)

    def dense_chain(i: int) -> None:
        t = next(clock) * period
        dense_tracker.update(dense_pipe.process(frames[i % n], i, t).clusters, t)

    stages = {
        "range_fft": lambda i: fft.range_fft(frames[i % n], pipe.range_fft_size, s.range_window),
        "clutter_removal": lambda i: fft.remove_static_clutter(raw_spec[i % n]),
        "doppler_fft": lambda i: fft.doppler_fft(ranged[i % n], s.doppler_window),
        "noncoherent_sum": lambda i: fft.noncoherent_power(dopplered[i % n][0]),
        "cfar": lambda i: pipe.detect_stage(dopplered[i % n][1]),
        "angle": lambda i: pipe.angle_stage(dopplered[i % n][0], ranged[i % n], detected[i % n][0]),
        "dbscan": lambda i: cluster_points(points[i % n], s.cluster),
        "tracker": lambda i: tracker.update(clustered[i % n], next(clock) * period),
        "whole_chain": chain,
        "whole_chain_dense": dense_chain,  # pfa 1e-3, no peak grouping: many more points
    }
    bare = {
        "range_fft": lambda i: scipy.fft.fft(frames[i % n], n=pipe.range_fft_size, axis=-1, workers=1),
        "doppler_fft": lambda i: scipy.fft.fft(ranged[i % n], axis=0, workers=1),
    }
    out = {"stage_s": {}, "bare_fft_s": {}}
    for name, func in stages.items():
        out["stage_s"][name] = _time_per_call(func, calls)
    for name, func in bare.items():
        out["bare_fft_s"][name] = _time_per_call(func, calls)
    out["detections_per_frame"] = {"mean": float(np.mean([len(d) for d, _ in detected]))}
    out["clusters_per_frame"] = {"mean": float(np.mean([len(c) for c in clustered]))}
    dense_points = [len(dense_pipe.process(f).points) for f in frames]
    out["detections_per_frame"]["dense_mean"] = float(np.mean(dense_points))
    return out


def bench_memory(cfg_path: Path, frames: list[np.ndarray], order: str, gigabytes: float) -> dict[str, float]:
    """Write a capture of about ``gigabytes`` GB, run `radteach dsp` on it, report peak RSS (MB)."""
    cfg = ti_cfg.load(cfg_path)
    count = max(1, int(gigabytes * 1e9 // cfg.bytes_per_frame))
    with tempfile.TemporaryDirectory(prefix="radteach-bench-") as tmp:
        adc = Path(tmp) / "adc_data.bin"
        block = np.stack(frames)
        mode = "wb"
        for start in range(0, count, len(frames)):
            dca1000.write_frames(adc, block[: min(len(frames), count - start)], order=order, mode=mode)
            mode = "ab"
        cmd = [sys.executable, "-m", "radteach", "dsp", "--cfg", str(cfg_path), "--adc", str(adc),
               "--out", str(Path(tmp) / "out"), "--quiet"]
        start = time.perf_counter()
        subprocess.run(cmd, check=True)
        seconds = time.perf_counter() - start
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        return {"capture_gb": adc.stat().st_size / 1e9, "frames": count, "peak_rss_mb": peak_kb / 1024,
                "seconds": seconds, "frames_per_s": count / seconds}


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="radteach bench dsp", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cfg", default=str(DEFAULT_PROFILE), help="chirp configuration (default: IWR6843ISK)")
    parser.add_argument("--calls", type=int, default=400, help="timed calls per stage")
    parser.add_argument("--targets", type=int, default=8, help="walking targets in the frames")
    parser.add_argument("--memory", action="store_true", help="also run dsp over a large capture")
    parser.add_argument("--memory-gb", type=float, default=2.0)
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = parse_args(parser, argv)

    cfg = ti_cfg.load(args.cfg)
    scene = SceneSettings(num_targets=args.targets, limb_points=16)
    frames = [cube for cube, _ in moving_targets(cfg, virtual_array(cfg), 16, scene, seed=1)]
    with threadpool_limits(1):
        result = bench_stages(cfg, frames, args.calls)
    result["machine"] = {"platform": platform.platform(), "processor": platform.processor(),
                         "python": platform.python_version(), "numpy": np.__version__,
                         "scipy": scipy.__version__, "threads": 1}
    result["profile"] = {"cfg": str(args.cfg), "cube_shape": list(cfg.cube_shape)}
    print(f"radteach bench dsp: {args.cfg}, cube {list(cfg.cube_shape)} [loops, tx, rx, samples], one thread")
    print(f"  detections/frame {result['detections_per_frame']['mean']:.1f} "
          f"(dense: {result['detections_per_frame']['dense_mean']:.1f}), "
          f"clusters/frame {result['clusters_per_frame']['mean']:.1f}")
    print(f"  {'stage':<18}{'ms/frame':>10}{'frames/s':>12}{'vs bare fft':>14}")
    for name, seconds in result["stage_s"].items():
        bare = result["bare_fft_s"].get(name)
        ratio = f"{seconds / bare:.2f}x" if bare else ""
        print(f"  {name:<18}{seconds * 1e3:>10.3f}{1 / seconds:>12.0f}{ratio:>14}")
    if args.memory:
        result["memory"] = bench_memory(Path(args.cfg), frames, cfg.default_lvds_order, args.memory_gb)
        m = result["memory"]
        print(f"  dsp on a {m['capture_gb']:.2f} GB capture ({m['frames']} frames): peak memory "
              f"{m['peak_rss_mb']:.0f} MB, {m['frames_per_s']:.0f} frames/s including I/O and plots")
    write_json(args.json, result)
    return 0
