"""Hand-built `TrackFrames` for the labeled-window tests: values that say where they came from.

Every row's ``rd`` is filled with ``100 · track + frame`` and its ``spec`` column ``s`` with
``100 · track + frame + s / 4``; point ``k`` of a row is ``(dx, dy, z, velocity, snr_db)`` =
``(100 · track + frame, k, 0.1 · k, 0.5, 10 + k)``. Rows are in frame order, tracks interleaved, as
`radteach.radar.track_frames` writes them.
"""

from __future__ import annotations

import numpy as np

from radteach.radar.track_frames import TrackFrames

D, R, S, F = 64, 16, 5, 64


def make_frames(
    tracks: dict[int, list[int]], points_per_row=lambda track, frame: 2, t0: float = 0.0, frame_time: float = 0.05
) -> TrackFrames:
    """TrackFrames with one row per (track, frame) in ``tracks`` (track id → its frames)."""
    pairs = sorted(((f, tid) for tid, frames in tracks.items() for f in frames))
    frame = np.array([f for f, _ in pairs], dtype=np.int64)
    track_id = np.array([tid for _, tid in pairs], dtype=np.int64)
    n = len(pairs)
    counts = np.array([points_per_row(tid, f) for f, tid in pairs], dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    pts = [
        np.array([[100 * tid + f, k, 0.1 * k, 0.5, 10 + k] for k in range(c)], dtype=np.float32).reshape(c, 5)
        for (f, tid), c in zip(pairs, counts, strict=True)
    ]
    code = (100 * track_id + frame).astype(np.float64)
    rd = np.broadcast_to(code[:, None, None], (n, D, R)).astype(np.float16)
    spec = (code[:, None, None] + np.arange(S)[None, :, None] / 4 + np.zeros((1, 1, F))).astype(np.float16)
    zeros = np.zeros(n)
    return TrackFrames(
        frame=frame,
        t=t0 + frame_time * frame,
        track_id=track_id,
        x=zeros,
        y=zeros,
        vx=zeros,
        vy=zeros,
        num_points=counts,
        point_start=start,
        points=np.concatenate(pts) if n else np.zeros((0, 5), np.float32),
        rd=rd,
        spec=spec,
        spec_velocity=np.linspace(-2, 2, F),
    )
