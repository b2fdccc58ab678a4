"""Time alignment of radar tracks to the camera's frame times (the seed paper's Figure 2 and Equation 1).

The camera's frame times are the reference grid. A radar track's ground position at a camera time τ is

* **offline** (``streaming=False``): linearly interpolated between the two radar samples around τ;
  past the newest radar sample (or across a gap longer than ``max_gap_s``) extrapolated from the
  last sample's position and velocity, ``p(τ) = p_j + v_j · (τ − t_j)``;
* **streaming** (``streaming=True``): only samples at or before τ are used, so τ is always
  extrapolated from the newest sample ``j`` with ``t_j <= τ`` with its velocity (exact at ``t_j = τ``).
  This is the paper's Equation 1: the next radar sample is predicted from position and velocity,
  ``S_f(n) = S_r(n−1) + v · Δt``, and the estimate at the camera time is the linear interpolation
  between ``S_r(n−1)`` and ``S_f(n)``, which is the same straight line. It never looks ahead.

Times before a track's first sample, or more than ``max_extrapolation_s`` past the sample that would
be extrapolated, are outside the track's life and give NaN. Positions are world metres on the floor,
times seconds on the session's reference clock (the radar's; DESIGN.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from radteach.camera.types import CameraTracks
from radteach.errors import DataFormatError

RADAR_COLUMNS = ("t", "track_id", "x", "y", "vx", "vy")


@dataclass
class RadarTracks:
    """Radar tracks as a columnar table: one row per (radar frame, confirmed track), like ``tracks.npz``.

    t: float64 [N], frame time on the reference clock (s).
    track_id: int64 [N], stable track id.
    x, y: float64 [N], filtered ground position in world coordinates (m).
    vx, vy: float64 [N], filtered ground velocity (m/s).
    frame: int64 [N], radar frame index; None → the rank of ``t`` among the distinct frame times.
    where: names the session or file in error messages.

    Validated on construction (DataFormatError naming ``where``): equal lengths, finite values, and
    within each track strictly increasing ``t`` in row order.
    """

    t: np.ndarray
    track_id: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    frame: np.ndarray | None = None
    where: str = "radar tracks"

    def __post_init__(self) -> None:
        cols = {}
        for name in RADAR_COLUMNS:
            value = np.asarray(getattr(self, name))
            if value.ndim != 1:
                raise DataFormatError(
                    f"{self.where}: radar tracks column '{name}' has shape {value.shape}, expected 1-D"
                )
            cols[name] = value
        lengths = {name: len(v) for name, v in cols.items()}
        if len(set(lengths.values())) > 1:
            raise DataFormatError(
                f"{self.where}: radar tracks columns differ in length {lengths}, expected equal lengths"
            )
        try:
            self.t = cols["t"].astype(np.float64)
            for name in ("x", "y", "vx", "vy"):
                setattr(self, name, cols[name].astype(np.float64))
            track_id = cols["track_id"]
            if track_id.size and not np.all(np.isfinite(track_id.astype(np.float64))):
                raise ValueError("non-finite track ids")
            if track_id.size and np.any(track_id.astype(np.float64) != np.round(track_id.astype(np.float64))):
                raise ValueError("non-integer track ids")
            self.track_id = track_id.astype(np.int64)
        except (TypeError, ValueError) as exc:
            raise DataFormatError(f"{self.where}: radar tracks are not numeric ({exc}), expected numbers") from None
        if self.frame is None:
            self.frame = np.unique(self.t, return_inverse=True)[1].astype(np.int64).reshape(-1)
        else:
            frame = np.asarray(self.frame)
            if frame.shape != self.t.shape:
                raise DataFormatError(
                    f"{self.where}: radar tracks column 'frame' has shape {frame.shape}, expected ({len(self.t)},)"
                )
            self.frame = frame.astype(np.int64)
        self.validate(self.where)

    def validate(self, where: str) -> None:
        """Raise DataFormatError naming ``where`` unless values are finite and per-track times strictly increase."""
        for name in ("t", "x", "y", "vx", "vy"):
            bad = np.flatnonzero(~np.isfinite(getattr(self, name)))
            if bad.size:
                i = int(bad[0])
                raise DataFormatError(
                    f"{where}: radar tracks column '{name}' is {getattr(self, name)[i]} at row {i} "
                    f"(track {self.track_id[i]}), expected finite values"
                )
        order = np.argsort(self.track_id, kind="stable")
        same = self.track_id[order][1:] == self.track_id[order][:-1]
        step = np.diff(self.t[order])
        bad = np.flatnonzero(same & ~(step > 0))
        if bad.size:
            i, j = int(order[bad[0]]), int(order[bad[0] + 1])
            raise DataFormatError(
                f"{where}: radar track {self.track_id[j]} has t={self.t[j]:.6g} s at row {j} after t={self.t[i]:.6g} s "
                f"at row {i}, expected strictly increasing timestamps per track"
            )

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def from_columns(cls, columns: Mapping[str, np.ndarray], where: str) -> RadarTracks:
        """From a columnar mapping such as ``np.load("tracks.npz")``; extra columns (z, vz) are ignored."""
        missing = [name for name in RADAR_COLUMNS if name not in columns]
        if missing:
            raise DataFormatError(
                f"{where}: radar tracks lack columns {missing}, expected {list(RADAR_COLUMNS)} (+ optional 'frame')"
            )
        frame = columns["frame"] if "frame" in columns else None
        return cls(*(columns[name] for name in RADAR_COLUMNS), frame=frame, where=where)

    @classmethod
    def from_table(cls, table: object, where: str) -> RadarTracks:
        """From any object with the columns as attributes, e.g. `radteach.radar.track_frames.TrackFrames`."""
        missing = [name for name in (*RADAR_COLUMNS, "frame") if not hasattr(table, name)]
        if missing:
            raise DataFormatError(
                f"{where}: radar table lacks columns {missing}, expected {list(RADAR_COLUMNS)} + frame"
            )
        return cls(*(getattr(table, name) for name in RADAR_COLUMNS), frame=table.frame, where=where)

    @classmethod
    def load(cls, path: str | Path) -> RadarTracks:
        """Read a ``tracks.npz`` written by ``python -m radteach dsp`` (data_schema/dsp_outputs.md)."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                return cls.from_columns({k: z[k] for k in z.files}, where=str(path))
        except (OSError, ValueError) as exc:
            raise DataFormatError(f"{path}: not a tracks.npz file ({exc})") from None

    @classmethod
    def empty(cls, where: str = "radar tracks") -> RadarTracks:
        z = np.zeros(0)
        return cls(z, z.astype(np.int64), z, z, z, z, frame=z.astype(np.int64), where=where)

    def select(self, rows: np.ndarray) -> RadarTracks:
        """The rows given by a boolean mask or index array, in that order."""
        return RadarTracks(
            self.t[rows], self.track_id[rows], self.x[rows], self.y[rows], self.vx[rows], self.vy[rows],
            frame=self.frame[rows], where=self.where,
        )  # fmt: skip

    def track_ids(self) -> np.ndarray:
        """Distinct track ids, sorted."""
        return np.unique(self.track_id)

    def track(self, track_id: int) -> RadarTracks:
        """One track's rows (in row order, which is time order)."""
        return self.select(np.flatnonzero(self.track_id == track_id))

    @property
    def position(self) -> np.ndarray:
        """float64 [N, 2], world x, y (m)."""
        return np.stack([self.x, self.y], axis=1)

    @property
    def velocity(self) -> np.ndarray:
        """float64 [N, 2], world vx, vy (m/s)."""
        return np.stack([self.vx, self.vy], axis=1)


