"""Synthetic checkerboard photos rendered by ray casting, independently of cv2.calibrateCamera.

Every (2 x 2 supersampled) pixel is undistorted with the known K and distortion into a camera ray,
the ray meets the board plane at a known pose, and the board coordinates there pick black, white
(the squares and a one-square white margin) or the grey background. The rays are the same for every
view, so they are computed once.
"""

from __future__ import annotations

from functools import cache

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

WIDTH, HEIGHT = 640, 480
K = np.array([[520.0, 0.0, 322.0], [0.0, 515.0, 236.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.21, 0.06, 0.0012, -0.0008, 0.0])
PATTERN = (9, 6)  # inner corners (cols, rows): a board of 10 x 7 squares
SQUARE_M = 0.03
SUPERSAMPLE = 2

# Board poses: rotations about x, y, z (deg, camera frame) and the board centre in the camera frame (m).
POSES = (
    (0, 0, 0, 0.0, 0.0, 0.55),
    (25, 0, 0, -0.12, -0.08, 0.5),
    (-25, 0, 0, 0.12, 0.08, 0.5),
    (0, 30, 0, 0.12, -0.08, 0.55),
    (0, -30, 0, -0.12, 0.08, 0.55),
    (20, 20, 10, -0.15, 0.1, 0.6),
    (-20, -25, -10, 0.15, -0.1, 0.6),
    (15, -20, 30, 0.15, 0.1, 0.55),
    (-15, 25, -25, -0.15, -0.1, 0.55),
    (10, 10, 90, 0.0, 0.0, 0.45),
)


@cache
def _rays() -> np.ndarray:
    """float32 [H·S, W·S, 3] camera rays (x, y, 1) through the sub-pixel sample centres."""
    s = SUPERSAMPLE
    offsets = (np.arange(s) + 0.5) / s - 0.5
    us = (np.arange(WIDTH)[:, None] + offsets[None]).reshape(-1)
    vs = (np.arange(HEIGHT)[:, None] + offsets[None]).reshape(-1)
    uu, vv = np.meshgrid(us, vs)
    pts = np.stack([uu, vv], axis=-1).reshape(-1, 1, 2)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-9)
    norm = cv2.undistortPointsIter(pts, K, DIST, None, None, criteria).reshape(HEIGHT * s, WIDTH * s, 2)
    return np.concatenate([norm, np.ones(norm.shape[:2] + (1,))], axis=-1).astype(np.float32)


def board_pose(rx: float, ry: float, rz: float, x: float, y: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """(R [3, 3], t [3]) of the board frame (origin at the first inner corner) in the camera frame."""
    R = Rotation.from_euler("xyz", [rx, ry, rz], degrees=True).as_matrix()
    centre = np.array([(PATTERN[0] - 1) * SQUARE_M / 2, (PATTERN[1] - 1) * SQUARE_M / 2, 0.0])
    return R, np.array([x, y, z]) - R @ centre


def render(R: np.ndarray, t: np.ndarray, rng: np.random.Generator, noise: float = 1.5) -> np.ndarray:
    """uint8 [H, W] photo of the board at pose (R, t)."""
    ray = _rays()
    normal = R[:, 2].astype(np.float32)
    s = float(normal @ t) / (ray @ normal)  # ray parameter at the board plane
    ab = ((s[..., None] * ray - t.astype(np.float32)) @ R[:, :2].astype(np.float32)) / SQUARE_M
    a, b = np.floor(ab[..., 0]), np.floor(ab[..., 1])
    cols, rows = PATTERN
    black = ((a + b) % 2 == 0) & (a >= -1) & (a < cols) & (b >= -1) & (b < rows)
    board = (a >= -2) & (a < cols + 1) & (b >= -2) & (b < rows + 1) & (s > 0)
    img = np.where(board, np.where(black, 25.0, 220.0), 110.0).astype(np.float32)
    img = img.reshape(HEIGHT, SUPERSAMPLE, WIDTH, SUPERSAMPLE).mean(axis=(1, 3))
    img += rng.normal(0.0, noise, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@cache
def views() -> tuple[np.ndarray, ...]:
    """The photos of every pose in `POSES` (read-only arrays)."""
    rng = np.random.default_rng(0)
    out = []
    for pose in POSES:
        img = render(*board_pose(*pose), rng)
        img.setflags(write=False)
        out.append(img)
    return tuple(out)
