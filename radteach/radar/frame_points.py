"""Every radar frame's point cloud of a capture (`RadarPipeline` per frame), kept as one ragged table.

The fusion detectors draw each camera frame's radar points into a pseudo-image; they need all the
points of a frame in the radar frame (not only the tracked clusters that `track_frames` keeps).
`FramePoints` holds them as one `POINT_DTYPE` array plus per-frame offsets, saved as one ``.npz``; with
``keep_rd`` also every frame's range-Doppler map (the RCF-style detector's micro-Doppler patches).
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
    frame in ``points``; points: `POINT_DTYPE` [M] (radar frame, SI units). rd: float16 [F, D, R] each
    frame's range-Doppler power (dB, Doppler fftshifted: zero velocity in the middle row) and rd_range_m:
    float32 [R] the range of each column, or both None."""

    t: np.ndarray
    start: np.ndarray
    count: np.ndarray
    points: np.ndarray
    rd: np.ndarray | None = None
    rd_range_m: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.t)

    def frame(self, i: int) -> np.ndarray:
        """`POINT_DTYPE` [n] points of frame ``i``."""
        s = int(self.start[i])
        return self.points[s : s + int(self.count[i])]

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        maps = {} if self.rd is None else {"rd": self.rd, "rd_range_m": self.rd_range_m}
        with open(path, "xb") as f:
            np.savez_compressed(f, t=self.t, start=self.start, count=self.count, points=self.points, **maps)
        return path

    @classmethod
    def load(cls, path: str | Path) -> FramePoints:
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                maps = (z["rd"], z["rd_range_m"]) if "rd" in z.files else (None, None)
                out = cls(z["t"], z["start"], z["count"], z["points"], *maps)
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
    keep_rd: bool = False,
) -> FramePoints:
    """Run the front end on a capture (chunks ``[n, loops, tx, rx, samples]``, frame ``i`` at ``times[i]``);
    ``keep_rd``: keep every frame's range-Doppler map too."""
    pipe = RadarPipeline(cfg, settings or RadarSettings())
    parts: list[np.ndarray] = []
    maps: list[np.ndarray] = []
    frame = 0
    for chunk in chunks:
        for cube in chunk:
            if frame >= len(times):
                raise DataFormatError(f"capture has more frames than its {len(times)} frame times")
            result = pipe.process(cube, frame, float(times[frame]), return_rd=keep_rd)
            parts.append(result.points)
            if keep_rd:
                maps.append(result.rd_map.astype(np.float16))
            frame += 1
            if on_frame:
                on_frame(frame)
    count = np.array([len(p) for p in parts], dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64) if len(count) else np.zeros(0, np.int64)
    points = np.concatenate(parts) if parts else np.zeros(0, POINT_DTYPE)
    rd = (np.stack(maps), pipe.range_m.astype(np.float32)) if maps else (None, None)
    return FramePoints(np.asarray(times[:frame], dtype=np.float64), start, count, points, *rd)
