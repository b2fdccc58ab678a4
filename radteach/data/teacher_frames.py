"""Datasets of camera frames with person boxes and keypoints, for training the synthetic teacher.

The frames are held in memory as one ``uint8 [N, H, W, 3]`` BGR array (a few sessions of 320×240
video are a few hundred MB); the targets are plain arrays in a `FrameTargets`, built from any
object with CameraTruth's fields (``frame``, ``box``, ``keypoints``, ``ignore``), so that this module
never depends on where the truth came from.

Augmentation (training only): brightness, contrast and per-channel gain, Gaussian pixel noise, an
occasional blur, a horizontal flip (keypoints swapped left ↔ right with `COCO17_FLIP`) and a random
zoom / shift of the frame (detector) or of the person's box (pose).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset, Sampler

from radteach.camera.pose import crop_affine
from radteach.coco import COCO17_FLIP, NUM_KEYPOINTS
from radteach.errors import DataFormatError
from radteach.models.teacher_nets import detector_input_size


@dataclass
class FrameTargets:
    """One row per (frame, person).

    frame: int64 [N], index into the frame array.
    box: float32 [N, 4], x0, y0, x1, y1 (px).
    keypoints: float32 [N, 17, 3], u, v (px) and COCO visibility (0 outside the image, 1 hidden, 2 seen).
    ignore: bool [N], people too little visible to train the detector for or against.
    """

    frame: np.ndarray
    box: np.ndarray
    keypoints: np.ndarray
    ignore: np.ndarray

    def __post_init__(self) -> None:
        self.frame = np.asarray(self.frame, dtype=np.int64).reshape(-1)
        n = len(self.frame)
        self.box = np.asarray(self.box, dtype=np.float32).reshape(n, 4)
        self.keypoints = np.asarray(self.keypoints, dtype=np.float32).reshape(n, NUM_KEYPOINTS, 3)
        self.ignore = np.asarray(self.ignore, dtype=bool).reshape(n)

    def __len__(self) -> int:
        return len(self.frame)

    @classmethod
    def from_truth(cls, truth: Any, frame_offset: int = 0) -> FrameTargets:
        """From any object with CameraTruth's ``frame``, ``box``, ``keypoints``, ``ignore`` arrays."""
        return cls(np.asarray(truth.frame) + frame_offset, truth.box, truth.keypoints, truth.ignore)

    def select(self, rows: np.ndarray) -> FrameTargets:
        return FrameTargets(self.frame[rows], self.box[rows], self.keypoints[rows], self.ignore[rows])


def stack_sessions(items: Sequence[tuple[np.ndarray, Any]]) -> tuple[np.ndarray, FrameTargets, np.ndarray]:
    """Frames ``uint8 [N, H, W, 3]``, targets and the session index of each frame (int64 [N]) of several
    sessions, given as (frames, truth) pairs.

    Each session's frames are ``[n_i, H, W, 3]`` (all the same size); its truth's frame indices are
    shifted to index the stacked array.
    """
    if not items:
        raise DataFormatError("stack_sessions: no sessions given, expected at least one (frames, truth) pair")
    shapes = {np.asarray(f).shape[1:] for f, _ in items}
    if len(shapes) != 1:
        raise DataFormatError(f"stack_sessions: frames of different sizes {sorted(shapes)}, expected one size")
    frames = np.concatenate([np.asarray(f, dtype=np.uint8) for f, _ in items])
    parts, offset = [], 0
    for f, truth in items:
        parts.append(FrameTargets.from_truth(truth, offset))
        offset += len(f)
    targets = FrameTargets(
        np.concatenate([p.frame for p in parts]),
        np.concatenate([p.box for p in parts]),
        np.concatenate([p.keypoints for p in parts]),
        np.concatenate([p.ignore for p in parts]),
    )
    session = np.concatenate([np.full(len(f), k, dtype=np.int64) for k, (f, _) in enumerate(items)])
    return frames, targets, session


