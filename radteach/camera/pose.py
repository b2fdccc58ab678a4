"""2D pose: frames and their person boxes in, COCO-17 keypoints ``float32 [n, 17, 3]`` (u, v, score) out.

Two options, each built from a Hydra ``_target_`` config (``conf/teacher/pose/``):

- `SyntheticPose`: radteach's top-down `TinyPoseNet`, trained on simulator renders. Each box is
  enlarged by ``margin``, padded to the network's aspect ratio (never stretched; a lying person's
  box is turned a quarter so that it fills the portrait crop), cropped with one affine warp, and
  all crops of a batch of frames go through the network at once; the heatmap peaks are mapped back
  to full-frame pixels.
- `KeypointRcnnPose`: torchvision's COCO Keypoint R-CNN (ResNet-50-FPN) from a local weights file;
  it finds its own people, whose instances are matched to the given boxes by IoU.

u, v are pixels of the full frame (u right, v down); score 0..1. Whatever the model, its output is
checked with `radteach.camera.types.check_keypoints` (17 keypoints or a `DataFormatError`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np
import torch
from torchvision.ops import box_iou

from radteach.camera.detect import ImageChecker, load_into, load_torchvision_state
from radteach.camera.types import NUM_KEYPOINTS, Detections, check_keypoints
from radteach.coco import COCO17_FLIP
from radteach.errors import ConfigError, DataFormatError
from radteach.models.teacher_nets import TinyPoseNet, decode_heatmaps
from radteach.models.weights import load_weights

TRAIN_HOW = "python -m radteach train +exp=teacher_synth makes it (or give weights=PATH)"
KEYPOINT_RCNN_FILE = "keypointrcnn_resnet50_fpn_coco-fc266e95.pth"


@runtime_checkable
class PoseEstimator(Protocol):
    """Anything with ``estimate(images, detections) -> list[float32 [n_i, 17, 3]]`` (u, v px, score)."""

    def estimate(self, images: Sequence[np.ndarray], detections: Sequence[Detections]) -> list[np.ndarray]: ...


def crop_affine(
    box: np.ndarray, out_width: int, out_height: int, margin: float = 1.2, upright: bool = True
) -> np.ndarray:
    """2×3 affine ``float64`` mapping frame pixels to crop pixels for one box (x0, y0, x1, y1).

    The box is enlarged by ``margin`` about its centre, then its shorter side (relative to the crop's
    aspect ratio) is extended so that it fits the crop exactly: the person keeps its proportions.
    upright: when the crop is taller than wide and the box wider than tall (someone lying), the box is
    turned by 90° (its x axis along the crop's y axis) so that the person fills the crop's long side.
    Pixel centres are at integer coordinates in both images (OpenCV's convention).
    """
    x0, y0, x1, y1 = (float(v) for v in box)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    w = max(x1 - x0, 1.0) * margin
    h = max(y1 - y0, 1.0) * margin
    turn = upright and out_height > out_width and w > h
    if turn:
        w, h = h, w
    aspect = out_width / out_height
    if w / h > aspect:
        h = w / aspect
    else:
        w = h * aspect
    s = out_width / w
    # crop = s · R · (p − c) + crop centre, R the identity or a quarter turn (x → y, y → −x)
    rot = np.array([[0.0, -1.0], [1.0, 0.0]]) if turn else np.eye(2)
    a = s * rot
    t = np.array([(out_width - 1) / 2, (out_height - 1) / 2]) - a @ np.array([cx, cy])
    return np.column_stack([a, t])


def _check_pairs(where: str, images: Sequence[np.ndarray], detections: Sequence[Detections]) -> None:
    if len(images) != len(detections):
        raise DataFormatError(f"{where}: {len(images)} images but {len(detections)} detections, expected one per image")


class SyntheticPose:
    """radteach's `TinyPoseNet` on a crop of each detected person.

    weights: a radteach weights file (a bare name is looked up in ``radteach/weights/``).
    margin: box enlargement before cropping (as in training; None: the value stored in the file).
    flip_test: average with the mirrored crop (twice the network's cost; +2.6 points of PCK@0.2 on
    held-out simulated sessions).
    batch_size: most crops per network call. image_size: (width, height) of the frames; None: the
    first frame's. num_threads: torch's CPU threads (None: leave as is).
    """

    def __init__(
        self,
        weights: str | Path = "teacher_pose.pt",
        margin: float | None = None,
        flip_test: bool = True,
        batch_size: int = 64,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ):
        self.model, self.meta = load_weights(weights, "synthetic pose network", TRAIN_HOW, expected=TinyPoseNet)
        self._setup(margin, flip_test, batch_size, image_size, num_threads)

    @classmethod
    def from_model(cls, model: TinyPoseNet, **kwargs) -> SyntheticPose:
        """Wrap a network in memory (e.g. during training) instead of loading a file."""
        self = cls.__new__(cls)
        self.model, self.meta = model.eval(), {}
        self._setup(**kwargs)
        return self

    def _setup(
        self,
        margin: float | None = None,
        flip_test: bool = True,
        batch_size: int = 64,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ) -> None:
        self.margin = float(margin if margin is not None else self.meta.get("margin", 1.2))
        if self.margin <= 0:
            raise ConfigError(f"teacher.pose.margin is {margin}, expected > 0")
        self.flip_test = bool(flip_test)
        self.batch_size = int(batch_size)
        self.check = ImageChecker("SyntheticPose", image_size)
        if num_threads is not None:
            torch.set_num_threads(int(num_threads))

    def estimate(self, images: Sequence[np.ndarray], detections: Sequence[Detections]) -> list[np.ndarray]:
        _check_pairs("SyntheticPose", images, detections)
        self.check(images)
        counts = [len(d) for d in detections]
        total = sum(counts)
        if total == 0:
            return [np.zeros((0, NUM_KEYPOINTS, 3), np.float32) for _ in counts]
        ch, cw = self.model.input_height, self.model.input_width
        crops = np.zeros((total, ch, cw, 3), np.uint8)
        mats = np.zeros((total, 2, 3))
        k = 0
        for img, det in zip(images, detections, strict=True):
            for box in det.boxes:
                mats[k] = crop_affine(box, cw, ch, self.margin)
                crops[k] = cv2.warpAffine(img, mats[k], (cw, ch), flags=cv2.INTER_LINEAR)
                k += 1
        x = torch.from_numpy(crops).permute(0, 3, 1, 2).float().div_(255.0)
        uv_parts, score_parts = [], []
        with torch.inference_mode():
            for start in range(0, total, self.batch_size):
                xb = x[start : start + self.batch_size]
                heat = self.model(xb)
                if self.flip_test and heat.shape[1] == NUM_KEYPOINTS:  # other counts fail check_keypoints below
                    mirrored = torch.flip(self.model(torch.flip(xb, dims=[3])), dims=[3])[:, list(COCO17_FLIP)]
                    heat = 0.5 * (heat + mirrored)
                uv, score = decode_heatmaps(heat)
                uv_parts.append(uv)
                score_parts.append(score)
        st = self.model.stride
        uv = torch.cat(uv_parts).double().numpy() * st + (st - 1) / 2  # crop pixels
        score = torch.cat(score_parts).clamp(0, 1).numpy()
        # back to the frame: invert each crop's x' = A·x + t
        inv = np.linalg.inv(mats[:, :, :2])  # [n, 2, 2]
        frame_uv = np.einsum("nij,nkj->nki", inv, uv - mats[:, None, :, 2])
        kp = np.concatenate([frame_uv, score[..., None]], axis=-1).astype(np.float32)
        kp = check_keypoints(kp, "SyntheticPose output")
        return list(np.split(kp, np.cumsum(counts)[:-1]))


class KeypointRcnnPose:
    """torchvision's COCO Keypoint R-CNN (ResNet-50-FPN), weights from a local file.

    The network detects people itself; each given box takes the keypoints of the instance with the
    highest IoU (at least ``min_iou``, greedily, best IoU first); an unmatched box gets its centre
    with score 0 for every keypoint. Keypoint scores are torchvision's heatmap logits through a
    sigmoid. weights: the ``.pth`` from download.pytorch.org (`KEYPOINT_RCNN_FILE`) or a radteach
    weights file holding that state dict. min_size / max_size: torchvision's internal resize.
    """

    def __init__(
        self,
        weights: str | Path | None = None,
        min_iou: float = 0.3,
        score_threshold: float = 0.3,
        min_size: int = 800,
        max_size: int = 1333,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ):
        from torchvision.models.detection import keypointrcnn_resnet50_fpn

        state = load_torchvision_state(weights, "Keypoint R-CNN pose", KEYPOINT_RCNN_FILE)
        self.model = keypointrcnn_resnet50_fpn(
            weights=None,
            weights_backbone=None,
            num_classes=2,
            num_keypoints=NUM_KEYPOINTS,
            box_score_thresh=float(score_threshold),
            min_size=int(min_size),
            max_size=int(max_size),
        )
        load_into(self.model, state, weights, KEYPOINT_RCNN_FILE)
        self.model.eval()
        self.min_iou = float(min_iou)
        self.check = ImageChecker("KeypointRcnnPose", image_size)
        if num_threads is not None:
            torch.set_num_threads(int(num_threads))

    def estimate(self, images: Sequence[np.ndarray], detections: Sequence[Detections]) -> list[np.ndarray]:
        _check_pairs("KeypointRcnnPose", images, detections)
        self.check(images)
        need = [k for k, d in enumerate(detections) if len(d)]
        result = [np.zeros((0, NUM_KEYPOINTS, 3), np.float32) for _ in detections]
        if not need:
            return result
        x = [
            torch.from_numpy(np.ascontiguousarray(images[k][:, :, ::-1].transpose(2, 0, 1))).float() / 255 for k in need
        ]
        with torch.inference_mode():
            outs = self.model(x)
        for k, o in zip(need, outs, strict=True):
            kp = o["keypoints"]
            if kp.ndim != 3 or kp.shape[1] != NUM_KEYPOINTS:
                check_keypoints(kp.numpy(), "KeypointRcnnPose output")
            kp_out = self._match(detections[k].boxes, o["boxes"], kp, o["keypoints_scores"])
            result[k] = check_keypoints(kp_out, "KeypointRcnnPose output")
        return result

    def _match(self, boxes: np.ndarray, found: torch.Tensor, kp: torch.Tensor, kp_score: torch.Tensor) -> np.ndarray:
        n = len(boxes)
        out = np.zeros((n, NUM_KEYPOINTS, 3), np.float32)
        out[:, :, 0] = (0.5 * (boxes[:, 0] + boxes[:, 2]))[:, None]
        out[:, :, 1] = (0.5 * (boxes[:, 1] + boxes[:, 3]))[:, None]
        if len(found) == 0:
            return out
        iou = box_iou(torch.from_numpy(boxes).float(), found.float()).numpy()
        taken_rows, taken_cols = set(), set()
        for flat in np.argsort(-iou, axis=None):
            i, j = np.unravel_index(flat, iou.shape)
            if iou[i, j] < self.min_iou:
                break
            if i in taken_rows or j in taken_cols:
                continue
            taken_rows.add(i)
            taken_cols.add(j)
            out[i, :, :2] = kp[j, :, :2].numpy()
            out[i, :, 2] = torch.sigmoid(kp_score[j]).numpy()
        return out