def align_track(
    radar_track: RadarTracks,
    camera_times: np.ndarray,
    streaming: bool = False,
    max_extrapolation_s: float = 0.2,
    max_gap_s: float = math.inf,
) -> np.ndarray:
    """One radar track's ground position at the camera times (module docstring for the rules).

    radar_track: the rows of one track (`RadarTracks.track`).
    camera_times: float64 [K] (s), any order.
    streaming: use only radar samples at or before each camera time.
    max_extrapolation_s: furthest a position is extrapolated past the sample it starts from (s).
    max_gap_s: offline, consecutive samples further apart than this are not interpolated between (s).
    Returns float64 [K, 2], world x, y (m); NaN outside the track's life.
    """
    ids = np.unique(radar_track.track_id)
    if ids.size > 1:
        raise ValueError(f"align_track takes one track, got ids {ids.tolist()}")
    tau = np.asarray(camera_times, dtype=np.float64).reshape(-1)
    out = np.full((tau.size, 2), np.nan)
    t = radar_track.t
    if t.size == 0 or tau.size == 0:
        return out
    p, v = radar_track.position, radar_track.velocity
    j = np.searchsorted(t, tau, side="right") - 1  # newest sample at or before each camera time
    has = j >= 0
    jj = np.clip(j, 0, t.size - 1)
    exact = has & (t[jj] == tau)
    out[exact] = p[jj[exact]]
    rest = has & ~exact
    if not streaming:
        nxt = np.minimum(jj + 1, t.size - 1)
        between = rest & (jj + 1 < t.size) & (t[nxt] - t[jj] <= max_gap_s)
        w = ((tau[between] - t[jj[between]]) / (t[nxt[between]] - t[jj[between]]))[:, None]
        out[between] = (1.0 - w) * p[jj[between]] + w * p[nxt[between]]
        rest &= ~between
    dt = tau - t[jj]
    extrap = rest & (dt <= max_extrapolation_s)
    out[extrap] = p[jj[extrap]] + v[jj[extrap]] * dt[extrap, None]
    return out


