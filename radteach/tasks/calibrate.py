"""`radteach calibrate --images DIR_OR_GLOB --pattern 9x6 --square-m 0.025 --out calibration_camera.json`

Estimates the camera's intrinsics from photos of a printed checkerboard (OpenCV's corner detector
and ``cv2.calibrateCamera``) and writes the ``camera`` block of a session's ``calibration.json``
(K, dist, width, height; data_schema/session/README.md) plus ``reprojection_error_px``, the RMS
reprojection error in pixels. Prints that error and each image's. ``--pattern`` counts the board's
*inner* corners (a board of 10 x 7 squares has 9 x 6). ``--preview DIR`` writes every image whose
board was found with the detected corners drawn. An existing ``--out`` file is never overwritten.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import cv2
import numpy as np
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

from radteach.camera.calib import IntrinsicsResult, calibrate_intrinsics, image_paths
from radteach.errors import ConfigError
from radteach.io.folders import new_folder


def parse_pattern(text: str) -> tuple[int, int]:
    """``"9x6"`` → (9, 6): inner corners per row (cols) and per column (rows); ConfigError otherwise."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX×,]\s*(\d+)\s*", text)
    if not m or int(m[1]) < 2 or int(m[2]) < 2:
        raise ConfigError(f"--pattern {text}: expected COLSxROWS inner corners, e.g. 9x6 (each >= 2)")
    return int(m[1]), int(m[2])


def write_preview(folder: Path, paths: list[Path], result: IntrinsicsResult, pattern: tuple[int, int]) -> None:
    """One ``<name>_corners.png`` per image whose board was found, the detected corners drawn."""
    corners = dict(zip(result.views_used, result.corners, strict=True))
    for path in paths:
        if str(path) not in corners:
            continue
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:  # read before, so only a file changed meanwhile lands here
            continue
        cv2.drawChessboardCorners(image, pattern, corners[str(path)].reshape(-1, 1, 2), True)
        cv2.imwrite(str(folder / f"{path.stem}_corners.png"), image)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="radteach calibrate", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--images", required=True, help="folder of checkerboard images, or a glob ('shots/*.png')")
    parser.add_argument("--pattern", required=True, help="inner corners COLSxROWS, e.g. 9x6")
    parser.add_argument("--square-m", type=float, required=True, help="side of one printed square (m)")
    parser.add_argument("--out", required=True, help="new JSON file for the camera block (never overwritten)")
    parser.add_argument("--preview", default=None, help="new folder for images with the detected corners drawn")
    parser.add_argument("--fix-k3", action="store_true", help="keep k3 = 0 (mild lenses, few views)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)

    pattern = parse_pattern(args.pattern)
    if not np.isfinite(args.square_m) or args.square_m <= 0:
        raise ConfigError(f"--square-m {args.square_m}: expected the side of one square in metres, a number > 0")
    out = Path(args.out)
    exists = f"--out {out}: already exists, expected a new file (radteach never overwrites a file)"
    if out.exists():
        raise ConfigError(exists)
    if not out.parent.is_dir():
        raise ConfigError(f"--out {out}: folder {out.parent} not found, expected an existing folder")
    preview = new_folder(args.preview, label="--preview", create=False) if args.preview else None
    paths = image_paths(args.images)
    if not paths:
        raise ConfigError(f"--images {args.images}: no image files found, expected a folder or glob of PNG/JPEG images")

    with Progress(
        TextColumn("calibrate"), BarColumn(), MofNCompleteColumn(), TextColumn("images"), disable=args.quiet
    ) as progress:
        task = progress.add_task("calibrate", total=len(paths))
        result = calibrate_intrinsics(
            paths,
            pattern,
            args.square_m,
            flags=cv2.CALIB_FIX_K3 if args.fix_k3 else 0,
            on_image=lambda i: progress.update(task, completed=i),
        )

    block = {"camera": result.camera_block(), "reprojection_error_px": round(result.rms_px, 6)}
    text = json.dumps(block, indent=2, allow_nan=False) + "\n"
    try:
        with open(out, "x", encoding="utf-8", newline="\n") as f:
            f.write(text)
    except FileExistsError:
        raise ConfigError(exists) from None
    if preview is not None:
        preview.mkdir(parents=True, exist_ok=True)
        write_preview(preview, paths, result, pattern)

    width = max(len(Path(name).name) for name in (*result.views_used, *result.views_failed))
    for name, err in zip(result.views_used, result.per_view_rms_px, strict=True):
        print(f"  {Path(name).name:<{width}}  {err:.3f} px")
    for name in result.views_failed:
        print(f"  {Path(name).name:<{width}}  board not found")
    k = result.K
    print(
        f"RMS reprojection error {result.rms_px:.3f} px over {len(result.views_used)} of {len(paths)} images; "
        f"fx {k[0, 0]:.1f} fy {k[1, 1]:.1f} cx {k[0, 2]:.1f} cy {k[1, 2]:.1f} px -> {out}"
    )
    return 0
