"""Training windows for the camera teacher's activity networks, from per-person sequences given as arrays.

An `ActivitySequence` is one person's consecutive camera frames: keypoints with scores, boxes,
optional floor positions, times and a label per frame. `ActivityWindows` serves one window per
labelled frame, centred on it and cut exactly as `radteach.camera.activity.ActivityClassifier` cuts
them at inference (`sample_windows` + `window_inputs`), so training and inference cannot drift apart.

Augmentation (`AugmentSettings`) mimics what a detector and pose network do to a clean pose: jitter
proportional to the person's size (with a per-window noise level), dropped keypoints and low or noisy
scores, occasional outliers and left–right swaps, detector box jitter, missed frames, noisy floor
positions or none at all; plus label-preserving geometry: a left–right flip (u mirrored, keypoints
exchanged with `COCO17_FLIP`, the floor mirrored), scale and translation, and a time stretch of the
window (the floor speed is still measured against the true times, so it stays physical).

`__getitems__` builds a whole batch at once (the DataLoader calls it), `__getitem__` one sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch.utils.data import Dataset

from radteach.camera.activity import WindowSettings, check_track, interpolate, window_inputs
from radteach.coco import COCO17_FLIP, NUM_KEYPOINTS
from radteach.errors import ConfigError, DataFormatError

_FLIP = np.asarray(COCO17_FLIP, dtype=np.int64)


@dataclass
class ActivitySequence:
    """One person's consecutive frames.

    keypoints: float32 [N, 17, 3] u, v (px) and score 0..1. boxes: float32 [N, 4] x0, y0, x1, y1 (px).
    times: float64 [N] increasing (s). labels: int64 [N] class index (−1: no window is centred here).
    ground: float64 [N, 2] floor x, y (m, world) or None. name: where it came from (for tracing).
    """

    keypoints: np.ndarray
    boxes: np.ndarray
    times: np.ndarray
    labels: np.ndarray
    ground: np.ndarray | None = None
    name: str = ""

    def __post_init__(self) -> None:
        self.keypoints, self.boxes, self.ground, self.times = check_track(
            self.keypoints, self.boxes, self.ground, self.times
        )
        self.labels = np.asarray(self.labels, dtype=np.int64).reshape(-1)
        if len(self.labels) != len(self.times):
            raise DataFormatError(f"{self.name or 'sequence'}: {len(self.labels)} labels for {len(self.times)} frames")

    def __len__(self) -> int:
        return len(self.times)


def _pair(name: str, value: Any) -> tuple[float, float]:
    a, b = (float(v) for v in value)
    if not a <= b:
        raise ConfigError(f"activity.augment.{name} is {list(value)}, expected [min, max]")
    return a, b


@dataclass
class AugmentSettings:
    """What the augmentation does to a window (probabilities per window unless noted).

    jitter: the keypoint noise s.d. of a window is drawn from [0, jitter] person scales (box diagonals).
    occluded_jitter: extra s.d. (person scales) of keypoints whose score is below 0.7 (hidden ones).
    drop: per keypoint and frame, probability of a miss (score drawn below score_min).
    drop_frame: per frame, probability that the whole pose is poor (scores low, jitter ×3).
    outlier: per keypoint and frame, probability of a wrong location 0.1–0.4 scales away.
    swap: per frame, probability that left and right are exchanged (a classic pose-network error).
    score_noise: s.d. of the noise on scores; score_scale: the window's scores are multiplied by U(range).
    box_jitter: s.d. of each box side, in box heights, per frame.
    miss_frame: per frame, probability the detector missed it (the track is interpolated across).
    flip: probability of the left–right mirror. scale: zoom range; shift: translation s.d. (px).
    stretch: range of the factor on the window's sample spacing.
    ground_noise_m: the floor-position noise s.d. of a window is drawn from [0, ground_noise_m] m,
        grown by (range / 4 m) beyond 4 m (foot points get coarser with distance).
    no_ground: probability that the window has no floor positions (an uncalibrated camera).
    """

    jitter: float = 0.03
    occluded_jitter: float = 0.03
    drop: float = 0.05
    drop_frame: float = 0.03
    outlier: float = 0.01
    swap: float = 0.02
    score_noise: float = 0.1
    score_scale: list[float] = field(default_factory=lambda: [0.4, 1.0])
    box_jitter: float = 0.03
    miss_frame: float = 0.05
    flip: float = 0.5
    scale: list[float] = field(default_factory=lambda: [0.7, 1.4])
    shift: float = 30.0
    stretch: list[float] = field(default_factory=lambda: [0.85, 1.15])
    ground_noise_m: float = 0.15
    no_ground: float = 0.1

    def __post_init__(self) -> None:
        for name in ("drop", "drop_frame", "outlier", "swap", "miss_frame", "flip", "no_ground"):
            if not 0.0 <= float(getattr(self, name)) <= 1.0:
                raise ConfigError(f"activity.augment.{name} is {getattr(self, name)!r}, expected a probability 0..1")
        for name in ("jitter", "occluded_jitter", "score_noise", "box_jitter", "shift", "ground_noise_m"):
            if not float(getattr(self, name)) >= 0.0:
                raise ConfigError(f"activity.augment.{name} is {getattr(self, name)!r}, expected >= 0")
        self.score_scale = list(_pair("score_scale", self.score_scale))
        self.scale = list(_pair("scale", self.scale))
        self.stretch = list(_pair("stretch", self.stretch))


def flip_pose(kp: np.ndarray, box: np.ndarray, axis_u: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Mirror keypoints [..., 17, 3] and boxes [..., 4] about the vertical line u = ``axis_u`` (px; a
    number or broadcastable to [...]): u → 2·axis − u, left ↔ right keypoints (`COCO17_FLIP`)."""
    a = np.asarray(axis_u, dtype=np.float32)
    kp = kp[..., _FLIP, :].copy()
    kp[..., 0] = 2 * a[..., None] - kp[..., 0]
    box = box.copy()
    x0 = 2 * a - box[..., 2]
    box[..., 2] = 2 * a - box[..., 0]
    box[..., 0] = x0
    return kp, box


