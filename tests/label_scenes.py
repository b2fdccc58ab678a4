"""Hand-made camera and radar tracks for the labeler tests: known paths, known partners, known offsets."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from radteach.camera.types import NUM_KEYPOINTS, CameraTracks
from radteach.label.align import RadarTracks

CLASSES = ("walking", "running", "falling", "unknown")
CAMERA_FPS = 15.0
RADAR_FPS = 20.0

Path = Callable[[np.ndarray], np.ndarray]  # t [K] (s) -> ground positions [K, 2] (m)


def velocity(path: Path, t: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """Central-difference velocity of a path (m/s), [K, 2]."""
    t = np.asarray(t, dtype=np.float64)
    return (path(t + h) - path(t - h)) / (2 * h)


def one_hot(index: int, n: int = len(CLASSES)) -> np.ndarray:
    out = np.zeros(n, np.float32)
    out[index] = 1.0
    return out


@dataclass
class CamTrack:
    """One camera track: id, times (s), ground [K, 2] (m), probabilities [K, C] (or one row for all)."""

    track_id: int
    t: np.ndarray
    ground: np.ndarray
    prob: np.ndarray


def camera_tracks(tracks: list[CamTrack], fps: float = CAMERA_FPS) -> CameraTracks:
    """CameraTracks with rows ordered by frame, then track id."""
    t = np.concatenate([tr.t for tr in tracks])
    tid = np.concatenate([np.full(tr.t.size, tr.track_id) for tr in tracks])
    ground = np.concatenate([tr.ground for tr in tracks])
    prob = np.concatenate([np.broadcast_to(np.float32(tr.prob), (tr.t.size, len(CLASSES))) for tr in tracks])
    order = np.lexsort((tid, t))
    n = t.size
    return CameraTracks(
        t=t[order],
        frame=np.round(t[order] * fps).astype(np.int64),
        track_id=tid[order],
        box=np.tile(np.array([10.0, 10.0, 50.0, 150.0], np.float32), (n, 1)),
        score=np.ones(n, np.float32),
        keypoints=np.zeros((n, NUM_KEYPOINTS, 3), np.float32),
        ground=ground[order],
        activity_prob=prob[order],
        classes=CLASSES,
    )


def radar_tracks(tracks: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]], where: str = "radar") -> RadarTracks:
    """RadarTracks from (id, t [K], positions [K, 2], velocities [K, 2]); rows by frame, then id, like tracks.npz."""
    t = np.concatenate([tr[1] for tr in tracks])
    tid = np.concatenate([np.full(tr[1].size, tr[0]) for tr in tracks])
    pos = np.concatenate([tr[2] for tr in tracks])
    vel = np.concatenate([tr[3] for tr in tracks])
    order = np.lexsort((tid, t))
    frame = np.round(t[order] * RADAR_FPS).astype(np.int64)
    return RadarTracks(
        t[order], tid[order], pos[order, 0], pos[order, 1], vel[order, 0], vel[order, 1], frame=frame, where=where
    )


def wandering_path(rng: np.random.Generator, centre=(0.0, 0.0), speed: float = 1.0) -> Path:
    """A smooth curved walk: per axis a sum of three sinusoids, 0.05–0.35 Hz, speeds about ``speed`` m/s."""
    f = rng.uniform(0.05, 0.35, (3, 2))
    a = rng.uniform(0.5, 1.5, (3, 2)) * speed
    ph = rng.uniform(0, 2 * np.pi, (3, 2))
    c = np.asarray(centre, dtype=np.float64)

    def path(t: np.ndarray) -> np.ndarray:
        tt = np.asarray(t, dtype=np.float64)[:, None, None]
        return c + np.sum(a / (2 * np.pi * f) * np.sin(2 * np.pi * f * tt + ph), axis=1)

    return path


def offset_scene(offset_s: float, seed: int = 0, duration_s: float = 60.0, people: int = 3):
    """Curved walks seen by both sensors: camera at 15 fps whose clock runs ``offset_s`` ahead, radar at
    20 fps; 2 cm camera and 3 cm radar position noise."""
    rng = np.random.default_rng(seed)
    tc = np.arange(0.0, duration_s, 1 / CAMERA_FPS)
    tr = np.arange(0.0, duration_s, 1 / RADAR_FPS)
    cams, rads = [], []
    for i in range(people):
        path = wandering_path(rng, centre=rng.uniform(-3, 3, 2))
        cams.append(CamTrack(i + 1, tc, path(tc - offset_s) + rng.normal(0, 0.02, (tc.size, 2)), one_hot(i % 4)))
        rads.append((10 + i, tr, path(tr) + rng.normal(0, 0.03, (tr.size, 2)), velocity(path, tr)))
    return radar_tracks(rads), camera_tracks(cams)
