"""Tracking people on the floor from the camera: `GroundTracker` gives each detection a stable id.

The filter is the radar's (`radteach.radar.track.Tracker`: constant-velocity Kalman filters on
x, y, gated Hungarian assignment, M-of-N birth, deletion after K misses), fed with the detections'
ground positions (world metres, `radteach.camera.calib.ground_positions`). What differs is the
measurement noise: a monocular ground position is poor along the line of sight, where a pixel of
foot-point jitter moves the point by ``r² / (f · H)`` at distance r (camera height H, focal length f),
and good across it. Given the camera's position, each measurement's covariance therefore has the std
``measurement_noise + range_noise_per_m · r`` along the camera→person direction and
``measurement_noise + lateral_noise_per_m · r`` across it; without it, ``measurement_noise`` on both axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from radteach.errors import ConfigError
from radteach.radar.track import Tracker, TrackerSettings
from radteach.validation import is_int, is_real

_MEAS_DTYPE = np.dtype([("cluster", np.int64), ("x", np.float64), ("y", np.float64)])


@dataclass
class GroundTrackerSettings:
    """Camera tracker settings (config group ``teacher.tracker``); defaults for a 15 fps camera.

    process_noise: white-acceleration spectral density q of a walking person, m²/s³ (>= 0).
    measurement_noise: std of a ground position per axis near the camera, m (> 0): the foot point's
        own spread (feet apart, box jitter).
    range_noise_per_m: growth of the std along the line of sight per metre of distance from the camera (>= 0).
    lateral_noise_per_m: growth of the std across the line of sight per metre of distance (>= 0).
    gate_chi2: gate on the squared Mahalanobis distance; None → chi-square 99 % for 2 dof (9.21).
    birth_hits, birth_window: M of N; a new track is confirmed after M detections in its first N frames.
    max_misses: a confirmed track is deleted at this many consecutive frames without a detection
        (15 = 1 s at 15 fps: bridges a short occlusion or a missed detection).
    initial_velocity_std: std of each velocity component of a new track, m/s (> 0).
    """

    process_noise: float = 1.0
    measurement_noise: float = 0.1
    range_noise_per_m: float = 0.03
    lateral_noise_per_m: float = 0.01
    gate_chi2: float | None = None
    birth_hits: int = 3
    birth_window: int = 5
    max_misses: int = 15
    initial_velocity_std: float = 1.5

    def __post_init__(self) -> None:
        where = "teacher.tracker"
        for name, strict, unit in (
            ("process_noise", False, "m²/s³"),
            ("measurement_noise", True, "m"),
            ("range_noise_per_m", False, "m per m"),
            ("lateral_noise_per_m", False, "m per m"),
            ("initial_velocity_std", True, "m/s"),
        ):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or (value <= 0 if strict else value < 0):
                relation = ">" if strict else ">="
                raise ConfigError(f"{where}.{name} is {value!r}, expected a number {relation} 0 ({unit})")
        if self.gate_chi2 is not None and (
            not is_real(self.gate_chi2) or not math.isfinite(self.gate_chi2) or self.gate_chi2 <= 0
        ):
            raise ConfigError(f"{where}.gate_chi2 is {self.gate_chi2!r}, expected null or a number > 0")
        if not is_int(self.birth_hits) or self.birth_hits < 1:
            raise ConfigError(f"{where}.birth_hits is {self.birth_hits!r}, expected an integer >= 1")
        if not is_int(self.birth_window) or self.birth_window < self.birth_hits:
            raise ConfigError(
                f"{where}.birth_window is {self.birth_window!r}, expected an integer >= birth_hits ({self.birth_hits})"
            )
        if not is_int(self.max_misses) or self.max_misses < 1:
            raise ConfigError(f"{where}.max_misses is {self.max_misses!r}, expected an integer >= 1")

    def tracker_settings(self) -> TrackerSettings:
        """The equivalent 2-D `TrackerSettings` (measurement_noise is the near-camera std)."""
        return TrackerSettings(
            dim=2,
            process_noise=float(self.process_noise),
            measurement_noise=float(self.measurement_noise),
            gate_chi2=self.gate_chi2,
            birth_hits=int(self.birth_hits),
            birth_window=int(self.birth_window),
            max_misses=int(self.max_misses),
            initial_velocity_std=float(self.initial_velocity_std),
        )


class GroundTracker:
    """Stable ids for people's ground positions, one camera frame at a time.

    camera_xy: the camera's world x, y (m; e.g. ``radteach.camera.calib.camera_centre_world(calib)[:2]``);
    it orients the distance-dependent noise. None → isotropic ``measurement_noise``.

    After each `update`, ``filtered_xy`` holds float64 [n, 2], the Kalman posterior position of each
    detection's track (NaN where the id is 0), and `tracker` exposes the tracks with their histories.
    """

    def __init__(self, settings: GroundTrackerSettings | None = None, camera_xy: Any | None = None) -> None:
        self.settings = GroundTrackerSettings() if settings is None else settings
        self.camera_xy = None
        if camera_xy is not None:
            xy = np.asarray(camera_xy, dtype=np.float64).reshape(-1)
            if xy.shape != (2,) or not np.isfinite(xy).all():
                raise ValueError(f"GroundTracker: camera_xy is {camera_xy!r}, expected finite world x, y (m)")
            self.camera_xy = xy
        self.tracker = Tracker(self.settings.tracker_settings())
        self.filtered_xy = np.zeros((0, 2))

    def reset(self) -> None:
        """Forget every track and the time; ids start again at 1."""
        self.tracker.reset()
        self.filtered_xy = np.zeros((0, 2))

    def measurement_cov(self, xy: np.ndarray) -> np.ndarray:
        """Covariance of ground positions ``xy`` [m, 2] (m), float64 [m, 2, 2] (m²); see the module docstring."""
        s = self.settings
        m = len(xy)
        if self.camera_xy is None:
            return np.broadcast_to(np.eye(2) * s.measurement_noise**2, (m, 2, 2)).copy()
        d = xy - self.camera_xy
        r = np.hypot(d[:, 0], d[:, 1])
        e = np.where(r[:, None] > 1e-9, d / np.maximum(r, 1e-9)[:, None], np.array([1.0, 0.0]))
        along = (s.measurement_noise + s.range_noise_per_m * r) ** 2
        across = (s.measurement_noise + s.lateral_noise_per_m * r) ** 2
        ee = e[:, :, None] * e[:, None, :]
        return along[:, None, None] * ee + across[:, None, None] * (np.eye(2) - ee)

    def update(self, t: float, ground_xy: Any) -> np.ndarray:
        """Advance to time ``t`` (s, increasing) with one frame's ground positions [n, 2] (world m).

        Returns int64 [n]: the confirmed track id of each detection, 0 where it is not assigned, starts
        a tentative track, or is NaN (NaN rows are not measurements).
        """
        xy = np.asarray(ground_xy, dtype=np.float64)
        if xy.size == 0:
            xy = xy.reshape(0, 2)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"GroundTracker.update: ground_xy has shape {list(xy.shape)}, expected [n, 2] (world m)")
        n = len(xy)
        rows = np.flatnonzero(np.isfinite(xy).all(axis=1))
        meas = np.zeros(len(rows), _MEAS_DTYPE)
        meas["cluster"], meas["x"], meas["y"] = rows, xy[rows, 0], xy[rows, 1]
        confirmed = self.tracker.update(meas, t, self.measurement_cov(xy[rows]))
        ids = np.zeros(n, np.int64)
        filtered = np.full((n, 2), np.nan)
        for track in confirmed:
            j = track.associations[-1]  # the row given this update, −1 if coasting
            if j >= 0:
                ids[j] = track.id
                filtered[j] = track.position
        self.filtered_xy = filtered
        return ids