class PeoplePaster:
    """Adds people from other moments of the same session to a frame (more people, more occlusion).

    The camera is still, so a session's background is the per-pixel median of some of its frames,
    and a person's pixels are those of their box that differ from it (by more than ``threshold``
    grey levels in some channel). A donor (a person whose box overlaps nobody else's in its frame)
    is pasted at its own place, so its size and position on the floor stay plausible; whoever's box
    bottom is lower in the image (nearer the camera) is in front. Keypoints that end up behind
    someone become visibility 1; a person mostly covered becomes ``ignore``.

    frame_session: int64 [N], the session of each frame (`stack_sessions`). lying_boost: lying
    people (box wider than tall) are drawn as donors (1 + lying_boost) times as often.
    """

    def __init__(
        self,
        frames: np.ndarray,
        targets: FrameTargets,
        frame_session: np.ndarray,
        threshold: int = 28,
        background_frames: int = 48,
        min_keypoints: int = 6,
        lying_boost: float = 2.0,
    ):
        self.frames = frames
        self.targets = targets
        self.session = np.asarray(frame_session, dtype=np.int64).reshape(-1)
        if len(self.session) != len(frames):
            raise DataFormatError(
                f"frame_session has {len(self.session)} entries, expected one per frame ({len(frames)})"
            )
        self.threshold = threshold
        self.height, self.width = frames.shape[1:3]
        self.background = {}
        for s in np.unique(self.session):
            idx = np.flatnonzero(self.session == s)
            pick = idx[np.linspace(0, len(idx) - 1, min(background_frames, len(idx))).astype(int)]
            self.background[int(s)] = np.median(frames[pick], axis=0).astype(np.int16)
        self.rows_of = [[] for _ in range(len(frames))]
        for r, f in enumerate(targets.frame):
            self.rows_of[f].append(r)
        ok = (~targets.ignore) & ((targets.keypoints[:, :, 2] == 2).sum(1) >= min_keypoints)
        donors = []
        for r in np.flatnonzero(ok):
            others = [o for o in self.rows_of[targets.frame[r]] if o != r]
            if not others or not _overlaps(targets.box[r], targets.box[others]).any():
                donors.append(r)
        # falls are rare but matter: lying donors are drawn (1 + lying_boost) times as often
        self.donor_weight = 1.0 + lying_boost * is_lying(targets.box)
        self.donors_of = {
            int(s): np.array([r for r in donors if self.session[targets.frame[r]] == s], np.int64)
            for s in self.background
        }

    def _region(self, box: np.ndarray) -> tuple[slice, slice]:
        x0, y0 = max(int(np.floor(box[0])) - 1, 0), max(int(np.floor(box[1])) - 1, 0)
        x1, y1 = min(int(np.ceil(box[2])) + 1, self.width), min(int(np.ceil(box[3])) + 1, self.height)
        return slice(y0, y1), slice(x0, x1)

    def person_mask(self, frame: int, img: np.ndarray, box: np.ndarray) -> np.ndarray:
        """bool [H, W]: pixels of ``box`` in ``img`` that differ from the background of ``frame``'s session."""
        mask = np.zeros((self.height, self.width), bool)
        ys, xs = self._region(box)
        bg = self.background[int(self.session[frame])][ys, xs]
        diff = np.abs(img[ys, xs].astype(np.int16) - bg).max(axis=2) > self.threshold
        mask[ys, xs] = cv2.morphologyEx(diff.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
        return mask

    def __call__(
        self, i: int, rng: np.random.Generator, max_people: int = 2, near: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Frame ``i`` with 1..max_people pasted: ``(image, boxes [n, 4], keypoints [n, 17, 3], ignore [n])``,
        its own people first, in ``rows_of[i]`` order.

        near: a row of frame ``i``; the donors are then moved and scaled to overlap that person
        (half a box to either side, in front or behind at random), the distractors a top-down pose
        network must learn to ignore. Otherwise donors stay where they were in their own frame.
        """
        rows = self.rows_of[i]
        img = self.frames[i].copy()
        boxes = [self.targets.box[r].astype(np.float64) for r in rows]
        kps = [self.targets.keypoints[r].copy() for r in rows]
        ignore = [bool(self.targets.ignore[r]) for r in rows]
        masks = [self.person_mask(i, img, b) for b in boxes]
        donors = self.donors_of.get(int(self.session[i]), np.zeros(0, np.int64))
        donors = donors[self.targets.frame[donors] != i]
        if len(donors) == 0:
            max_people = 0
        p = self.donor_weight[donors] / self.donor_weight[donors].sum() if len(donors) else None
        for r in rng.choice(donors, size=min(len(donors), int(rng.integers(1, max_people + 1))), replace=False, p=p):
            j = self.targets.frame[r]
            box = self.targets.box[r].astype(np.float64)
            src = self.frames[j]
            mask = self.person_mask(j, src, box)
            area = float(np.prod(box[2:] - box[:2]))
            if mask.sum() < 0.2 * area:
                continue  # still for most of the session: part of the median background
            kp = self.targets.keypoints[r].copy()
            if near is None:
                front_of = [b[3] <= box[3] for b in boxes]  # lower box bottom: nearer the camera
            else:
                target = self.targets.box[near].astype(np.float64)
                k = np.clip(np.sqrt(np.prod(target[2:] - target[:2]) / area) * rng.uniform(0.85, 1.15), 0.5, 2.0)
                tw, th = target[2:] - target[:2]
                c_new = 0.5 * (target[:2] + target[2:]) + [
                    rng.choice([-1, 1]) * rng.uniform(0.3, 0.8) * tw,
                    rng.uniform(-0.15, 0.15) * th,
                ]
                m = np.array([[k, 0, 0], [0, k, 0]], np.float64)
                m[:, 2] = c_new - k * 0.5 * (box[:2] + box[2:])
                size = (self.width, self.height)
                src = cv2.warpAffine(src, m, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
                mask = cv2.warpAffine(mask.astype(np.uint8), m, size, flags=cv2.INTER_NEAREST) > 0
                box = np.concatenate([box[:2] * k + m[:, 2], box[2:] * k + m[:, 2]])
                kp[:, :2] = kp[:, :2] * k + m[:, 2]
                kp[(kp[:, 0] < 0) | (kp[:, 0] > self.width - 1) | (kp[:, 1] < 0) | (kp[:, 1] > self.height - 1), 2] = 0
                box = np.clip(box, 0, [self.width, self.height, self.width, self.height])
                if box[2] - box[0] < 2 or box[3] - box[1] < 2:
                    continue
                in_front_all = bool(rng.random() < 0.5)
                front_of = [in_front_all] * len(boxes)
            in_front = np.zeros_like(mask)
            for m_, front in zip(masks, front_of, strict=True):
                if not front:
                    in_front |= m_
            paste = mask & ~in_front
            img[paste] = src[paste]
            _hide(kp, in_front)
            for q, (m_, front) in enumerate(zip(masks, front_of, strict=True)):
                if front:
                    _hide(kps[q], paste)
                    covered = np.count_nonzero(m_ & paste)
                    masks[q] = m_ & ~paste
                    if covered > 0.7 * max(np.count_nonzero(m_), 1):
                        ignore[q] = True
            boxes.append(box)
            kps.append(kp)
            ignore.append(bool(paste.sum() < 0.3 * mask.sum()))
            masks.append(paste)
        n = len(boxes)
        return (
            img,
            np.asarray(boxes, np.float32).reshape(n, 4),
            np.asarray(kps, np.float32).reshape(n, 17, 3),
            np.asarray(ignore, bool).reshape(n),
        )


def is_lying(boxes: np.ndarray) -> np.ndarray:
    """bool [n]: boxes wider than tall (people lying or fallen)."""
    boxes = np.asarray(boxes).reshape(-1, 4)
    return (boxes[:, 2] - boxes[:, 0]) > (boxes[:, 3] - boxes[:, 1])


def has_bent_arm(keypoints: np.ndarray, straightness: float = 0.8) -> np.ndarray:
    """bool [n]: people with an arm bent at the elbow (shoulder–wrist distance under ``straightness`` of the
    arm's length), as a runner's are; keypoints [n, 17, 3] in px with COCO visibility (an arm counts only
    when its three keypoints are in the image)."""
    kp = np.asarray(keypoints, dtype=np.float64).reshape(-1, 17, 3)
    bent = np.zeros(len(kp), dtype=bool)
    for shoulder, elbow, wrist in ((5, 7, 9), (6, 8, 10)):
        s, e, w = kp[:, shoulder], kp[:, elbow], kp[:, wrist]
        length = np.linalg.norm(e[:, :2] - s[:, :2], axis=1) + np.linalg.norm(w[:, :2] - e[:, :2], axis=1)
        reach = np.linalg.norm(w[:, :2] - s[:, :2], axis=1)
        seen = (s[:, 2] > 0) & (e[:, 2] > 0) & (w[:, 2] > 0) & (length > 0)
        bent |= seen & (reach < straightness * length)
    return bent


def _overlaps(box: np.ndarray, others: np.ndarray) -> np.ndarray:
    others = np.asarray(others).reshape(-1, 4)
    return (np.minimum(box[2], others[:, 2]) > np.maximum(box[0], others[:, 0])) & (
        np.minimum(box[3], others[:, 3]) > np.maximum(box[1], others[:, 1])
    )


def _hide(kp: np.ndarray, cover: np.ndarray) -> None:
    """Visibility 2 → 1 for keypoints on pixels of ``cover`` (in place)."""
    h, w = cover.shape
    u = np.clip(np.round(kp[:, 0]).astype(int), 0, w - 1)
    v = np.clip(np.round(kp[:, 1]).astype(int), 0, h - 1)
    kp[(kp[:, 2] == 2) & cover[v, u], 2] = 1


class EpochSampler(Sampler[int]):
    """Random ``num_samples`` of ``size`` items per epoch (without replacement, with probabilities ∝
    ``weights`` when given), as keys ``epoch · size + item`` (see `DetectionFrames`)."""

    def __init__(self, size: int, num_samples: int | None = None, seed: int = 0, weights: np.ndarray | None = None):
        self.size = int(size)
        self.num_samples = self.size if num_samples is None else min(int(num_samples), self.size)
        self.seed = seed
        self.epoch = 0
        self.p = None if weights is None else np.asarray(weights, np.float64) / np.sum(weights)

    def __len__(self) -> int:
        return self.num_samples

    def __iter__(self) -> Iterator[int]:
        rng = np.random.default_rng([self.seed, self.epoch])
        perm = rng.choice(self.size, self.num_samples, replace=False, p=self.p)
        base = self.epoch * self.size
        self.epoch += 1
        return iter((base + perm).tolist())


def _check_frames(frames: np.ndarray) -> np.ndarray:
    if frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[-1] != 3:
        raise DataFormatError(f"frames: {frames.dtype} {list(frames.shape)}, expected uint8 [N, H, W, 3] (BGR)")
    return frames


def photometric(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Colour-channel permutation or grey, brightness / contrast / channel gain, sometimes a blur, then
    Gaussian noise; uint8 in and out."""
    x = img.astype(np.float32)
    if rng.random() < 0.5:  # clothes come in few colours per session: permute the colour channels
        x = x[:, :, rng.permutation(3)]
    if rng.random() < 0.1:
        x = np.repeat(x.mean(axis=2, keepdims=True), 3, axis=2)
    gain = rng.uniform(0.6, 1.4) * rng.uniform(0.9, 1.1, size=3).astype(np.float32)
    contrast = rng.uniform(0.7, 1.3)
    mean = x.mean()
    x = (x - mean) * contrast + mean
    x = x * gain
    if rng.random() < 0.2:
        x = cv2.GaussianBlur(x, (0, 0), rng.uniform(0.5, 1.2))
    sigma = rng.uniform(0.0, 8.0)
    if sigma > 0.5:
        x = x + rng.normal(0.0, sigma, size=x.shape).astype(np.float32)
    return np.clip(x, 0, 255).astype(np.uint8)


def to_tensor(img: np.ndarray) -> torch.Tensor:
    """``uint8 [H, W, 3]`` BGR → ``float32 [3, H, W]`` in 0..1 (the networks' input)."""
    return torch.from_numpy(np.ascontiguousarray(img.transpose(2, 0, 1))).float().div_(255.0)


class DetectionFrames(Dataset):
    """Frames → CenterNet / TTFNet targets at stride 4 of the detector's input.

    Item: ``image`` [3, h, w] (0..1), ``heatmap`` [1, h/4, w/4] (Gaussian peaks of 1 at the centres,
    TTFNet's elliptical Gaussians of σ = 0.54 · size / 6), ``weight`` [1, h/4, w/4] (0 over ignored
    people), ``box`` [4, h/4, w/4] (x0, y0, x1, y1 input px of the person each cell regresses) and
    ``box_weight`` [1, h/4, w/4] (0 where none).
    input_scale: frame → input scale (the network's). augment: training augmentation, drawn from
    ``seed``, the item and the epoch: key ``k`` is item ``k % len`` in epoch ``k // len`` (what
    `EpochSampler` yields, so that worker processes need no shared epoch counter). frame_session:
    the session of each frame; given, training also pastes people from other moments of the
    session (`PeoplePaster`, with ``lying_boost``) into a share ``paste_prob`` of the frames; a share
    ``near_prob`` of those pastes overlaps someone already there (occlusion).
    """

    def __init__(
        self,
        frames: np.ndarray,
        targets: FrameTargets,
        input_scale: float = 0.5,
        augment: bool = False,
        stride: int = 4,
        seed: int = 0,
        frame_session: np.ndarray | None = None,
        paste_prob: float = 0.5,
        lying_boost: float = 2.0,
        near_prob: float = 0.3,
    ):
        self.frames = _check_frames(frames)
        self.targets = targets
        self.paster = (
            PeoplePaster(frames, targets, frame_session, lying_boost=lying_boost)
            if augment and frame_session is not None
            else None
        )
        self.paste_prob = paste_prob
        self.near_prob = near_prob
        self.rows_of = [[] for _ in range(len(frames))]
        for r, f in enumerate(targets.frame):
            self.rows_of[f].append(r)
        self.scale = float(input_scale)
        self.augment = augment
        self.stride = stride
        self.seed = seed
        _, self.height, self.width, _ = frames.shape
        self.in_h, self.in_w = detector_input_size(self.height, self.width, self.scale)
        # the region of the input holding image (below / right of it is padding)
        self.valid_h = int(round(self.height * self.scale))
        self.valid_w = int(round(self.width * self.scale))

    def __len__(self) -> int:
        return len(self.frames)

    def sample_weights(self, lying_boost: float = 2.0) -> np.ndarray:
        """float64 [N]: frames holding n lying (non-ignored) people weigh 1 + lying_boost · n (for `EpochSampler`)."""
        t = self.targets
        n = np.bincount(t.frame[is_lying(t.box) & ~t.ignore], minlength=len(self.frames))
        return 1.0 + lying_boost * n

    def __getitem__(self, key: int) -> dict[str, torch.Tensor]:
        epoch, i = divmod(int(key), len(self))
        rng = np.random.default_rng([self.seed, epoch, i])
        img = self.frames[i]
        rows = self.rows_of[i]
        boxes = self.targets.box[rows].astype(np.float64).reshape(-1, 4)
        ignore = self.targets.ignore[rows].copy()
        if self.paster is not None and rng.random() < self.paste_prob:
            near = int(rng.choice(rows)) if rows and rng.random() < self.near_prob else None
            img, boxes, _, ignore = self.paster(i, rng, max_people=1 if near is not None else 2, near=near)
            boxes = boxes.astype(np.float64)
        s = self.scale
        m = np.array([[s, 0, 0], [0, s, 0]], dtype=np.float64)
        flip = False
        if self.augment:
            zoom = rng.uniform(0.85, 1.25)
            flip = rng.random() < 0.5
            cx = self.width / 2 + rng.uniform(-0.1, 0.1) * self.width
            cy = self.height / 2 + rng.uniform(-0.1, 0.1) * self.height
            a = s * zoom
            fx = -a if flip else a
            m = np.array([[fx, 0, self.valid_w / 2 - fx * cx], [0, a, self.valid_h / 2 - a * cy]])
        inp = cv2.warpAffine(img, m, (self.in_w, self.in_h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        if self.augment:  # after the warp: the same jitter on 4× fewer pixels
            inp = photometric(inp, rng)
        if self.valid_h < self.in_h or self.valid_w < self.in_w:
            inp[self.valid_h :] = 0
            inp[:, self.valid_w :] = 0
        # boxes into input pixels
        xs = boxes[:, [0, 2]] * m[0, 0] + m[0, 2]
        ys = boxes[:, [1, 3]] * m[1, 1] + m[1, 2]
        b = np.column_stack([xs.min(1), ys.min(1), xs.max(1), ys.max(1)])
        area = np.prod(b[:, 2:] - b[:, :2], axis=1)
        bc = np.column_stack([np.clip(b[:, [0, 2]], 0, self.valid_w), np.clip(b[:, [1, 3]], 0, self.valid_h)])
        bc = bc[:, [0, 2, 1, 3]]
        area_c = np.prod(np.clip(bc[:, 2:] - bc[:, :2], 0, None), axis=1)
        gone = area_c < 1.0
        ignore |= area_c < 0.5 * np.maximum(area, 1e-9)  # mostly pushed out of view by the jitter
        return self._targets(inp, bc, ignore, gone)

    def _targets(self, inp: np.ndarray, boxes: np.ndarray, ignore: np.ndarray, gone: np.ndarray) -> dict:
        st = self.stride
        ho, wo = self.in_h // st, self.in_w // st
        heat = np.zeros((ho, wo), np.float32)
        weight = np.ones((ho, wo), np.float32)
        box_target = np.zeros((4, ho, wo), np.float32)
        box_weight = np.zeros((ho, wo), np.float32)
        gy, gx = np.mgrid[0:ho, 0:wo].astype(np.float32)
        ignored_region = np.zeros((ho, wo), bool)
        areas = np.prod(np.clip(boxes[:, 2:] - boxes[:, :2], 0, None), axis=1)
        for k in sorted(np.flatnonzero(~gone), key=lambda k: -areas[k]):  # smaller people win shared cells
            x0, y0, x1, y1 = boxes[k] / st
            if ignore[k]:
                ignored_region[int(np.floor(y0)) : int(np.ceil(y1)), int(np.floor(x0)) : int(np.ceil(x1))] = True
                continue
            w, h = max(x1 - x0, 0.25), max(y1 - y0, 0.25)
            ix, iy = min(int((x0 + x1) / 2), wo - 1), min(int((y0 + y1) / 2), ho - 1)
            sx, sy = max(0.54 * w / 6, 0.4), max(0.54 * h / 6, 0.4)
            g = np.exp(-((gx - ix) ** 2) / (2 * sx**2) - ((gy - iy) ** 2) / (2 * sy**2))
            np.maximum(heat, g, out=heat)
            heat[iy, ix] = 1.0
            # TTFNet: the cells of the Gaussian inside the box regress its edges, weighted by the
            # Gaussian and normalised to log(area) per person (big people do not drown small ones)
            inside = (g > 0.05) & (gx + 0.5 > x0) & (gx + 0.5 < x1) & (gy + 0.5 > y0) & (gy + 0.5 < y1)
            inside[iy, ix] = True
            gw = np.where(inside, g, 0.0)
            box_target[:, inside] = boxes[k][:, None]
            box_weight[inside] = (gw[inside] / gw.sum() * np.log(max(areas[k], 2.0))).astype(np.float32)
        weight[ignored_region & (heat < 0.1)] = 0.0
        return {
            "image": to_tensor(inp),
            "heatmap": torch.from_numpy(heat)[None],
            "weight": torch.from_numpy(weight)[None],
            "box": torch.from_numpy(box_target),
            "box_weight": torch.from_numpy(box_weight)[None],
        }


class PoseCrops(Dataset):
    """Person crops → 17 keypoint heatmaps at ``output_stride`` (the network's) of the crop.

    One item per usable person (not ignored, at least ``min_keypoints`` keypoints in the image).
    Item: ``image`` [3, H, W] (0..1), ``heatmap`` [17, H/s, W/s] (Gaussians of peak 1, ``sigma``
    cells), ``weight`` [17] (1 seen, ``hidden_weight`` hidden behind someone, 0 outside the image or
    the crop); keys as in `DetectionFrames`. Training jitters the box (scale ``±box_jitter``, shift)
    as a detector would, rotates a share ``rotate_prob`` of the crops by up to ±``rotate_deg``, flips,
    and applies the photometric jitter. margin: box enlargement before
    padding to the crop's aspect (the same as `radteach.camera.pose.SyntheticPose`). frame_session:
    as in `DetectionFrames` (people pasted into a share ``paste_prob`` of the crops' frames,
    occluding some).
    """

    def __init__(
        self,
        frames: np.ndarray,
        targets: FrameTargets,
        input_height: int = 96,
        input_width: int = 64,
        margin: float = 1.2,
        sigma: float = 1.0,
        augment: bool = False,
        box_jitter: float = 0.12,
        hidden_weight: float = 0.5,
        min_keypoints: int = 4,
        seed: int = 0,
        frame_session: np.ndarray | None = None,
        paste_prob: float = 0.3,
        rotate_deg: float = 20.0,
        rotate_prob: float = 0.0,
        output_stride: int = 4,
    ):
        self.frames = _check_frames(frames)
        self.targets = targets
        self.paster = PeoplePaster(frames, targets, frame_session) if augment and frame_session is not None else None
        self.paste_prob = paste_prob
        self.rotate_deg = rotate_deg
        self.rotate_prob = rotate_prob
        self.stride = int(output_stride)
        usable = (~targets.ignore) & ((targets.keypoints[:, :, 2] > 0).sum(1) >= min_keypoints)
        self.rows = np.flatnonzero(usable)
        self.h, self.w = int(input_height), int(input_width)
        self.margin = margin
        self.sigma = sigma
        self.augment = augment
        self.box_jitter = box_jitter
        self.hidden_weight = hidden_weight
        self.seed = seed

    def __len__(self) -> int:
        return len(self.rows)

    def sample_weights(self, lying_boost: float = 2.0, bent_arm_boost: float = 0.0) -> np.ndarray:
        """float64 [len]: lying people weigh 1 + lying_boost, people with a bent arm (`has_bent_arm`: rare in
        walking-heavy renders) 1 + bent_arm_boost, both 1 + both (for `EpochSampler`)."""
        t = self.targets
        return 1.0 + lying_boost * is_lying(t.box[self.rows]) + bent_arm_boost * has_bent_arm(t.keypoints[self.rows])

    def __getitem__(self, key: int) -> dict[str, torch.Tensor]:
        epoch, i = divmod(int(key), len(self))
        r = self.rows[i]
        rng = np.random.default_rng([self.seed, epoch, i])
        img = self.frames[self.targets.frame[r]]
        box = self.targets.box[r].astype(np.float64)
        kp = self.targets.keypoints[r].astype(np.float64)
        flip = False
        if self.paster is not None and rng.random() < self.paste_prob:  # someone may walk in front
            f = int(self.targets.frame[r])
            img, _, kps, _ = self.paster(f, rng, max_people=1, near=r)
            kp = kps[self.paster.rows_of[f].index(r)].astype(np.float64)
        if self.augment:
            w, h = box[2] - box[0], box[3] - box[1]
            j = self.box_jitter
            cx = (box[0] + box[2]) / 2 + rng.uniform(-j, j) * w * 0.5
            cy = (box[1] + box[3]) / 2 + rng.uniform(-j, j) * h * 0.5
            w *= rng.uniform(1 - j, 1 + j)
            h *= rng.uniform(1 - j, 1 + j)
            box = np.array([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2])
            flip = rng.random() < 0.5
        m = crop_affine(box, self.w, self.h, self.margin)
        if self.augment and rng.random() < self.rotate_prob:
            angle = rng.uniform(-self.rotate_deg, self.rotate_deg)
            rot = cv2.getRotationMatrix2D(((self.w - 1) / 2, (self.h - 1) / 2), angle, 1.0)
            m = rot @ np.vstack([m, [0, 0, 1]])
        if flip:
            m = np.array([[-1.0, 0.0, self.w - 1.0], [0.0, 1.0, 0.0]]) @ np.vstack([m, [0, 0, 1]])
        crop = cv2.warpAffine(img, m, (self.w, self.h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        if self.augment:
            crop = photometric(crop, rng)
        uv = kp[:, :2] @ m[:, :2].T + m[:, 2]
        vis = kp[:, 2]
        if flip:
            uv, vis = uv[list(COCO17_FLIP)], vis[list(COCO17_FLIP)]
        weight = np.where(vis >= 2, 1.0, np.where(vis >= 1, self.hidden_weight, 0.0))
        inside = (uv[:, 0] >= 0) & (uv[:, 0] <= self.w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= self.h - 1)
        weight = weight * inside
        # heatmap cell j is centred on crop pixel s·j + (s − 1) / 2
        st = self.stride
        hu = (uv - (st - 1) / 2) / st
        ho, wo = self.h // st, self.w // st
        gy, gx = np.mgrid[0:ho, 0:wo].astype(np.float32)
        d2 = (gx[None] - hu[:, 0, None, None]) ** 2 + (gy[None] - hu[:, 1, None, None]) ** 2
        heat = np.exp(-d2 / (2 * self.sigma**2)).astype(np.float32) * (weight > 0)[:, None, None]
        return {
            "image": to_tensor(crop),
            "heatmap": torch.from_numpy(heat),
            "weight": torch.from_numpy(weight.astype(np.float32)),
        }
