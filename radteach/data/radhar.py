"""RadHAR windows as torch Datasets, the by-file split, and per-window features.

Windows are made as the RadHAR authors made them: 60 frames (about 2 s) with a stride of 10
frames, starting at frame 0, the last frame of a file not used (:func:`window_starts`). A window
is a batch item in the DESIGN batch format: ``mode="points"`` gives ``points`` [T, P, 5] + ``mask``;
``mode="voxels"`` gives ``voxels`` [T, 10, 32, 32] built on the fly for that item only
(:func:`radteach.data.voxels.voxelize_frames`).

The authors held out 20 % of the *windows* for validation, which puts overlapping windows of one
file on both sides; :func:`split_by_file` holds out whole files instead.

Training augmentation (:class:`Augment`, ``RadharWindows(augment=...)``; off by default, and the data
module gives it to the training windows only): RadHAR has few subjects and one radar placement, so a
training window is varied in ways the activity does not depend on: its start frame (jittered by up to
``time_shift`` frames, clipped to the recording), a rotation of x, y about the vertical axis through
the radar (a person at another azimuth: the range, hence the radial velocity, is unchanged), a scale of
x, y, z about the window's centroid (a taller or shorter person), Gaussian jitter of x, y, z per point,
and random point dropout. Velocity and intensity are never changed. Its random numbers come from
torch's generator, so ``seed_everything(..., workers=True)`` makes augmented runs repeat.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset

from radteach.data.voxels import BINNINGS, VOXEL_SHAPE, voxelize_frames
from radteach.errors import ConfigError
from radteach.io.radhar import ACTIVITIES, COLUMNS, Recording

MODES = ("points", "voxels")


@dataclass(frozen=True)
class Augment:
    """Training-only augmentation of RadHAR windows; every field 0 (the default) turns its part off.

    Fields:
        time_shift: the window's start frame moves by a uniform integer in ``[-time_shift, time_shift]``
            frames, clipped so the window stays inside the recording's usable frames (the stride's half,
            5 of 10, reaches every start between two regular windows).
        rotate_deg: x, y (radteach axes: x right, y forward) rotate about the vertical axis through the
            radar by a uniform angle in ``[-rotate_deg, rotate_deg]`` degrees, one angle per window: the
            person stands at another azimuth, at the same range, so the radial velocity still fits.
        scale: x, y, z of the real points scale about the window's centroid by a factor uniform in
            ``[1 - scale, 1 + scale]``, one per window (a taller or shorter person).
        jitter_m: Gaussian noise of this standard deviation (m) added to x, y, z of every real point.
        point_drop: each real point is dropped with this probability (its slot becomes padding; the
            points left keep their order and move to the front of the frame).

    Velocity (column 3) and intensity (column 4) are never changed; padding stays zeros with mask False.
    """

    time_shift: int = 0
    rotate_deg: float = 0.0
    scale: float = 0.0
    jitter_m: float = 0.0
    point_drop: float = 0.0

    def __post_init__(self) -> None:
        checks = (("time_shift", 0, None, "an integer >= 0"), ("rotate_deg", 0.0, 180.0, "a number in [0, 180]"),
                  ("scale", 0.0, 0.5, "a number in [0, 0.5]"), ("jitter_m", 0.0, 1.0, "a number in [0, 1] (m)"),
                  ("point_drop", 0.0, 0.9, "a number in [0, 0.9]"))
        for name, least, most, expected in checks:
            value = getattr(self, name)
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
            ok = ok and value >= least and (most is None or value <= most)
            if name == "time_shift":
                ok = ok and int(value) == value
            if not ok:
                raise ConfigError(f"data.augment.{name}: found {value!r}, expected {expected}")

    @property
    def active(self) -> bool:
        """Whether any part is on."""
        return any(getattr(self, f.name) for f in fields(self))

    @classmethod
    def from_config(cls, options: Augment | Mapping[str, Any] | None) -> Augment:
        """An :class:`Augment` from a mapping of its fields (Hydra's ``data.augment``), None (off) or
        itself; an unknown key is a ConfigError."""
        if options is None:
            return cls()
        if isinstance(options, Augment):
            return options
        if not isinstance(options, Mapping):
            raise ConfigError(f"data.augment: found {options!r}, expected a mapping of {', '.join(cls.names())}")
        unknown = sorted(set(options) - set(cls.names()))
        if unknown:
            raise ConfigError(f"data.augment: found key '{unknown[0]}', expected some of {', '.join(cls.names())}")
        return cls(**{str(k): v for k, v in options.items()})

    @classmethod
    def names(cls) -> list[str]:
        """The field names, in order."""
        return [f.name for f in fields(cls)]


def shifted_start(start: int, num_frames: int, length: int, time_shift: int, rng: np.random.Generator,
                  unused_tail: int = 1) -> int:
    """``start`` moved by a uniform integer in ``[-time_shift, time_shift]``, clipped to
    ``[0, num_frames - unused_tail - length]`` (the window stays among the frames windows may use)."""
    if time_shift <= 0:
        return int(start)
    last = int(num_frames) - int(unused_tail) - int(length)
    moved = int(start) + int(rng.integers(-time_shift, time_shift + 1))
    return int(min(max(moved, 0), max(last, 0)))


def augment_points(points: np.ndarray, mask: np.ndarray, aug: Augment, rng: np.random.Generator
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(points float32 [T, P, C], mask bool [T, P]) of one window after :class:`Augment`'s rotation,
    scale, jitter and dropout (in that order; the time shift is the caller's). Inputs are not changed;
    padding comes out as zeros with mask False, columns 3 and later are copied untouched."""
    out = np.array(points, dtype=np.float32, copy=True)
    mask = np.array(mask, dtype=bool, copy=True)
    xyz = out[..., :3].astype(np.float64)
    if aug.rotate_deg:
        theta = np.deg2rad(rng.uniform(-aug.rotate_deg, aug.rotate_deg))
        c, sn = np.cos(theta), np.sin(theta)
        x, y = xyz[..., 0].copy(), xyz[..., 1].copy()
        xyz[..., 0], xyz[..., 1] = c * x - sn * y, sn * x + c * y
    if aug.scale and mask.any():
        centre = xyz[mask].mean(axis=0)
        xyz = centre + (xyz - centre) * rng.uniform(1.0 - aug.scale, 1.0 + aug.scale)
    if aug.jitter_m:
        xyz = xyz + rng.normal(0.0, aug.jitter_m, size=xyz.shape)
    out[..., :3] = xyz
    if aug.point_drop:
        mask &= rng.random(mask.shape) >= aug.point_drop
        order = np.argsort(~mask, axis=1, kind="stable")  # kept points first, in their order
        out = np.take_along_axis(out, order[..., None], axis=1)
        mask = np.take_along_axis(mask, order, axis=1)
    out *= mask[..., None]
    return out, mask


def window_starts(num_frames: int, length: int = 60, stride: int = 10, unused_tail: int = 1) -> np.ndarray:
    """First frames (int64 [W]) of the windows of a file of ``num_frames`` frames.

    Windows start at 0, ``stride``, ... and must fit in the first ``num_frames - unused_tail``
    frames (the last frame of a file is not used). Note: the authors' loop
    (``while together_frames + i < total_frames`` with ``total_frames`` the *largest frame index*)
    actually leaves out the last two frames; ``unused_tail=2`` reproduces that exactly (it changes
    the window count only when ``num_frames - 1 - length`` is a multiple of ``stride``).
    """
    for name, value, least in (("length", length, 1), ("stride", stride, 1), ("unused_tail", unused_tail, 0)):
        if int(value) != value or value < least:
            raise ConfigError(f"{name}: found {value!r}, expected an integer >= {least}")
    usable = int(num_frames) - int(unused_tail)
    if usable < length:
        return np.empty(0, dtype=np.int64)
    return np.arange(0, usable - length + 1, stride, dtype=np.int64)


def select_points(points: np.ndarray, offsets: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Pad (or cut) each frame to ``max_points`` points: (float32 [F, P, C], bool mask [F, P]).

    A frame with more than ``P`` points keeps its ``P`` highest-intensity points (column 4; ties: the
    earlier point), in their file order; padding is zeros with ``mask`` False.
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    num_frames = len(offsets) - 1
    pts = np.asarray(points)[offsets[0]:offsets[-1]]
    local = offsets - offsets[0]
    counts = np.diff(local)
    frame = np.repeat(np.arange(num_frames), counts)
    out = np.zeros((num_frames, max_points, pts.shape[1]), dtype=np.float32)
    mask = np.zeros((num_frames, max_points), dtype=bool)
    if len(pts) == 0:
        return out, mask
    order = np.lexsort((-pts[:, 4].astype(np.float64), frame))  # by frame, then intensity descending
    rank = np.empty(len(pts), dtype=np.int64)
    rank[order] = np.arange(len(pts)) - local[frame[order]]
    keep = np.flatnonzero(rank < max_points)  # file order, grouped by frame
    kept_frame = frame[keep]
    first = np.searchsorted(kept_frame, np.arange(num_frames))
    slot = np.arange(len(keep)) - first[kept_frame]
    out[kept_frame, slot] = pts[keep]
    mask[kept_frame, slot] = True
    return out, mask


class RadharWindows(Dataset):
    """Windows of RadHAR recordings; item ``i`` is one window as a batch-format dict.

    Items:
        ``points`` float32 [T, P, 5] (columns :data:`radteach.io.radhar.COLUMNS`) and ``mask`` bool [T, P]
        (``mode="points"``), or ``voxels`` float32 [T, 10, 32, 32] (``mode="voxels"``);
        ``label`` int64 [] (index in :data:`ACTIVITIES`); ``weight`` float32 [] = 1 (hand labels);
        ``meta`` dict: ``file``, ``activity``, ``start_frame``, ``start_time`` (s), ``recording`` (index
        into ``recordings``).

    ``augment`` (:class:`Augment` or a mapping of its fields; None: off) varies every item it gives:
    for training windows only. With it off, items are exactly the windows of :attr:`index` and torch's
    generator is not drawn from; with it on, each item draws one seed from torch's generator. The
    time shift moves ``meta['start_frame']`` / ``start_time`` with the window; the label is the file's.
    In voxels mode only the time shift applies (the grids are built from the raw points).

    Attributes:
        index: int64 [W, 2]: (recording index, regular start frame) of every window.
    """

    def __init__(self, recordings: Sequence[Recording], mode: str = "points", length: int = 60, stride: int = 10,
                 max_points: int = 64, unused_tail: int = 1, binning: str = "authors",
                 voxel_shape: tuple[int, int, int] = VOXEL_SHAPE,
                 augment: Augment | Mapping[str, Any] | None = None) -> None:
        if mode not in MODES:
            raise ConfigError(f"mode: found '{mode}', expected one of {', '.join(MODES)}")
        if binning not in BINNINGS:
            raise ConfigError(f"binning: found '{binning}', expected one of {', '.join(BINNINGS)}")
        if int(max_points) != max_points or max_points < 1:
            raise ConfigError(f"max_points: found {max_points!r}, expected an integer >= 1")
        self.recordings = list(recordings)
        self.mode, self.length, self.stride = mode, int(length), int(stride)
        self.max_points, self.unused_tail = int(max_points), int(unused_tail)
        self.binning, self.voxel_shape = binning, tuple(voxel_shape)
        self.augment = Augment.from_config(augment)
        rows = [np.empty((0, 2), dtype=np.int64)]
        for r, rec in enumerate(self.recordings):
            starts = window_starts(rec.num_frames, self.length, self.stride, self.unused_tail)
            rows.append(np.stack([np.full(len(starts), r, dtype=np.int64), starts], axis=1))
        self.index = np.concatenate(rows)

    def __len__(self) -> int:
        return len(self.index)

    @property
    def labels(self) -> np.ndarray:
        """int64 [W]: the label of every window."""
        per_rec = np.array([rec.label for rec in self.recordings], dtype=np.int64)
        return per_rec[self.index[:, 0]] if len(self.index) else np.empty(0, dtype=np.int64)

    def window(self, i: int, start: int | None = None) -> tuple[Recording, np.ndarray, np.ndarray]:
        """(recording, points float32 [n, 5], offsets int64 [T + 1] into those points) of window ``i``
        (from frame ``start`` of its recording instead of the regular start when given)."""
        r, regular = (int(v) for v in self.index[i])
        start = regular if start is None else int(start)
        rec = self.recordings[r]
        offs = rec.frame_offsets[start:start + self.length + 1]
        return rec, rec.points[offs[0]:offs[-1]], offs - offs[0]

    def __getitem__(self, i: int) -> dict:
        if not -len(self) <= i < len(self):
            raise IndexError(f"window {i} of {len(self)}")
        r, start = (int(v) for v in self.index[i])
        rng = None
        if self.augment.active:
            rng = np.random.default_rng(int(torch.randint(0, 2**62, ()).item()))
            start = shifted_start(start, self.recordings[r].num_frames, self.length, self.augment.time_shift, rng,
                                  self.unused_tail)
        rec, pts, offs = self.window(i, start)
        item: dict = {}
        if self.mode == "points":
            p, m = select_points(pts, offs, self.max_points)
            if rng is not None:
                p, m = augment_points(p, m, self.augment, rng)
            item["points"], item["mask"] = torch.from_numpy(p), torch.from_numpy(m)
        else:
            item["voxels"] = torch.from_numpy(voxelize_frames(pts, offs, self.voxel_shape, self.binning))
        item["label"] = torch.tensor(rec.label, dtype=torch.int64)
        item["weight"] = torch.tensor(1.0, dtype=torch.float32)
        item["meta"] = {"file": rec.path, "activity": rec.activity, "start_frame": start,
                        "start_time": float(rec.frame_times[start]), "recording": r}
        return item


def collate_windows(items: Sequence[dict]) -> dict:
    """Stack the tensors of window items into a batch ([B, ...]); ``meta`` becomes a list of dicts."""
    if not items:
        raise ValueError("collate_windows: no items")
    batch = {key: torch.stack([it[key] for it in items]) for key in items[0] if key != "meta"}
    batch["meta"] = [it["meta"] for it in items]
    return batch


def split_by_file(recordings: Sequence[Recording], val_fraction: float = 0.2, seed: int = 0
                  ) -> tuple[list[int], list[int]]:
    """(train, val) indices into ``recordings``: whole files, stratified by activity.

    For each activity, ``round(val_fraction * n)`` of its ``n`` files (at least one when
    ``0 < val_fraction`` and ``n >= 2``, at most ``n - 1``) are drawn for validation with
    ``numpy.random.default_rng(seed)``; no file has windows on both sides.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ConfigError(f"val_fraction: found {val_fraction!r}, expected a number in [0, 1)")
    rng = np.random.default_rng(seed)
    train: list[int] = []
    val: list[int] = []
    labels = np.array([rec.label for rec in recordings], dtype=np.int64)
    for label in range(len(ACTIVITIES)):
        members = np.flatnonzero(labels == label)
        n = len(members)
        n_val = int(round(val_fraction * n))
        if val_fraction > 0 and n >= 2:
            n_val = min(max(n_val, 1), n - 1)
        else:
            n_val = min(n_val, max(n - 1, 0))
        chosen = rng.permutation(members)
        val += chosen[:n_val].tolist()
        train += chosen[n_val:].tolist()
    return sorted(train), sorted(val)


# ------------------------------------------------------------------------------------------ features
FRAME_FEATURES = ("count", "cx", "cy", "cz", "sx", "sy", "sz", "ex", "ey", "ez",
                  "v_mean", "v_std", "v_min", "v_max", "i_mean", "i_std")
"""Per-frame statistics: point count; centroid, spread (std) and extent (max - min) of x, y, z (m);
velocity mean, std, min, max (m/s); intensity mean, std (dB)."""
SUMMARIES = ("mean", "std", "min", "max", "q25", "q50", "q75")
FFT_SERIES = ("cz", "v_mean")
FFT_BINS = tuple(range(1, 9))


def window_feature_names() -> list[str]:
    """Names of the entries of :func:`window_features`' vector, in order."""
    names = [f"{f}_{s}" for f in FRAME_FEATURES for s in SUMMARIES]
    return names + [f"fft_{f}_{k}" for f in FFT_SERIES for k in FFT_BINS]


def frame_features(recording: Recording) -> np.ndarray:
    """float64 [F, len(FRAME_FEATURES)]: per-frame statistics of a recording (vectorised over frames)."""
    pts = recording.points.astype(np.float64)
    offsets = recording.frame_offsets
    counts = np.diff(offsets)
    num_frames = len(counts)
    frame = np.repeat(np.arange(num_frames), counts)
    n = counts.astype(np.float64)
    safe = np.maximum(n, 1.0)
    cols = {name: pts[:, i] for i, name in enumerate(COLUMNS)}
    mean = {k: np.bincount(frame, v, num_frames) / safe for k, v in cols.items()}
    std = {k: np.sqrt(np.maximum(np.bincount(frame, v * v, num_frames) / safe - mean[k] ** 2, 0.0))
           for k, v in cols.items()}
    nonempty = np.flatnonzero(counts > 0)
    starts = offsets[:-1][nonempty]
    lo = np.zeros((num_frames, 5))
    hi = np.zeros((num_frames, 5))
    if len(nonempty):
        lo[nonempty] = np.minimum.reduceat(pts, starts, axis=0)
        hi[nonempty] = np.maximum.reduceat(pts, starts, axis=0)
    out = [n, mean["x"], mean["y"], mean["z"], std["x"], std["y"], std["z"],
           hi[:, 0] - lo[:, 0], hi[:, 1] - lo[:, 1], hi[:, 2] - lo[:, 2],
           mean["velocity"], std["velocity"], lo[:, 3], hi[:, 3], mean["intensity"], std["intensity"]]
    return np.stack(out, axis=1)


def summarise_windows(frame_feats: np.ndarray, starts: np.ndarray, length: int = 60) -> np.ndarray:
    """float32 [W, D]: the window feature vectors (:func:`window_feature_names`) of windows starting at
    ``starts``, from per-frame features ``frame_feats`` [F, K]; vectorised over windows and frames."""
    starts = np.asarray(starts, dtype=np.int64)
    k = frame_feats.shape[1]
    if len(starts) == 0:
        return np.empty((0, len(window_feature_names())), dtype=np.float32)
    w = frame_feats[starts[:, None] + np.arange(length)[None, :]]  # [W, T, K]
    q25, q50, q75 = np.percentile(w, [25, 50, 75], axis=1)
    stats = np.stack([w.mean(axis=1), w.std(axis=1), w.min(axis=1), w.max(axis=1), q25, q50, q75], axis=2)
    parts = [stats.reshape(len(starts), k * len(SUMMARIES))]
    for name in FFT_SERIES:
        s = w[:, :, FRAME_FEATURES.index(name)]
        spec = np.abs(np.fft.rfft(s - s.mean(axis=1, keepdims=True), axis=1)) / length
        bins = np.zeros((len(starts), len(FFT_BINS)))  # bins beyond a short window's Nyquist stay 0
        have = [b for b in FFT_BINS if b < spec.shape[1]]
        bins[:, :len(have)] = spec[:, have]
        parts.append(bins)
    return np.concatenate(parts, axis=1).astype(np.float32)


def window_features(recording: Recording, start: int, length: int = 60) -> np.ndarray:
    """float32 [D]: the feature vector of the window of ``length`` frames from frame ``start``:
    per-frame statistics (:data:`FRAME_FEATURES`) summarised over the window (:data:`SUMMARIES`),
    then ``|rfft|/T`` bins 1-8 of the mean-removed centroid height and mean velocity series."""
    if not 0 <= start <= recording.num_frames - length:
        raise IndexError(f"window {start}..{start + length} of {recording.num_frames} frames")
    feats = frame_features(_slice_frames(recording, start, length))
    return summarise_windows(feats, np.array([0]), length)[0]


def _slice_frames(rec: Recording, start: int, length: int) -> Recording:
    offs = rec.frame_offsets[start:start + length + 1]
    return Recording(rec.path, rec.activity, rec.label, rec.points[offs[0]:offs[-1]], offs - offs[0],
                     rec.frame_times[start:start + length])


def window_feature_matrix(windows: RadharWindows) -> tuple[np.ndarray, np.ndarray]:
    """(X float32 [W, D], y int64 [W]): :func:`window_features` of every window of a dataset, computing
    each recording's per-frame statistics once."""
    x = np.empty((len(windows), len(window_feature_names())), dtype=np.float32)
    for r in np.unique(windows.index[:, 0]):
        rows = np.flatnonzero(windows.index[:, 0] == r)
        feats = frame_features(windows.recordings[r])
        x[rows] = summarise_windows(feats, windows.index[rows, 1], windows.length)
    return x, windows.labels
