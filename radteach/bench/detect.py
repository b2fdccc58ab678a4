"""`radteach bench detect`: frames/s of the fusion detectors at 320×240 on this machine.

Per student of conf/student (default every detector: `DETECTORS`) at ``--size``: inference frames/s of one
frame at a time (``--batch``), network plus decoding and NMS (`models.yolox.detect`, or the student's own
``detect``: faster_rcnn, rcf with 4 radar proposal boxes a frame), after warm-up frames; for rv_yolox also
the seconds to draw the radar pseudo-image of a frame of ``--points`` points (`data.radar_image`;
rv_yolox_learned draws its own, inside the network, from ``--points`` points).
Inputs are random (the cost does not depend on the content).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import torch

from radteach.bench import parse_args, write_json

DETECTORS = ("yolox", "rv_yolox", "rv_yolox_ms", "rv_yolox_learned", "faster_rcnn", "rcf")  # conf/student detectors


def _radar_draw_seconds(points: int, repeats: int = 50) -> float:
    from radteach.data.radar_image import RadarImager, RadarImageSettings
    from radteach.io.points import points_from_xyz

    rng = np.random.default_rng(0)
    xyz = np.column_stack([rng.uniform(-2, 2, points), rng.uniform(1, 8, points), rng.uniform(-1, 1, points)])
    pts = points_from_xyz(*xyz.T, rng.normal(0, 2, points), rng.uniform(5, 30, points), 0, 0.0)
    K = [[228.5, 0.0, 159.5], [0.0, 228.5, 119.5], [0.0, 0.0, 1.0]]
    imager = RadarImager(K, [0] * 5, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], [0, 0, 0], 320, 240, RadarImageSettings())
    t0 = time.perf_counter()
    for _ in range(repeats):
        imager.image(pts)
    return (time.perf_counter() - t0) / repeats


def _batch(shapes: dict, n: int, height: int, width: int, points: int) -> dict[str, torch.Tensor]:
    """Random inputs for a detector's input spec: images, radar points with pixels and a mask, radar boxes,
    range-Doppler maps."""
    batch: dict[str, torch.Tensor] = {}
    for key in shapes:
        if key in ("image", "radar_image"):
            batch[key] = torch.rand(n, 3, height, width)
        elif key == "radar_points":
            batch[key] = torch.randn(n, points, 5)
        elif key == "radar_pixels":
            batch[key] = torch.stack(
                [torch.randint(0, width, (n, points)), torch.randint(0, height, (n, points))], dim=-1
            )
        elif key == "radar_mask":
            batch[key] = torch.ones(n, points, dtype=torch.bool)
        elif key == "radar_boxes":  # per image 4 boxes of a quarter of the image
            x0, y0 = torch.rand(4, 1) * width * 0.75, torch.rand(4, 1) * height * 0.75
            batch[key] = [torch.cat([x0, y0, x0 + width / 4, y0 + height / 4], dim=1)] * n
        elif key == "radar_rd":  # the IWR6843 cfg's 64 Doppler x 256 range bins, dB
            batch[key] = torch.rand(n, shapes[key][0], 64, 256) * 40
        elif key == "rd_range_m":
            batch[key] = torch.arange(256) * 0.0976
    return batch


def main(argv: list[str]) -> int:
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from radteach.config import config_dir
    from radteach.models.yolox import detect

    parser = argparse.ArgumentParser(
        prog="radteach bench detect", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--students", nargs="+", default=list(DETECTORS), help=f"conf/student names (default: {' '.join(DETECTORS)})"
    )
    parser.add_argument("--size", default="cpu", help="student.size: cpu, nano, tiny, s, m, l, x (default cpu)")
    parser.add_argument("--frames", type=int, default=50, help="timed frames per student (default 50)")
    parser.add_argument("--warmup", type=int, default=5, help="untimed frames first (default 5)")
    parser.add_argument("--batch", type=int, default=1, help="frames per forward pass (default 1)")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--points", type=int, default=64, help="radar points per frame for the drawing time")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = parse_args(parser, argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    result: dict = {
        "size": args.size,
        "image": [args.width, args.height],
        "batch": args.batch,
        "threads": torch.get_num_threads(),
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
    }
    for name in args.students:
        node = OmegaConf.merge(OmegaConf.load(config_dir() / "student" / f"{name}.yaml"), {"size": args.size})
        model = instantiate(node).eval()
        batch = _batch(model.input_spec.shapes, args.batch, args.height, args.width, args.points)
        if callable(getattr(model, "detect", None)):  # a detector with its own decoding (faster_rcnn, rcf)
            run = model.detect
        else:
            run = lambda b, m=model: detect(m(b), (args.width, args.height))  # noqa: E731
        with torch.inference_mode():
            for _ in range(max(0, args.warmup)):
                run(batch)
            t0 = time.perf_counter()
            calls = max(1, args.frames // args.batch)
            for _ in range(calls):
                run(batch)
            seconds = time.perf_counter() - t0
        result[f"{name}/frames_per_s"] = calls * args.batch / seconds
        result[f"{name}/params"] = sum(p.numel() for p in model.parameters())
        if "radar_image" in model.input_spec.shapes:
            result[f"{name}/radar_image_s"] = _radar_draw_seconds(args.points)
    for k, v in result.items():
        print(f"{k:30s} {v:.4f}" if isinstance(v, float) else f"{k:30s} {v}")
    write_json(args.json, result)
    return 0
