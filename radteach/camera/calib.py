"""Camera geometry for the teacher: foot points, their ground positions, and checkerboard intrinsics.

A person's ground position is where the ray through an image point meets a horizontal plane:
``ground_positions`` undistorts pixels with the session's intrinsics (``cv2.undistortPointsIter``),
turns them into camera-frame rays, takes them to the world frame through the calibration (camera →
radar → world, ``radteach.io.session.CameraCalibration``) and intersects the floor ``z = 0`` (or a
plane ``height_m`` above it). Rays that never reach the plane in front of the camera give NaN.

Which image point stands for the person (`foot_points`, ``method``):

- ``"box"``: the bottom centre of the detection box. The box's lowest pixel is the floor contact
  closest to the camera (the front of the nearer foot), so the position is biased towards the camera
  by up to half a stride (about 0.1–0.5 m, changing with the gait phase when walking towards it).
- ``"ankles"`` (the default): the midpoint of the two ankle keypoints where both are confident
  (score ≥ ``min_score``), else the box's bottom centre. The mid-ankle point lies over the body's
  centre, but the ankles are about ``ANKLE_HEIGHT_M`` above the floor: intersecting their ray with
  ``z = 0`` would place the person too far by ``h · r / (H − h)`` (0.25 m at 4 m for a camera 1.2 m
  high), so `person_ground_positions` intersects those rows with the plane ``z = ANKLE_HEIGHT_M``,
  which removes the bias. This is the better ground position whenever a pose model gives ankles.

`calibrate_intrinsics` estimates K and the distortion from checkerboard images
(``cv2.findChessboardCorners`` + ``cornerSubPix`` + ``cv2.calibrateCamera``); the ``calibrate``
task writes its result as the ``camera`` block of ``calibration.json``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from radteach.camera.types import check_keypoints
from radteach.coco import COCO17_NAMES
from radteach.errors import ConfigError, DataFormatError
from radteach.io.session import CameraCalibration
from radteach.validation import is_int, is_real

ANKLE_HEIGHT_M = 0.07
"""Height of the ankle joint above the floor when standing (m): 0.039 of the body height (Winter's
anthropometry) for a 1.75 m person; the plane the mid-ankle foot point is intersected with."""

FOOT_METHODS = ("ankles", "box")
LEFT_ANKLE = COCO17_NAMES.index("left_ankle")
RIGHT_ANKLE = COCO17_NAMES.index("right_ankle")

# Undistortion iterations: OpenCV's undistortPoints stops after 5, too few for strong distortion.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
_MIN_RAY_DZ = 1e-12  # a ray whose downward world component is below this never meets the floor


# ====================================================================== foot points


def _boxes(boxes: Any) -> np.ndarray:
    b = np.asarray(boxes, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 4:
        raise DataFormatError(f"foot_points: boxes have shape {list(b.shape)}, expected [n, 4] (x0, y0, x1, y1 px)")
    return b


def confident_ankles(keypoints: Any, min_score: float = 0.3) -> np.ndarray:
    """bool [n]: both ankle keypoints of the COCO-17 ``keypoints`` [n, 17, 3] have score ≥ ``min_score``."""
    kp = check_keypoints(keypoints, "foot_points: keypoints")
    ankles = kp[:, [LEFT_ANKLE, RIGHT_ANKLE]]
    return (ankles[..., 2] >= min_score).all(axis=1) & np.isfinite(ankles[..., :2]).all(axis=(1, 2))


def _foot_points(boxes: Any, keypoints: Any | None, min_score: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    if method not in FOOT_METHODS:
        raise ConfigError(f"foot point method is {method!r}, expected one of {', '.join(FOOT_METHODS)}")
    b = _boxes(boxes)
    uv = np.stack([(b[:, 0] + b[:, 2]) / 2.0, b[:, 3]], axis=1)
    use = np.zeros(len(b), bool)
    if method == "ankles" and keypoints is not None:
        kp = check_keypoints(keypoints, "foot_points: keypoints")
        if len(kp) != len(b):
            raise DataFormatError(f"foot_points: {len(b)} boxes but {len(kp)} keypoint rows, expected one per box")
        use = confident_ankles(kp, min_score)
        uv[use] = kp[use][:, [LEFT_ANKLE, RIGHT_ANKLE], :2].astype(np.float64).mean(axis=1)
    return uv, use


def foot_points(boxes: Any, keypoints: Any | None = None, min_score: float = 0.3, method: str = "ankles") -> np.ndarray:
    """Image point standing for each person's position on the floor, float64 [n, 2] (u, v px).

    boxes: [n, 4] x0, y0, x1, y1 (px); keypoints: optional COCO-17 [n, 17, 3] (u, v, score).
    method ``"box"``: bottom centre of the box; ``"ankles"``: midpoint of both ankles where both have
    score ≥ ``min_score``, the box's bottom centre elsewhere (see the module docstring: the ankle rows
    lie ``ANKLE_HEIGHT_M`` above the floor; `person_ground_positions` accounts for that).
    """
    return _foot_points(boxes, keypoints, min_score, method)[0]


# ====================================================================== ground projection


def camera_centre_world(calib: CameraCalibration) -> np.ndarray:
    """The camera's optical centre in world coordinates, float64 [3] (m)."""
    return calib.camera_to_world(np.zeros(3))


