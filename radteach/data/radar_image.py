"""Radar pseudo-images: one radar frame's points drawn into the camera image (RV-YOLOX's input).

Each point ``p`` (radar frame, m) goes to the camera frame ``p_cam = R · p + t`` and through the
pinhole model with OpenCV's distortion (`CameraCalibration.project`) to a pixel ``(u, v)``; pixel
``(col, row) = (round(u), round(v))`` (OpenCV's convention: integer coordinates are pixel centres).
There a filled circle of ``radius_px`` is drawn with three fixed channels (`CHANNELS`):

- ``depth``: ``p_cam`` z, the distance along the optical axis (m);
- ``velocity``: the radial velocity (m/s, > 0 moving away);
- ``snr``: the detection's SNR (dB);

each mapped linearly from its config range to [0, 1] and clipped, then raised to at least
``min_value``, so that a point at the low end of a range is not mistaken for "no radar" (0).
Where circles overlap, the nearest point (smallest depth) is on top.

Dropped and counted, never drawn: points at or behind the camera (depth ≤ ``min_depth_m``), and points
outside the image. "Outside" is judged on both the distorted pixel and the undistorted (pinhole) one,
which must lie within the image enlarged by ``border_margin`` on each side: OpenCV's polynomial folds
points far outside the field of view back into the image, and those must not be drawn.

Time alignment (`align_frames`): each camera frame takes the radar frame nearest in time (both on
the reference clock) if it is within ``max_dt_s``; otherwise it has no radar frame (index −1), and
the caller drops and counts it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from radteach.errors import ConfigError, DataFormatError
from radteach.io.session import CameraCalibration, RadarPose

CHANNELS = ("depth", "velocity", "snr")
POINT_FIELDS = ("x", "y", "z", "velocity", "snr_db")


def _pair(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"radar_image.{name} is {value!r}, expected [low, high]") from None
    if not hi > lo:
        raise ConfigError(f"radar_image.{name} is [{lo}, {hi}], expected low < high")
    return lo, hi


@dataclass
class RadarImageSettings:
    """How radar points become a pseudo-image (config ``radar_image``).

    radius_px: circle radius (px; 0 draws single pixels). depth_m, velocity_mps, snr_db: the [low, high]
    range of each channel, mapped to [0, 1]. min_value: smallest value a drawn pixel gets.
    min_depth_m: points nearer the camera plane than this are "behind". border_margin: fraction of the
    image size by which the undistorted pixel may lie outside the image. max_dt_s: largest time between
    a camera frame and its radar frame (s).
    """

    radius_px: int = 3
    depth_m: list[float] = field(default_factory=lambda: [0.0, 15.0])
    velocity_mps: list[float] = field(default_factory=lambda: [-5.0, 5.0])
    snr_db: list[float] = field(default_factory=lambda: [0.0, 40.0])
    min_value: float = 0.02
    min_depth_m: float = 0.05
    border_margin: float = 0.25
    max_dt_s: float = 0.05

    def __post_init__(self) -> None:
        if int(self.radius_px) != self.radius_px or self.radius_px < 0:
            raise ConfigError(f"radar_image.radius_px is {self.radius_px!r}, expected an integer >= 0")
        self.radius_px = int(self.radius_px)
        for name in ("depth_m", "velocity_mps", "snr_db"):
            setattr(self, name, list(_pair(name, getattr(self, name))))
        if not 0.0 < self.min_value <= 1.0:
            raise ConfigError(f"radar_image.min_value is {self.min_value}, expected 0 < min_value <= 1")
        if self.max_dt_s <= 0:
            raise ConfigError(f"radar_image.max_dt_s is {self.max_dt_s}, expected > 0 (s)")
        if self.border_margin < 0:
            raise ConfigError(f"radar_image.border_margin is {self.border_margin}, expected >= 0")


@dataclass
class ProjectedPoints:
    """Points that land in the image, nearest last.

    col, row: int64 [n] pixel of each point; values: float32 [n, 3] the `CHANNELS` in [min_value, 1];
    features: float32 [n, 5] the raw `POINT_FIELDS` (radar frame, m, m/s, dB), for a learned encoder;
    behind, outside: how many points were dropped for each reason.
    """

    col: np.ndarray
    row: np.ndarray
    values: np.ndarray
    features: np.ndarray | None = None
    behind: int = 0
    outside: int = 0

    def __post_init__(self) -> None:
        if self.features is None:
            self.features = np.zeros((len(self.col), len(POINT_FIELDS)), np.float32)

    def __len__(self) -> int:
        return len(self.col)

    @classmethod
    def empty(cls) -> ProjectedPoints:
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, len(CHANNELS)), np.float32))


def _matrix(value: Any, shape: tuple[int, ...], name: str, where: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != shape:
        raise DataFormatError(f"{where}: {name} has shape {list(a.shape)}, expected {list(shape)}")
    if not np.isfinite(a).all():
        raise DataFormatError(f"{where}: {name} has non-finite values, expected finite numbers")
    return a


def point_columns(points: Any) -> dict[str, np.ndarray]:
    """x, y, z, velocity, snr_db float64 [n] from a `POINT_DTYPE` array (or anything with those fields)."""
    names = getattr(getattr(points, "dtype", None), "names", None) or (
        tuple(points) if isinstance(points, Mapping) else ()
    )
    missing = [f for f in POINT_FIELDS if f not in names]
    if missing:
        raise DataFormatError(
            f"radar points lack {', '.join(missing)}, expected a structured array with fields {', '.join(POINT_FIELDS)}"
        )
    return {f: np.asarray(points[f], dtype=np.float64).reshape(-1) for f in POINT_FIELDS}


class RadarImager:
    """Projects radar-frame points into one camera's image and draws the pseudo-image.

    K: [3, 3] camera matrix (px); dist: [5] ``k1 k2 p1 p2 k3``; R: [3, 3], t: [3] radar → camera
    (``p_cam = R · p_radar + t``, OpenCV camera axes); width, height: image size (px). ``where`` names
    the source in errors (e.g. the calibration file). Build it once per session.
    """

    def __init__(
        self,
        K: Any,
        dist: Any,
        R: Any,
        t: Any,
        width: int,
        height: int,
        settings: RadarImageSettings | None = None,
        where: str = "calibration",
    ):
        K = _matrix(K, (3, 3), "camera.K", where)
        dist = _matrix(dist, (5,), "camera.dist", where)
        R = _matrix(R, (3, 3), "radar_to_camera.R", where)
        t = _matrix(t, (3,), "radar_to_camera.t", where)
        if not (int(width) >= 1 and int(height) >= 1):
            raise DataFormatError(f"{where}: image size is {width}x{height}, expected positive width and height")
        self.settings = settings or RadarImageSettings()
        self.width, self.height = int(width), int(height)
        self.calib = CameraCalibration(K, dist, self.width, self.height, R, t, RadarPose(np.zeros(3)))

    @classmethod
    def from_calibration(
        cls, calib: CameraCalibration, settings: RadarImageSettings | None = None, where: str = "calibration"
    ) -> RadarImager:
        """From a session's `CameraCalibration` (its intrinsics and radar → camera extrinsics)."""
        return cls(calib.K, calib.dist, calib.R, calib.t, calib.width, calib.height, settings, where)

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], settings: RadarImageSettings | None = None, where: str = "calibration.json"
    ) -> RadarImager:
        """From a ``calibration.json`` object (``camera`` and ``radar_to_camera`` blocks)."""
        try:
            cam, ext = d["camera"], d["radar_to_camera"]
            args = (cam["K"], cam["dist"], ext["R"], ext["t"], cam["width"], cam["height"])
        except (KeyError, TypeError) as e:
            raise DataFormatError(
                f"{where}: missing {e}, expected camera.K/dist/width/height and radar_to_camera.R/t"
            ) from None
        return cls(*args, settings, where)

    def _normalise(self, value: np.ndarray, bounds: list[float]) -> np.ndarray:
        lo, hi = bounds
        return np.clip((value - lo) / (hi - lo), self.settings.min_value, 1.0)

    def project(self, points: Any) -> ProjectedPoints:
        """The pixels and channel values of ``points`` (radar frame), dropping and counting the rest."""
        c = point_columns(points)
        if c["x"].size == 0:
            return ProjectedPoints.empty()
        s = self.settings
        pc = self.calib.radar_to_camera(np.column_stack([c["x"], c["y"], c["z"]]))
        depth = pc[:, 2]
        front = np.isfinite(depth) & (depth > s.min_depth_m)
        uv = np.full((len(pc), 2), np.nan)
        uv[front] = self.calib.project(pc[front])
        K = self.calib.K
        with np.errstate(divide="ignore", invalid="ignore"):
            pin_u = K[0, 0] * pc[:, 0] / depth + K[0, 2]
            pin_v = K[1, 1] * pc[:, 1] / depth + K[1, 2]
        mu, mv = s.border_margin * self.width, s.border_margin * self.height
        col = np.rint(np.nan_to_num(uv[:, 0], nan=-1e9)).astype(np.int64)
        row = np.rint(np.nan_to_num(uv[:, 1], nan=-1e9)).astype(np.int64)
        inside = (
            front
            & (col >= 0)
            & (col < self.width)
            & (row >= 0)
            & (row < self.height)
            & (np.abs(pin_u - (self.width - 1) / 2) <= (self.width / 2 + mu))
            & (np.abs(pin_v - (self.height - 1) / 2) <= (self.height / 2 + mv))
        )
        values = np.column_stack(
            [
                self._normalise(depth, s.depth_m),
                self._normalise(c["velocity"], s.velocity_mps),
                self._normalise(c["snr_db"], s.snr_db),
            ]
        ).astype(np.float32)
        order = np.flatnonzero(inside)
        order = order[np.argsort(-depth[order], kind="stable")]  # far first: the nearest is drawn on top
        features = np.column_stack([c[f] for f in POINT_FIELDS]).astype(np.float32)
        return ProjectedPoints(
            col=col[order],
            row=row[order],
            values=values[order],
            features=features[order],
            behind=int(np.count_nonzero(~front)),
            outside=int(np.count_nonzero(front & ~inside)),
        )

    def draw(self, projected: ProjectedPoints) -> np.ndarray:
        """float32 [3, height, width]: the `CHANNELS`, zero where no point's circle reaches."""
        img = np.zeros((self.height, self.width, len(CHANNELS)), np.float32)
        r = self.settings.radius_px
        for col, row, value in zip(projected.col, projected.row, projected.values, strict=True):
            cv2.circle(img, (int(col), int(row)), r, tuple(float(v) for v in value), thickness=-1)
        return np.ascontiguousarray(img.transpose(2, 0, 1))

    def image(self, points: Any) -> tuple[np.ndarray, ProjectedPoints]:
        """`project` then `draw`: the pseudo-image float32 [3, H, W] and the projection with its counts."""
        projected = self.project(points)
        return self.draw(projected), projected


def align_frames(camera_times: Any, radar_times: Any, max_dt_s: float) -> np.ndarray:
    """int64 [camera frames]: the radar frame nearest in time to each camera frame, −1 where none is
    within ``max_dt_s`` (both times on the reference clock, s; ``radar_times`` increasing)."""
    cam = np.asarray(camera_times, dtype=np.float64).reshape(-1)
    rad = np.asarray(radar_times, dtype=np.float64).reshape(-1)
    if rad.size == 0:
        return np.full(cam.size, -1, np.int64)
    if rad.size > 1 and np.any(np.diff(rad) <= 0):
        raise DataFormatError("radar frame times are not increasing, expected one strictly increasing time per frame")
    hi = np.clip(np.searchsorted(rad, cam), 1, max(rad.size - 1, 1))
    lo = hi - 1 if rad.size > 1 else np.zeros_like(hi)
    hi = np.minimum(hi, rad.size - 1)
    nearest = np.where(np.abs(rad[lo] - cam) <= np.abs(rad[hi] - cam), lo, hi)
    return np.where(np.abs(rad[nearest] - cam) <= max_dt_s, nearest, -1).astype(np.int64)
