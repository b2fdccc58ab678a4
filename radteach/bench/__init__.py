"""`python -m radteach bench <part>`: throughput and memory benchmarks (never timed tests)."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

PARTS = {
    "dsp": ("radteach.bench.dsp", "radar front end stages and whole chain, one thread"),
    "sim": ("radteach.bench.sim", "simulator: radar ADC frames/s (3 people) and camera frames/s, one thread"),
    "teacher": ("radteach.bench.teacher", "camera teacher frames/s at 320x240 (detector, pose, tracker, activity)"),
    "label": ("radteach.bench.label", "labeler samples/s, and of the whole DSP + teacher + labeler chain"),
    "radhar": ("radteach.bench.radhar", "RadHAR root: parse seconds cold (fresh cache) and warm, voxels/window"),
    "detect": ("radteach.bench.detect", "fusion detectors (yolox, rv_yolox) frames/s at 320x240"),
}


def parse_args(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """A benchmark's arguments; refuses, before any work, a ``--json`` file that exists (never overwritten)."""
    args = parser.parse_args(argv)
    if args.json and Path(args.json).exists():
        parser.error(f"--json {args.json} exists, expected a new file (it is not overwritten)")
    return args


def write_json(path: str | None, result: dict) -> None:
    """The figures as a JSON file at ``path`` (nothing when ``path`` is None)."""
    if path:
        with open(path, "x") as f:
            f.write(json.dumps(result, indent=2) + "\n")


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: python -m radteach bench <part> [args]\n\nparts:")
        for name, (_, text) in PARTS.items():
            print(f"  {name:<6} {text}")
        return 0
    if argv[0] not in PARTS:
        print(f"radteach: error: unknown benchmark '{argv[0]}', expected one of {', '.join(PARTS)}",
              file=sys.stderr)
        return 2
    return importlib.import_module(PARTS[argv[0]][0]).main(argv[1:])
