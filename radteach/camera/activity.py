"""Activity of one camera track: walking, running, falling or unknown, per frame, with probabilities.

The teacher labels a recording offline, so the window that labels a frame is centred on it. A track
(keypoints ``[N, 17, 3]``, boxes ``[N, 4]``, optional floor positions ``[N, 2]`` and times ``[N]``)
is resampled at ``window`` evenly spaced times spanning ``window_s`` around each frame (linear
interpolation, clamped at the track's ends, i.e. edge replication; gaps in a track are bridged the
same way), and each window is turned into network inputs:

- **pose** ``[T, 51]``: per sample the 17 keypoints relative to that frame's box centre divided by
  the window's person scale ``S`` (the median box diagonal over the window: unlike the height it
  hardly changes when a person lies down), and the 17 scores; keypoints scoring below
  ``score_min`` (or not finite) are zeros with score 0, so a pose network's misses read as missing.
- **motion** ``[T, 9]``: the box centre relative to the window's centre sample over ``S`` (2), box
  width and height over ``S`` (2), ``log(diagonal / S)`` (1, a person walking towards the camera
  grows), and, from the floor positions in metres: a flag saying they are known (1), the speed of a
  least-squares line through the window's positions (m/s, 1) and each sample's displacement from
  the centre sample along and across that direction (m, 2). A calibrated camera knows how fast a
  person moves on the floor, the strongest physical cue between walking (≈ 0.7–1.7 m/s) and
  running (≈ 2.5–4.5 m/s), and the along/across split keeps the features independent of heading.
- **image** ``[C, S_px, S_px]``: the seed paper's skeleton image (it passes its AlphaPose result to
  the CNN as an image): limbs drawn with ``cv2.line`` at each frame's normalised pose, time in the
  channels (every ``T // C``-th sample, one per channel), intensity the weaker end's score.

All pixel features are ratios of pixel quantities, so they do not change when the image is scaled
or shifted; the floor features are in metres. `ActivityClassifier` runs a network saved by
`radteach.models.weights.save_weights` (`SkeletonImageCnn` on image + motion, or
`KeypointTemporalNet` on pose + motion) over every frame of one track, in batches.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from radteach.camera.types import check_keypoints
from radteach.coco import COCO17_EDGES, NUM_KEYPOINTS
from radteach.errors import ConfigError, DataFormatError
from radteach.models.weights import load_weights

CLASSES: tuple[str, ...] = ("walking", "running", "falling", "unknown")
TRAIN_HOW = "python -m radteach train +exp=teacher_synth makes it (or give weights=PATH)"
POSE_FEATURES = 3 * NUM_KEYPOINTS  # u, v (normalised) and score per keypoint
MOTION_FEATURES = 9
SEQUENCE_FEATURES = POSE_FEATURES + MOTION_FEATURES
INPUTS = ("image", "sequence")  # what a network reads: skeleton image + motion, or pose + motion sequence
# Limbs drawn in skeleton images: COCO17_EDGES without the five face edges (the ear–shoulder lines
# keep the head's direction); fewer lines make rendering cheaper with no loss the tests could see.
LIMBS: tuple[tuple[int, int], ...] = tuple(e for e in COCO17_EDGES if not (e[0] <= 2 and e[1] <= 4))
_EDGES = np.asarray(LIMBS, dtype=np.int64)
_SHIFT = 4  # cv2.line fixed-point bits (1/16 px)


@dataclass(frozen=True)
class WindowSettings:
    """How a track is cut into windows and turned into network inputs (stored with the weights).

    window: samples per window (T). window_s: time the window spans (s), centred on the labelled frame.
    score_min: keypoints scoring below this are treated as missing.
    image_size: side of the skeleton image (px); image_channels: its channels C, one sample each.
    image_extent: the image spans ± extent / 2 person scales around each frame's box centre.
    line_thickness: limb lines (px).
    """

    window: int = 20
    window_s: float = 2.0
    score_min: float = 0.2
    image_size: int = 64
    image_channels: int = 10
    image_extent: float = 1.3
    line_thickness: int = 1

    def __post_init__(self) -> None:
        for name, low in (("window", 2), ("image_size", 8), ("image_channels", 1), ("line_thickness", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ConfigError(f"activity.{name} is {value!r}, expected an integer >= {low}")
        if self.image_channels > self.window:
            raise ConfigError(f"activity.image_channels is {self.image_channels}, expected <= window ({self.window})")
        for name in ("window_s", "image_extent"):
            if not float(getattr(self, name)) > 0:
                raise ConfigError(f"activity.{name} is {getattr(self, name)!r}, expected > 0")
        if not 0.0 <= float(self.score_min) < 1.0:
            raise ConfigError(f"activity.score_min is {self.score_min!r}, expected 0 <= score_min < 1")

    @property
    def centre(self) -> int:
        """Index of the sample at the labelled frame's time."""
        return self.window // 2

    def offsets(self) -> np.ndarray:
        """float64 [T] sample times relative to the labelled frame (s)."""
        return (np.arange(self.window) - self.centre) * (self.window_s / self.window)