def pixel_rays(calib: CameraCalibration, uv: Any) -> np.ndarray:
    """Undistorted camera-frame rays ``(x, y, 1)`` through pixels ``uv`` [n, 2] → float64 [n, 3].

    Inverts OpenCV's model with distortion ``[k1, k2, p1, p2, k3]`` iteratively; a skew in K is
    removed first (``cv2.undistortPoints`` ignores it). Non-finite pixels give NaN rays.
    """
    p = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    rays = np.full((len(p), 3), np.nan)
    ok = np.isfinite(p).all(axis=1)
    if not ok.any():
        return rays
    K = np.array(calib.K)
    q = p[ok].copy()
    if K[0, 1] != 0.0:  # u = fx·x + s·y + cx: move the skew term to the pixel, undistort with s = 0
        q[:, 0] -= K[0, 1] * (q[:, 1] - K[1, 2]) / K[1, 1]
        K[0, 1] = 0.0
    norm = cv2.undistortPointsIter(q.reshape(-1, 1, 2), K, np.array(calib.dist), None, None, _UNDISTORT_CRITERIA)
    rays[ok, :2] = norm.reshape(-1, 2)
    rays[ok, 2] = 1.0
    return rays


def ground_positions(
    calib: CameraCalibration, uv: Any, height_m: float | Any = 0.0, *, max_distance_m: float | None = None
) -> np.ndarray:
    """World x, y where the rays through pixels ``uv`` [n, 2] meet the plane ``z = height_m`` → float64 [n, 2].

    height_m: the plane's height above the floor (m), a number or one per pixel [n]; 0 is the floor.
    max_distance_m: optional; points farther than this (horizontally, from the camera) give NaN.
    Rays parallel to the plane or pointing above it (at or above the horizon), pixels that are not
    finite, and a camera not above the plane give NaN rows, never an exception. Vectorised.
    """
    p = np.asarray(uv, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 2:
        raise DataFormatError(f"ground_positions: uv has shape {list(p.shape)}, expected [n, 2] (u, v px)")
    p = p.reshape(-1, 2)
    h = np.broadcast_to(np.asarray(height_m, dtype=np.float64), (len(p),))
    rays = pixel_rays(calib, p)
    R_world_camera = calib.R_world_radar @ calib.R.T  # camera → radar (Rᵀ) → world
    d = rays @ R_world_camera.T  # [n, 3] world-frame directions
    c = camera_centre_world(calib)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (h - c[2]) / d[:, 2]  # ray parameter at the plane
        hit = np.isfinite(s) & (s > 0) & (d[:, 2] < -_MIN_RAY_DZ) & (c[2] > h)
        xy = c[:2] + s[:, None] * d[:, :2]
    xy[~hit] = np.nan
    if max_distance_m is not None:
        with np.errstate(invalid="ignore"):
            xy[np.hypot(*(xy - c[:2]).T) > max_distance_m] = np.nan
    return xy


def person_ground_positions(
    calib: CameraCalibration,
    boxes: Any,
    keypoints: Any | None = None,
    *,
    method: str = "ankles",
    min_score: float = 0.3,
    ankle_height_m: float = ANKLE_HEIGHT_M,
    max_distance_m: float | None = None,
) -> np.ndarray:
    """World x, y of each detected person on the floor, float64 [n, 2] (m); NaN where not on the floor.

    `foot_points` then `ground_positions`, with the mid-ankle rows intersected at ``ankle_height_m``.
    """
    uv, ankle_rows = _foot_points(boxes, keypoints, min_score, method)
    return ground_positions(calib, uv, np.where(ankle_rows, ankle_height_m, 0.0), max_distance_m=max_distance_m)


# ====================================================================== intrinsics from a checkerboard


@dataclass(frozen=True, eq=False)
class IntrinsicsResult:
    """Camera intrinsics estimated from checkerboard views.

    K: float64 [3, 3] camera matrix (px); dist: float64 [5] ``[k1, k2, p1, p2, k3]``.
    rms_px: RMS reprojection error over every corner of every view used (px), as ``cv2.calibrateCamera``.
    per_view_rms_px: float64 [views], RMS reprojection error of each view used (px).
    image_size: (width, height) of the images (px).
    views_used: names of the images whose board was found, in input order (aligned with
        ``per_view_rms_px`` and ``corners``); views_failed: names of the others.
    corners: float32 [views, cols·rows, 2] refined inner-corner pixels of each view used.
    """

    K: np.ndarray
    dist: np.ndarray
    rms_px: float
    per_view_rms_px: np.ndarray
    image_size: tuple[int, int]
    views_used: tuple[str, ...]
    views_failed: tuple[str, ...]
    corners: np.ndarray

    def camera_block(self) -> dict[str, Any]:
        """The ``camera`` object of ``calibration.json``: K, dist, width, height."""
        w, h = self.image_size
        return {"K": self.K.tolist(), "dist": self.dist.tolist(), "width": int(w), "height": int(h)}


def _check_pattern(pattern: Any, square_m: Any) -> tuple[int, int]:
    try:
        cols, rows = pattern
    except (TypeError, ValueError):
        raise ConfigError(f"pattern is {pattern!r}, expected (cols, rows) inner corners, two integers >= 2") from None
    if not (is_int(cols) and is_int(rows)) or cols < 2 or rows < 2:
        raise ConfigError(f"pattern is {pattern!r}, expected (cols, rows) inner corners, two integers >= 2")
    if not is_real(square_m) or not math.isfinite(square_m) or square_m <= 0:
        raise ConfigError(f"square_m is {square_m!r}, expected the square's side in metres, a number > 0")
    return int(cols), int(rows)


def _gray(image: Any, name: str) -> np.ndarray:
    """A uint8 [H, W] image from a path or an array, or a DataFormatError naming it."""
    if isinstance(image, (str, os.PathLike)):
        gray = cv2.imread(str(image), cv2.IMREAD_GRAYSCALE)
        if gray is None:
            raise DataFormatError(f"{name}: cannot be read as an image, expected a PNG or JPEG file that OpenCV reads")
        return gray
    a = np.asarray(image)
    if a.dtype != np.uint8 or not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] in (1, 3, 4))):
        raise DataFormatError(f"{name}: image is {a.dtype} {list(a.shape)}, expected uint8 [H, W] or [H, W, 3] (BGR)")
    if a.ndim == 2:
        return a
    if a.shape[2] == 1:
        return a[..., 0]
    return cv2.cvtColor(a, cv2.COLOR_BGR2GRAY if a.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)


