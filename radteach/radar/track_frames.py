"""Per tracked object and radar frame: what a radar student needs, in world coordinates.

`track_frames(cfg, chunks, times, calib, settings)` runs `RadarPipeline` per frame, moves the
cluster centroids into the world frame (the session's radar pose), tracks them on the floor with
`Tracker`, and keeps for every confirmed track and frame:

- the track's filtered world position and velocity;
- the points of its associated cluster (world x, y relative to the track, world z above the floor,
  radial velocity, SNR), none when the track coasted;
- a crop of the range-Doppler map ``[doppler, range]`` (dB) around the track's range;
- its micro-Doppler columns for that frame ``[columns, doppler]`` (dB): the range-gated, beamformed
  slow time of `radar.microdoppler`, so consecutive frames concatenate into a spectrogram.

The output is columnar (`TrackFrames`), saved as one ``.npz``; nothing here knows about cameras.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from radteach.errors import DataFormatError
from radteach.io.session import CameraCalibration
from radteach.io.ti_cfg import RadarConfig
from radteach.radar.microdoppler import gated_slow_time, spectrogram
from radteach.radar.pipeline import RadarPipeline, RadarSettings
from radteach.radar.track import Tracker

POINT_FEATURES = ("dx", "dy", "z", "velocity", "snr_db")


@dataclass
class TrackFrames:
    """One row per (confirmed radar track, radar frame); points in a separate ragged table.

    frame: int64 [N]; t: float64 [N] (s, reference clock); track_id: int64 [N].
    x, y, vx, vy: float64 [N], filtered world position (m) and velocity (m/s) on the floor.
    num_points: int64 [N], points of the associated cluster (0 when coasted).
    point_start: int64 [N], first row of this row's points in ``points`` (rows are contiguous).
    points: float32 [M, 5], columns `POINT_FEATURES`: dx, dy (m, world, relative to the track),
        z (m above the floor), radial velocity (m/s), SNR (dB).
    rd: float16 [N, D, R], range-Doppler crop (dB), zero Doppler at D // 2, the track's range bin at R // 2.
    spec: float16 [N, S, F], micro-Doppler columns of the frame (dB), zero velocity at F // 2.
    spec_velocity: float64 [F], the velocity of each spectrogram bin (m/s).
    """

    frame: np.ndarray
    t: np.ndarray
    track_id: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    num_points: np.ndarray
    point_start: np.ndarray
    points: np.ndarray
    rd: np.ndarray
    spec: np.ndarray
    spec_velocity: np.ndarray

    def __len__(self) -> int:
        return len(self.frame)

    def points_of(self, row: int) -> np.ndarray:
        """float32 [n, 5] points of one row."""
        s = int(self.point_start[row])
        return self.points[s : s + int(self.num_points[row])]

    def columns(self) -> dict[str, np.ndarray]:
        """The per-row columns as a dict (the radar tracks table the labeler reads)."""
        return {k: getattr(self, k) for k in ("frame", "t", "track_id", "x", "y", "vx", "vy")}

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        with open(path, "xb") as f:
            np.savez_compressed(f, **{fl.name: getattr(self, fl.name) for fl in fields(self)})
        return path

    @classmethod
    def load(cls, path: str | Path) -> TrackFrames:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                return cls(**{fl.name: z[fl.name] for fl in fields(cls)})
        except (OSError, KeyError, ValueError) as e:
            raise DataFormatError(f"{path}: not a track_frames.npz file ({e})") from e


def _crop(a: np.ndarray, centre: int, half: int, axis: int) -> np.ndarray:
    """``2 · half`` bins of ``a`` along ``axis`` centred on ``centre``, edge bins repeated past the ends."""
    idx = np.clip(np.arange(centre - half, centre + half), 0, a.shape[axis] - 1)
    return np.take(a, idx, axis=axis)


def track_frames(
    cfg: RadarConfig,
    chunks: Iterable[np.ndarray],
    times: np.ndarray,
    calib: CameraCalibration,
    settings: RadarSettings | None = None,
    rd_half_range_bins: int = 8,
    on_frame: Callable[[int], None] | None = None,
) -> TrackFrames:
    """Process a capture (chunks ``[n, loops, tx, rx, samples]``, frame ``i`` at ``times[i]``)."""
    settings = settings or RadarSettings()
    pipe = RadarPipeline(cfg, settings)
    tracker = Tracker(settings.tracker)
    R_wr = calib.R_world_radar
    pos = np.asarray(calib.radar_pose.position, dtype=np.float64)
    rows: list[tuple] = []
    points: list[np.ndarray] = []
    rds: list[np.ndarray] = []
    specs: list[np.ndarray] = []
    n_points = 0
    velocity = np.zeros(0)
    frame = 0
    for chunk in chunks:
        for cube in chunk:
            t = float(times[frame])
            res = pipe.process(cube, frame, t, return_rd=True, return_range_cube=True)
            clusters = res.clusters.copy()
            if len(clusters):
                c = np.column_stack([clusters["x"], clusters["y"], clusters["z"]]).astype(np.float64)
                w = c @ R_wr.T + pos
                clusters["x"], clusters["y"], clusters["z"] = w[:, 0], w[:, 1], w[:, 2]
            pts = res.points
            pw = (
                (np.column_stack([pts["x"], pts["y"], pts["z"]]).astype(np.float64) @ R_wr.T + pos)
                if len(pts)
                else None
            )
            for track in tracker.update(clusters, t):
                s = track.state
                cluster = track.associations[-1] if track.misses == 0 else -1
                if cluster >= 0 and pw is not None:
                    mine = res.labels == cluster
                    p = np.column_stack(
                        [
                            pw[mine, 0] - s[0],
                            pw[mine, 1] - s[1],
                            pw[mine, 2],
                            pts["velocity"][mine],
                            pts["snr_db"][mine],
                        ]
                    ).astype(np.float32)
                else:
                    p = np.zeros((0, len(POINT_FEATURES)), np.float32)
                d = track.dim
                rows.append((frame, t, track.id, s[0], s[1], s[d], s[d + 1], len(p), n_points))
                points.append(p)
                n_points += len(p)
                # Range and direction of the track as the radar sees it.
                rel = R_wr.T @ (np.array([s[0], s[1], 1.0]) - pos)
                rel[2] = 0.0  # the tracker is on the floor; look at the array's height
                rng = float(np.linalg.norm(rel))
                rbin = int(round(rng / cfg.range_bin_m))
                rds.append(_crop(res.rd_map, rbin, rd_half_range_bins, axis=1).astype(np.float16))
                seg = gated_slow_time(
                    res.range_cube,
                    cfg.range_bin_m,
                    rng,
                    rel[0] / max(rng, 1e-6),
                    0.0,
                    pipe.array,
                    settings.microdoppler.gate_m,
                )
                _, velocity, spec = spectrogram(
                    [seg], np.array([t]), cfg.loop_time_s, cfg.wavelength_m, settings.microdoppler
                )
                specs.append(spec.astype(np.float16))
            frame += 1
            if on_frame:
                on_frame(frame)
    if not rows:
        d = pipe.doppler_bins.size
        nf = settings.microdoppler.nfft
        cols = 1 + max(0, (cfg.num_loops - settings.microdoppler.nperseg)) // (
            settings.microdoppler.nperseg - settings.microdoppler.noverlap
        )
        return TrackFrames(
            *(np.zeros(0, dt) for dt in (np.int64, np.float64, np.int64) + (np.float64,) * 4),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
            np.zeros((0, len(POINT_FEATURES)), np.float32),
            np.zeros((0, d, 2 * rd_half_range_bins), np.float16),
            np.zeros((0, cols, nf), np.float16),
            velocity,
        )
    a = np.array(rows, dtype=np.float64)
    return TrackFrames(
        frame=a[:, 0].astype(np.int64),
        t=a[:, 1],
        track_id=a[:, 2].astype(np.int64),
        x=a[:, 3],
        y=a[:, 4],
        vx=a[:, 5],
        vy=a[:, 6],
        num_points=a[:, 7].astype(np.int64),
        point_start=a[:, 8].astype(np.int64),
        points=np.concatenate(points) if n_points else np.zeros((0, len(POINT_FEATURES)), np.float32),
        rd=np.stack(rds),
        spec=np.stack(specs),
        spec_velocity=np.asarray(velocity, dtype=np.float64),
    )
