"""`radteach bench radhar --train-root PATH`: seconds to read a whole RadHAR root, cold and warm.

Cold: every file parsed from its text into a fresh, empty temporary cache folder (made inside
``--cache-dir`` if given, else in the system's temporary folder; removed afterwards). Warm: the
same root again from that cache. Also: the bytes read, points, frames, windows (60/10) and
the seconds to voxelise every window once. One process.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from radteach.bench import parse_args, write_json
from radteach.errors import RadteachWarning
from radteach.io.radhar import find_files, load_root


def bench_parse(train_root: str, cache_parent: str | None = None, voxel_windows: int = 500) -> dict:
    """Figures of a cold and a warm :func:`load_root` over ``train_root`` (see the module docstring)."""
    with warnings.catch_warnings():  # load_root below says the same
        warnings.simplefilter("ignore", RadteachWarning)
        files = find_files(train_root)
    size = sum(os.path.getsize(p) for p, _ in files)
    if cache_parent is not None:
        Path(cache_parent).mkdir(parents=True, exist_ok=True)
    cache = tempfile.mkdtemp(prefix="radteach-bench-radhar-", dir=cache_parent)
    try:
        start = time.perf_counter()
        recs = load_root(train_root, cache_dir=cache, progress=False)
        cold = time.perf_counter() - start
        start = time.perf_counter()
        load_root(train_root, cache_dir=cache, progress=False)
        warm = time.perf_counter() - start
        cache_bytes = sum(p.stat().st_size for p in Path(cache).glob("*.npz"))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    from radteach.data.radhar import RadharWindows

    windows = RadharWindows(recs, mode="voxels")
    picks = np.linspace(0, len(windows) - 1, min(voxel_windows, len(windows))).astype(int) if len(windows) else []
    start = time.perf_counter()
    for i in picks:
        windows[int(i)]
    per_window = (time.perf_counter() - start) / max(len(picks), 1)
    return {
        "train_root": str(train_root), "files": len(files), "megabytes": size / 1e6,
        "points": int(sum(r.num_points for r in recs)), "frames": int(sum(r.num_frames for r in recs)),
        "windows_60_10": len(windows), "cold_s": cold, "cold_mb_per_s": size / 1e6 / cold, "warm_s": warm,
        "cache_megabytes": cache_bytes / 1e6, "voxel_window_ms": per_window * 1e3,
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="radteach bench radhar", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--train-root", required=True, help="RadHAR training root (<root>/<activity>/*.txt)")
    parser.add_argument("--cache-dir", default=None,
                        help="folder in which the temporary cache is made (default: the system's temporary folder)")
    parser.add_argument("--voxel-windows", type=int, default=500, help="windows voxelised for the voxel timing")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = parse_args(parser, argv)
    r = bench_parse(args.train_root, args.cache_dir, args.voxel_windows)
    print(f"radteach bench radhar: {r['train_root']}, {r['files']} files, {r['megabytes']:.0f} MB of text, "
          f"one process ({os.cpu_count()} cores here), python {sys.version.split()[0]}")
    print(f"  {r['points']} points, {r['frames']} frames, {r['windows_60_10']} windows (60 frames, stride 10)")
    print(f"  cold parse (text -> cache): {r['cold_s']:8.2f} s  ({r['cold_mb_per_s']:.0f} MB/s)")
    print(f"  warm load (from cache):     {r['warm_s']:8.2f} s  ({r['cold_s'] / r['warm_s']:.0f}x faster; "
          f"cache {r['cache_megabytes']:.0f} MB)")
    print(f"  voxels of one window [60, 10, 32, 32]: {r['voxel_window_ms']:.2f} ms")
    write_json(args.json, r)
    return 0