def find_corners(gray: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Inner corners of a (cols, rows) checkerboard in a uint8 image, refined to sub-pixel: float32 [N, 2] or None.

    The ``cornerSubPix`` window scales with the corner spacing (at most 11 × 11 px, less than a square).
    """
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
    found, corners = cv2.findChessboardCorners(gray, pattern, flags=flags)
    if not found:
        return None
    c = corners.reshape(pattern[1], pattern[0], 2)
    spacing = float(np.median(np.linalg.norm(np.diff(c, axis=1), axis=-1)))
    half = max(2, min(5, int(spacing * 0.4)))
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    refined = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), criteria)
    return refined.reshape(-1, 2).astype(np.float32)


def board_points(pattern: tuple[int, int], square_m: float) -> np.ndarray:
    """float32 [cols·rows, 3] inner-corner positions on the board (m), row by row, z = 0 (OpenCV's order)."""
    cols, rows = pattern
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2)
    return np.hstack([grid * square_m, np.zeros((len(grid), 1))]).astype(np.float32)


def calibrate_intrinsics(
    images: Sequence[Any],
    pattern: tuple[int, int],
    square_m: float,
    *,
    names: Sequence[str] | None = None,
    flags: int = 0,
    on_image: Callable[[int], None] | None = None,
) -> IntrinsicsResult:
    """Estimate K and ``[k1, k2, p1, p2, k3]`` from views of a checkerboard.

    images: uint8 images ([H, W] or BGR [H, W, 3]) or paths to image files, all of one size, read one
        at a time. pattern: (cols, rows) inner corners; square_m: side of one square (m), which sets
        the scale of the board poses only (K does not depend on it).
    names: how messages and ``views_used`` name the images (default: the paths, or ``image i``).
    flags: ``cv2.calibrateCamera`` flags (e.g. ``cv2.CALIB_FIX_K3`` for a mild lens).
    on_image: called with the number of images done, after each (for progress bars).

    Raises DataFormatError naming the image for an unreadable image or one of another size, and when
    the board is found in fewer than 3 images (saying how many and which failed); ConfigError for a
    bad pattern or square size.
    """
    size = _check_pattern(pattern, square_m)
    if names is None:
        names = [str(im) if isinstance(im, (str, os.PathLike)) else f"image {i}" for i, im in enumerate(images)]
    elif len(names) != len(images):
        raise ValueError(f"calibrate_intrinsics: {len(images)} images but {len(names)} names")
    if len(images) == 0:
        raise DataFormatError("calibrate_intrinsics: no images given, expected at least 3 views of the checkerboard")
    image_size: tuple[int, int] | None = None
    first = ""
    used: list[str] = []
    failed: list[str] = []
    corners: list[np.ndarray] = []
    for i, (image, name) in enumerate(zip(images, names, strict=True)):
        gray = _gray(image, name)
        hw = (int(gray.shape[1]), int(gray.shape[0]))
        if image_size is None:
            image_size, first = hw, name
        elif hw != image_size:
            raise DataFormatError(
                f"{name}: image is {hw[0]}x{hw[1]} px, expected {image_size[0]}x{image_size[1]} like {first}"
            )
        found = find_corners(gray, size)
        if found is None:
            failed.append(name)
        else:
            used.append(name)
            corners.append(found)
        if on_image is not None:
            on_image(i + 1)
    if len(used) < 3:
        listed = ", ".join(failed[:10]) + (f" and {len(failed) - 10} more" if len(failed) > 10 else "")
        raise DataFormatError(
            f"checkerboard {size[0]}x{size[1]} found in {len(used)} of {len(names)} images, expected at least 3; "
            f"not found in: {listed} (check --pattern: inner corners, cols x rows)"
        )
    assert image_size is not None
    obj = board_points(size, float(square_m))
    obj_points = [obj] * len(corners)
    img_points = [c.reshape(-1, 1, 2) for c in corners]
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj_points, img_points, image_size, None, None, flags=flags)
    per_view = np.empty(len(corners))
    for k, (rvec, tvec) in enumerate(zip(rvecs, tvecs, strict=True)):
        projected, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
        per_view[k] = math.sqrt(float(np.mean(np.sum((projected.reshape(-1, 2) - corners[k]) ** 2, axis=1))))
    return IntrinsicsResult(
        K=np.asarray(K, dtype=np.float64),
        dist=np.asarray(dist, dtype=np.float64).reshape(-1)[:5],
        rms_px=float(rms),
        per_view_rms_px=per_view,
        image_size=image_size,
        views_used=tuple(used),
        views_failed=tuple(failed),
        corners=np.stack(corners),
    )


def image_paths(spec: str | Path) -> list[Path]:
    """The image files of a folder (sorted; .png, .jpg, .jpeg, .bmp, .tif, .tiff) or of a glob pattern."""
    import glob

    path = Path(spec)
    suffixes = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
    if path.is_dir():
        return sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in suffixes)
    return sorted(Path(p) for p in glob.glob(str(spec)) if Path(p).is_file())