def align_radar(
    radar: RadarTracks,
    times: np.ndarray,
    streaming: bool = False,
    max_extrapolation_s: float = 0.2,
    max_gap_s: float = math.inf,
) -> tuple[np.ndarray, np.ndarray]:
    """Every radar track at the times: (track ids int64 [M], positions float64 [M, K, 2], NaN outside a track)."""
    ids = radar.track_ids()
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    pos = np.full((ids.size, times.size, 2), np.nan)
    for i, tid in enumerate(ids):
        pos[i] = align_track(radar.track(int(tid)), times, streaming, max_extrapolation_s, max_gap_s)
    return ids, pos


def interpolate_rows(t: np.ndarray, values: np.ndarray, times: np.ndarray, max_gap_s: float = math.inf) -> np.ndarray:
    """Linear interpolation of ``values [n, ...]`` sampled at increasing ``t [n]`` at ``times [K]``.

    NaN before the first and after the last sample, and inside gaps longer than ``max_gap_s``
    (exact sample times always give their values). Returns float64 [K, ...].
    """
    values = np.asarray(values, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    out = np.full((times.size, *values.shape[1:]), np.nan)
    if t.size == 0:
        return out
    j = np.searchsorted(t, times, side="right") - 1
    jj = np.clip(j, 0, t.size - 1)
    exact = (j >= 0) & (t[jj] == times)
    out[exact] = values[jj[exact]]
    nxt = np.minimum(jj + 1, t.size - 1)
    between = (j >= 0) & ~exact & (jj + 1 < t.size) & (t[nxt] - t[jj] <= max_gap_s)
    w = (times[between] - t[jj[between]]) / (t[nxt[between]] - t[jj[between]])
    w = w.reshape(-1, *([1] * (values.ndim - 1)))
    out[between] = (1.0 - w) * values[jj[between]] + w * values[nxt[between]]
    return out


@dataclass
class CameraGrid:
    """Camera tracks on the camera's frame-time grid.

    times: float64 [K], distinct camera frame times, increasing, on the radar's clock after removing
        the residual offset (camera time − offset) (s).
    track_ids: int64 [L], camera track ids, sorted.
    positions: float64 [L, K, 2], world ground x, y (m); NaN where a track is absent (gaps up to
        ``max_gap_s`` inside a track are linearly interpolated).
    frame_period_s: median step of ``times`` (s).
    """

    times: np.ndarray
    track_ids: np.ndarray
    positions: np.ndarray
    frame_period_s: float


def camera_grid(camera: CameraTracks, offset_s: float = 0.0, max_gap_s: float = math.inf) -> CameraGrid:
    """Put the camera tracks on their frame-time grid (times shifted by ``−offset_s``).

    Gaps inside a track up to ``max_gap_s`` are interpolated (0: none, as streaming needs: filling a
    gap uses the row after it). The rows of each track must have strictly increasing times (the
    labeler checks this first).
    """
    times = np.unique(camera.t) - offset_s
    ids = camera.track_ids()
    pos = np.full((ids.size, times.size, 2), np.nan)
    for i, tid in enumerate(ids):
        rows = np.flatnonzero(camera.track_id == tid)
        rows = rows[np.argsort(camera.t[rows], kind="stable")]
        pos[i] = interpolate_rows(camera.t[rows] - offset_s, camera.ground[rows], times, max_gap_s)
    period = float(np.median(np.diff(times))) if times.size > 1 else math.nan
    return CameraGrid(times, ids, pos, period)