def corrupt_pose(
    kp: np.ndarray,
    box: np.ndarray,
    ground: np.ndarray | None,
    aug: AugmentSettings,
    rng: np.random.Generator,
    score_min: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Pose-network and detector errors applied to windows [M, T, 17, 3], [M, T, 4], [M, T, 2] (or a
    single track with M = 1): jitter, misses, outliers, swaps, score noise, box and floor noise."""
    kp, box = kp.copy(), box.copy()
    m, n = kp.shape[:2]
    wh = np.maximum(box[..., 2:] - box[..., :2], 1.0)
    scale = np.hypot(wh[..., 0], wh[..., 1])  # [M, T]
    score = kp[..., 2]
    poor = rng.random((m, n)) < aug.drop_frame
    sd = rng.uniform(0, aug.jitter, (m, 1, 1)) * np.where(poor, 3.0, 1.0)[..., None]
    sd = sd + aug.occluded_jitter * (score < 0.7)
    kp[..., :2] += rng.normal(size=(m, n, NUM_KEYPOINTS, 2)) * (sd * scale[..., None])[..., None]
    out = rng.random((m, n, NUM_KEYPOINTS)) < aug.outlier
    if out.any():
        ang = rng.uniform(0, 2 * np.pi, out.sum())
        dist = rng.uniform(0.1, 0.4, out.sum()) * np.broadcast_to(scale[..., None], out.shape)[out]
        kp[out, 0] += dist * np.cos(ang)
        kp[out, 1] += dist * np.sin(ang)
    swap = rng.random((m, n)) < aug.swap
    if swap.any():
        kp[swap] = kp[swap][:, _FLIP]
    s = kp[..., 2] * rng.uniform(*aug.score_scale, (m, 1, 1)) + rng.normal(0, aug.score_noise, kp.shape[:3])
    s = np.where(out, s * 0.6, s)
    s = np.where(poor[..., None], s * rng.uniform(0.2, 0.6, (m, n, 1)), s)
    miss = rng.random((m, n, NUM_KEYPOINTS)) < aug.drop
    s = np.where(miss, rng.uniform(0, score_min, miss.shape), s)
    kp[..., 2] = np.clip(s, 0.0, 1.0)
    h = wh[..., 1:2]
    box += rng.normal(size=box.shape).astype(np.float32) * (aug.box_jitter * h)
    box[..., 2:] = np.maximum(box[..., 2:], box[..., :2] + 1.0)
    if ground is not None:
        rng_m = np.hypot(ground[..., 0], ground[..., 1])
        grow = np.maximum(1.0, rng_m / 4.0) ** 2
        g_sd = rng.uniform(0, aug.ground_noise_m, (m, 1)) * grow
        ground = ground + rng.normal(size=ground.shape) * g_sd[..., None]
    return kp.astype(np.float32), box.astype(np.float32), ground


def corrupt_sequence(
    seq: ActivitySequence, aug: AugmentSettings, rng: np.random.Generator, score_min: float = 0.2
) -> ActivitySequence:
    """A copy of ``seq`` with pose-network and detector errors (no flip, stretch or missed frames):
    how evaluation on ground-truth keypoints mimics a real pose network."""
    g = None if seq.ground is None else seq.ground[None]
    kp, box, g = corrupt_pose(seq.keypoints[None], seq.boxes[None], g, aug, rng, score_min)
    return ActivitySequence(kp[0], box[0], seq.times, seq.labels, None if g is None else g[0], seq.name)


class ActivityWindows(Dataset):
    """One window per labelled frame of ``sequences``, as network inputs plus ``label`` and ``weight``.

    settings: the window settings (`WindowSettings`). inputs: ``image`` (skeleton image + motion) or
    ``sequence`` (pose + motion). augment: None for clean windows (validation). seed: of the
    augmentation's generator (the same seed gives the same batches). class_weights: optional [C]
    per-sample loss weights by label (``weight``), e.g. to balance rare classes.
    """

    def __init__(
        self,
        sequences: Sequence[ActivitySequence],
        settings: WindowSettings,
        inputs: str = "image",
        augment: AugmentSettings | None = None,
        seed: int = 0,
        class_weights: Sequence[float] | None = None,
    ):
        self.sequences = list(sequences)
        self.settings = settings
        self.inputs = inputs
        self.augment = augment
        self.rng = np.random.default_rng(seed)
        self.class_weights = None if class_weights is None else np.asarray(class_weights, dtype=np.float32)
        rows = [(i, j) for i, s in enumerate(self.sequences) for j in np.flatnonzero(s.labels >= 0)]
        self.index = np.asarray(rows, dtype=np.int64).reshape(-1, 2)
        self.labels = np.asarray([self.sequences[i].labels[j] for i, j in self.index], dtype=np.int64)

    def __len__(self) -> int:
        return len(self.index)

    def class_counts(self, num_classes: int) -> np.ndarray:
        """int64 [C]: windows per class."""
        return np.bincount(self.labels, minlength=num_classes)

    def _window(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
        """Window of sequence i centred on frame j: keypoints [T, 17, 3], boxes [T, 4], ground, times [T]."""
        seq = self.sequences[i]
        st = self.settings
        aug = self.augment
        t, kp, box, g = seq.times, seq.keypoints, seq.boxes, seq.ground
        stretch = 1.0 if aug is None else self.rng.uniform(*aug.stretch)
        if aug is not None and aug.miss_frame > 0:
            half = 0.5 * st.window_s * stretch + 0.5
            near = np.flatnonzero(np.abs(t - t[j]) <= half)
            keep = near[(self.rng.random(len(near)) >= aug.miss_frame) | (near == j)]
            t, kp, box = t[keep], kp[keep], box[keep]
            g = None if g is None else g[keep]
        q = np.clip(seq.times[j] + st.offsets() * stretch, t[0], t[-1])
        gw = None if g is None else interpolate(t, g, q)
        return interpolate(t, kp, q), interpolate(t, box, q), gw, q

    def __getitems__(self, indices: Sequence[int]) -> dict[str, Any]:
        rows = self.index[np.asarray(indices, dtype=np.int64)]
        wins = [self._window(int(i), int(j)) for i, j in rows]
        kp = np.stack([w[0] for w in wins])
        box = np.stack([w[1] for w in wins])
        q = np.stack([w[3] for w in wins])
        has_g = np.array([w[2] is not None for w in wins])
        g = np.stack([w[2] if w[2] is not None else np.zeros((len(q[0]), 2)) for w in wins])
        aug = self.augment
        if aug is not None:
            kp, box, g = self._augment(kp, box, g, aug)
            has_g &= self.rng.random(len(has_g)) >= aug.no_ground
        batch = window_inputs(kp, box, g, q, self.settings, self.inputs)
        if not has_g.all():  # windows without floor positions: the flag and floor channels are zero
            key = "motion" if self.inputs == "image" else "pose_seq"
            batch[key][torch.from_numpy(~has_g), :, -4:] = 0.0
        labels = self.labels[np.asarray(indices, dtype=np.int64)]
        batch["label"] = torch.from_numpy(labels)
        w = np.ones(len(labels), np.float32) if self.class_weights is None else self.class_weights[labels]
        batch["weight"] = torch.from_numpy(w)
        return batch

    def _augment(
        self, kp: np.ndarray, box: np.ndarray, g: np.ndarray, aug: AugmentSettings
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rng = self.rng
        m = len(kp)
        centre = self.settings.centre
        flip = rng.random(m) < aug.flip
        if flip.any():
            axis = 0.5 * (box[flip, centre, 0] + box[flip, centre, 2])
            kp[flip], box[flip] = flip_pose(kp[flip], box[flip], axis[:, None])
            g[flip, :, 0] = 2 * g[flip, centre : centre + 1, 0] - g[flip, :, 0]
        k = np.exp(rng.uniform(np.log(aug.scale[0]), np.log(aug.scale[1]), (m, 1, 1))).astype(np.float32)
        d = rng.normal(0, aug.shift, (m, 1, 2)).astype(np.float32)
        kp[..., :2] = kp[..., :2] * k[..., None] + d[:, :, None]
        box = box * k + np.tile(d, 2)
        kp, box, g = corrupt_pose(kp, box, g, aug, rng, self.settings.score_min)
        return kp, box, g

    def __getitem__(self, index: int) -> dict[str, Any]:
        batch = self.__getitems__([index])
        return {k: v[0] for k, v in batch.items()}

    @staticmethod
    def collate(batch: Any) -> Any:
        """The DataLoader's collate_fn: `__getitems__` already returns a batch."""
        return batch