# ====================================================================== tracks and windows


def check_track(
    keypoints: Any, boxes: Any, ground: Any | None = None, times: Any | None = None, fps: float = 15.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Validated copies of one track: keypoints float32 [N, 17, 3], boxes float32 [N, 4], ground float64
    [N, 2] or None, times float64 [N] (default ``arange(N) / fps``).

    Non-finite keypoints get score 0; non-finite ground rows are filled from the nearest finite one
    (ground is None when no row is finite). Raises DataFormatError for wrong shapes, non-finite
    boxes, or times that do not increase.
    """
    kp = check_keypoints(keypoints, "activity: keypoints").copy()
    n = len(kp)
    box = np.asarray(boxes, dtype=np.float32)
    if box.shape != (n, 4):
        raise DataFormatError(f"activity: boxes have shape {list(box.shape)}, expected [{n}, 4] (x0, y0, x1, y1 px)")
    if not np.isfinite(box).all():
        raise DataFormatError("activity: boxes hold non-finite values, expected finite x0, y0, x1, y1 (px)")
    bad = ~np.isfinite(kp).all(axis=2)
    if bad.any():  # a missing keypoint sits at its box centre with score 0, so interpolation stays sane
        centre = 0.5 * (box[:, :2] + box[:, 2:])
        rows, cols = np.nonzero(bad)
        kp[rows, cols, :2] = centre[rows]
        kp[rows, cols, 2] = 0.0
    t = np.arange(n, dtype=np.float64) / fps if times is None else np.asarray(times, dtype=np.float64)
    if t.shape != (n,):
        raise DataFormatError(f"activity: times have shape {list(t.shape)}, expected [{n}]")
    if n > 1 and not (np.diff(t) > 0).all():
        raise DataFormatError("activity: times do not increase, expected one track's rows in time order")
    g = None
    if ground is not None:
        g = np.asarray(ground, dtype=np.float64)
        if g.shape != (n, 2):
            raise DataFormatError(f"activity: ground has shape {list(g.shape)}, expected [{n}, 2] (x, y m)")
        ok = np.isfinite(g).all(axis=1)
        if not ok.any():
            g = None
        elif not ok.all():
            good = np.flatnonzero(ok)
            pos = np.clip(np.searchsorted(good, np.arange(n)), 0, len(good) - 1)
            prev = good[np.clip(pos - 1, 0, len(good) - 1)]
            nearest = np.where(np.abs(good[pos] - np.arange(n)) <= np.abs(prev - np.arange(n)), good[pos], prev)
            g = g[nearest]
    return kp, box, g, t


def interpolate(times: np.ndarray, values: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values [N, ...]`` at ``times [N]`` onto ``query [...]`` → ``[..., ...]``.

    Queries outside the track are clamped to its ends (edge replication). Vectorised over everything.
    """
    n = len(times)
    q = np.clip(query, times[0], times[-1])
    if n == 1:
        return np.broadcast_to(values[0], (*q.shape, *values.shape[1:])).astype(values.dtype, copy=True)
    i1 = np.clip(np.searchsorted(times, q, side="right"), 1, n - 1)
    i0 = i1 - 1
    w = ((q - times[i0]) / (times[i1] - times[i0])).astype(values.dtype)
    w = w.reshape(*w.shape, *([1] * (values.ndim - 1)))
    return values[i0] * (1 - w) + values[i1] * w


def sample_windows(
    kp: np.ndarray,
    box: np.ndarray,
    ground: np.ndarray | None,
    t: np.ndarray,
    settings: WindowSettings,
    centres: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """The windows centred on ``centres`` (times, default every frame of the track), resampled.

    Returns keypoints [M, T, 17, 3], boxes [M, T, 4], ground [M, T, 2] or None, and the sample times
    [M, T] after clamping to the track (the times the floor speed is measured over).
    """
    c = t if centres is None else np.asarray(centres, dtype=np.float64)
    q = np.clip(c[:, None] + settings.offsets()[None], t[0], t[-1])
    g = None if ground is None else interpolate(t, ground, q)
    return interpolate(t, kp, q), interpolate(t, box, q), g, q


# ====================================================================== features


def person_scale(box: np.ndarray) -> np.ndarray:
    """float32 [M]: the median box diagonal over each window of boxes [M, T, 4] (px, at least 1)."""
    wh = np.maximum(box[..., 2:] - box[..., :2], 1e-3)
    return np.maximum(np.median(np.hypot(wh[..., 0], wh[..., 1]), axis=1), 1.0).astype(np.float32)


def normalised_pose(kp: np.ndarray, box: np.ndarray, score_min: float) -> tuple[np.ndarray, np.ndarray]:
    """Keypoints [M, T, 17, 3] → (uv [M, T, 17, 2] relative to each frame's box centre over the window's
    `person_scale`, score [M, T, 17]); keypoints below ``score_min`` are 0 with score 0."""
    scale = person_scale(box)[:, None, None, None]
    centre = 0.5 * (box[..., :2] + box[..., 2:])
    uv = (kp[..., :2] - centre[:, :, None]) / scale
    score = kp[..., 2]
    valid = (score >= score_min) & np.isfinite(uv).all(axis=-1)
    uv = np.where(valid[..., None], uv, 0.0).astype(np.float32)
    return uv, np.where(valid, np.clip(score, 0.0, 1.0), 0.0).astype(np.float32)


def motion_features(box: np.ndarray, ground: np.ndarray | None, times: np.ndarray, centre: int) -> np.ndarray:
    """float32 [M, T, 9]: box trajectory and floor motion of windows (see the module docstring)."""
    m, n = box.shape[:2]
    scale = person_scale(box)[:, None, None]
    c = 0.5 * (box[..., :2] + box[..., 2:])
    wh = np.maximum(box[..., 2:] - box[..., :2], 1e-3)
    diag = np.hypot(wh[..., 0], wh[..., 1])[..., None]
    out = np.zeros((m, n, MOTION_FEATURES), dtype=np.float32)
    out[..., 0:2] = (c - c[:, centre : centre + 1]) / scale
    out[..., 2:4] = wh / scale
    out[..., 4:5] = np.log(diag / scale)
    if ground is not None:
        tt = times - times.mean(axis=1, keepdims=True)
        gg = ground - ground.mean(axis=1, keepdims=True)
        denom = np.maximum((tt**2).sum(axis=1), 1e-9)[:, None]
        v = (tt[..., None] * gg).sum(axis=1) / denom  # [M, 2] m/s
        speed = np.hypot(v[:, 0], v[:, 1])
        u = np.where(speed[:, None] > 1e-6, v / np.maximum(speed, 1e-6)[:, None], np.array([0.0, 1.0]))
        d = ground - ground[:, centre : centre + 1]
        out[..., 5] = 1.0
        out[..., 6] = speed[:, None]
        out[..., 7] = (d * u[:, None]).sum(axis=-1)
        out[..., 8] = d[..., 0] * u[:, None, 1] - d[..., 1] * u[:, None, 0]
    return out


def sequence_features(
    kp: np.ndarray, box: np.ndarray, ground: np.ndarray | None, times: np.ndarray, settings: WindowSettings
) -> np.ndarray:
    """float32 [M, T, 60]: pose (u, v of 17 keypoints, then 17 scores) and motion of each window."""
    uv, score = normalised_pose(kp, box, settings.score_min)
    m, n = score.shape[:2]
    pose = np.concatenate([uv.reshape(m, n, 2 * NUM_KEYPOINTS), score], axis=-1)
    return np.concatenate([pose, motion_features(box, ground, times, settings.centre)], axis=-1)


def image_samples(settings: WindowSettings) -> np.ndarray:
    """int64 [C]: the window samples drawn in the skeleton image's channels, every ``T // C``-th sample
    counted from the centre sample (which is always drawn, in channel ``C // 2``)."""
    c = settings.image_channels
    step = settings.window // c
    return np.clip(settings.centre + step * (np.arange(c) - c // 2), 0, settings.window - 1)


def render_skeletons(kp: np.ndarray, box: np.ndarray, settings: WindowSettings) -> np.ndarray:
    """Skeleton images float32 [M, C, S, S] (0..1) of windows of keypoints [M, T, 17, 3] and boxes [M, T, 4].

    Channel c shows the pose of sample `image_samples`[c] (C evenly spaced samples of the window):
    its limbs (`LIMBS` whose both ends score ≥ ``score_min``) drawn with ``cv2.line`` (anti-aliased,
    sub-pixel) at the normalised pose (`normalised_pose`: relative to that frame's box centre, over
    the window's person scale), mapped so that ± ``image_extent`` / 2 person scales fill the image
    (u to the right, v down, as in the frame); intensity is the weaker end's score.
    """
    pick = image_samples(settings)
    uv, score = normalised_pose(kp, box, settings.score_min)
    uv, score = uv[:, pick], score[:, pick]
    m, n = score.shape[:2]
    size = settings.image_size
    img = np.zeros((m, settings.image_channels, size, size), dtype=np.uint8)
    px = np.round((uv / settings.image_extent + 0.5) * size * (1 << _SHIFT)).astype(np.int64)
    px = np.clip(px, -(size << (_SHIFT + 2)), size << (_SHIFT + 2))
    sa, sb = score[..., _EDGES[:, 0]], score[..., _EDGES[:, 1]]
    level = np.round(255 * np.minimum(sa, sb)).astype(np.int64)  # [M, T, E]
    ok = (sa > 0) & (sb > 0)
    channel = np.arange(n)
    i, k, e = np.nonzero(ok)
    plane = i * settings.image_channels + channel[k]
    rows = np.column_stack([plane, px[i, k, _EDGES[e, 0]], px[i, k, _EDGES[e, 1]], level[i, k, e]])
    planes = img.reshape(m * settings.image_channels, size, size)
    thick = settings.line_thickness
    for c, ax, ay, bx, by, v in rows.tolist():  # python ints: the loop is nothing but cv2.line calls
        cv2.line(planes[c], (ax, ay), (bx, by), v, thick, cv2.LINE_AA, _SHIFT)
    return img.astype(np.float32) / 255.0


def window_inputs(
    kp: np.ndarray,
    box: np.ndarray,
    ground: np.ndarray | None,
    times: np.ndarray,
    settings: WindowSettings,
    inputs: str,
) -> dict[str, torch.Tensor]:
    """The network batch of resampled windows: ``image`` [M, C, S, S] + ``motion`` [M, T, 9] for
    ``inputs="image"``, ``pose_seq`` [M, T, 60] for ``inputs="sequence"``."""
    if inputs == "image":
        return {
            "image": torch.from_numpy(render_skeletons(kp, box, settings)),
            "motion": torch.from_numpy(motion_features(box, ground, times, settings.centre)),
        }
    if inputs == "sequence":
        return {"pose_seq": torch.from_numpy(sequence_features(kp, box, ground, times, settings))}
    raise ConfigError(f"activity input is {inputs!r}, expected one of {', '.join(INPUTS)}")


# ====================================================================== the classifier


class ActivityClassifier:
    """Per-frame activity probabilities of one camera track from a saved activity network.

    weights: a weights file (a bare name is looked up in ``radteach/weights/``) written by
        `radteach.camera.train_activity.train_activity`; it holds the network and the window settings
        it was trained with. Shipped: ``teacher_activity.pt`` (`KeypointTemporalNet`, the default: the
        better one on held-out sessions) and ``teacher_activity_skeleton.pt`` (`SkeletonImageCnn`, the
        seed paper's skeleton-image CNN). window / window_s: None, or the trained values (a
        different one is a ConfigError: the network only knows the windows it was trained on).
    batch_size: windows per network call. fps: the frame rate assumed when ``classify`` gets no times.
    """

    def __init__(
        self,
        weights: str | Path = "teacher_activity.pt",
        window: int | None = None,
        window_s: float | None = None,
        batch_size: int = 256,
        fps: float = 15.0,
    ) -> None:
        model, meta = load_weights(weights, "activity model", TRAIN_HOW, expected=torch.nn.Module)
        try:
            self.settings = WindowSettings(**meta["window"])
            self.classes: tuple[str, ...] = tuple(str(c) for c in meta["classes"])
            self.inputs = str(meta["inputs"])
        except (KeyError, TypeError) as e:
            raise DataFormatError(f"{weights}: not an activity weights file (meta lacks {e})") from e
        for name, value in (("window", window), ("window_s", window_s)):
            trained = getattr(self.settings, name)
            if value is not None and not np.isclose(float(value), float(trained)):
                raise ConfigError(f"activity.{name} is {value}, but {weights} was trained with {name}={trained}")
        if not isinstance(batch_size, int) or batch_size < 1:
            raise ConfigError(f"activity.batch_size is {batch_size!r}, expected an integer >= 1")
        self.model = model.eval()
        self.meta = meta
        self.batch_size = batch_size
        self.fps = float(fps)

    @torch.no_grad()
    def classify(self, keypoints: Any, boxes: Any, ground: Any | None = None, times: Any | None = None) -> np.ndarray:
        """float32 [N, C] class probabilities (rows sum to 1) for every frame of ONE track.

        keypoints: [N, 17, 3] u, v (px) and score; boxes: [N, 4] x0, y0, x1, y1 (px); ground: optional
        [N, 2] floor positions (m, world); times: optional [N] increasing (s).
        """
        kp, box, g, t = check_track(keypoints, boxes, ground, times, self.fps)
        out = np.zeros((len(t), len(self.classes)), dtype=np.float32)
        for start in range(0, len(t), self.batch_size):
            centres = t[start : start + self.batch_size]
            wk, wb, wg, wt = sample_windows(kp, box, g, t, self.settings, centres)
            logits = self.model(window_inputs(wk, wb, wg, wt, self.settings, self.inputs))
            out[start : start + len(centres)] = torch.softmax(logits.float(), dim=1).numpy()
        return out

    def describe(self) -> dict[str, Any]:
        """What the classifier runs: network class, inputs, classes and window settings."""
        return {
            "model": type(self.model).__name__,
            "inputs": self.inputs,
            "classes": list(self.classes),
            "window": dataclasses.asdict(self.settings),
        }
