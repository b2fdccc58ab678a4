"""Every radar frame's point cloud of a capture (`RadarPipeline` per frame), kept as one ragged table.

The fusion detectors draw each camera frame's radar points into a pseudo-image; they need all the
points of a frame in the radar frame (not only the tracked clusters that `track_frames` keeps).
`FramePoints` holds them as one `POINT_DTYPE` array plus per-frame offsets, saved as one ``.npz``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from radteach.errors import DataFormatError
from radteach.io.points import POINT_DTYPE
from radteach.io.ti_cfg import RadarConfig
from radteach.radar.pipeline import RadarPipeline, RadarSettings


@dataclass
class FramePoints:
    """t: float64 [F] frame start times (s, reference clock); start, count: int64 [F], the rows of each
    frame in ``points``; points: `POINT_DTYPE` [M] (radar frame, SI units)."""

    t: np.ndarray
    start: np.ndarray
    count: np.ndarray
    points: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def frame(self, i: int) -> np.ndarray:
        """`POINT_DTYPE` [n] points of frame ``i``."""
        s = int(self.start[i])
        return self.points[s : s + int(self.count[i])]

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        with open(path, "xb") as f:
            np.savez_compressed(f, t=self.t, start=self.start, count=self.count, points=self.points)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FramePoints:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                out = cls(z["t"], z["start"], z["count"], z["points"])
        except (OSError, KeyError, ValueError) as e:
            raise DataFormatError(f"{path}: not a frame_points.npz file ({e})") from e
        if out.points.dtype != POINT_DTYPE or not (len(out.t) == len(out.start) == len(out.count)):
            raise DataFormatError(f"{path}: arrays of unequal length or points of another dtype, expected POINT_DTYPE")
        return out


def capture_points(
    cfg: RadarConfig,
    chunks: Iterable[np.ndarray],
    times: np.ndarray,
    settings: RadarSettings | None = None,
    on_frame: Callable[[int], None] | None = None,
) -> FramePoints:
    """Run the front end on a capture (chunks ``[n, loops, tx, rx, samples]``, frame ``i`` at ``times[i]``)."""
    pipe = RadarPipeline(cfg, settings or RadarSettings())
    parts: list[np.ndarray] = []
    frame = 0
    for chunk in chunks:
        for cube in chunk:
            if frame >= len(times):
                raise DataFormatError(f"capture has more frames than its {len(times)} frame times")
            parts.append(pipe.process(cube, frame, float(times[frame])).points)
            frame += 1
            if on_frame:
                on_frame(frame)
    count = np.array([len(p) for p in parts], dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64) if len(count) else np.zeros(0, np.int64)
    points = np.concatenate(parts) if parts else np.zeros(0, POINT_DTYPE)
    return FramePoints(np.asarray(times[:frame], dtype=np.float64), start, count, points)
