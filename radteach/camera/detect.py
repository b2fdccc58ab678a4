"""Person detectors: a batch of BGR frames in, one `Detections` per frame out.

Three options, each built from a Hydra ``_target_`` config (``conf/teacher/detector/``):

- `SyntheticDetector`: radteach's `TinyCenterNet`, trained on simulator renders
  (``python -m radteach train +exp=teacher_synth``); the default for simulated sessions.
- `HogDetector`: OpenCV's shipped HOG + linear SVM people detector (Dalal & Triggs); needs no
  download, a real (if weak) detector for real webcams.
- `FasterRcnnDetector`: torchvision's COCO Faster R-CNN (ResNet-50-FPN or MobileNetV3-FPN), with
  the weights read from a local file; only class 1 (person) is kept.

Every detector checks its input: ``uint8 [H, W, 3]`` images, all of the size it was set up for
(``image_size=(width, height)``, or the size of the first image it sees), else a `DataFormatError`.
Boxes are x0, y0, x1, y1 in pixels of the full frame, clipped to it; scores 0..1, best first.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np
import torch
from torchvision.ops import nms

from radteach.camera.types import Detections
from radteach.errors import ConfigError, DataFormatError, MissingWeightsError
from radteach.models.teacher_nets import TinyCenterNet, decode_centernet, detector_input_size
from radteach.models.weights import FORMAT, load_weights, require_file

TRAIN_HOW = "python -m radteach train +exp=teacher_synth makes it (or give weights=PATH)"
TORCHVISION_URL = "https://download.pytorch.org/models/"
# Files as published by torchvision (COCO weights of each architecture).
FASTER_RCNN_FILES = {
    "resnet50_fpn": "fasterrcnn_resnet50_fpn_coco-258fb6c6.pth",
    "mobilenet_v3": "fasterrcnn_mobilenet_v3_large_fpn-fb6a3cc7.pth",
}
COCO_PERSON = 1


@runtime_checkable
class Detector(Protocol):
    """Anything with ``detect(images) -> list[Detections]`` (one per BGR ``uint8 [H, W, 3]`` frame)."""

    def detect(self, images: Sequence[np.ndarray]) -> list[Detections]: ...


def describe_image(img: object) -> str:
    if isinstance(img, np.ndarray):
        return f"{img.dtype} {list(img.shape)}"
    return type(img).__name__


class ImageChecker:
    """Checks batches of frames: ``uint8 [H, W, 3]``, all ``size`` (width, height), fixed by the first frame
    when not given."""

    def __init__(self, where: str, size: Sequence[int] | None = None):
        self.where = where
        if size is not None:
            size = tuple(int(s) for s in size)
            if len(size) != 2 or min(size) < 1:
                raise ConfigError(f"{where}.image_size is {list(size)}, expected [width, height] in pixels")
        self.size: tuple[int, int] | None = size

    def __call__(self, images: Sequence[np.ndarray]) -> None:
        for k, img in enumerate(images):
            if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
                raise DataFormatError(
                    f"{self.where}: image {k} is {describe_image(img)}, expected uint8 [H, W, 3] (BGR)"
                )
            h, w = img.shape[:2]
            if self.size is None:
                self.size = (w, h)
            elif (w, h) != self.size:
                raise DataFormatError(
                    f"{self.where}: image {k} is {w}×{h} px, expected {self.size[0]}×{self.size[1]} px "
                    "(the size this detector was set up for)"
                )


def _finish(boxes: torch.Tensor, scores: torch.Tensor, width: int, height: int, nms_iou: float | None) -> Detections:
    """Clip to the frame, drop empty boxes, optional IoU NMS, best first."""
    boxes = boxes.float().clone()
    boxes[:, 0::2] = boxes[:, 0::2].clamp(0, width)
    boxes[:, 1::2] = boxes[:, 1::2].clamp(0, height)
    ok = (boxes[:, 2] - boxes[:, 0] >= 1) & (boxes[:, 3] - boxes[:, 1] >= 1)
    boxes, scores = boxes[ok], scores[ok].float()
    keep = nms(boxes, scores, nms_iou) if nms_iou is not None and len(boxes) else torch.argsort(scores, descending=True)
    return Detections(boxes[keep].numpy(), scores[keep].numpy())


def _set_threads(num_threads: int | None) -> None:
    if num_threads is not None:
        torch.set_num_threads(int(num_threads))


class SyntheticDetector:
    """radteach's `TinyCenterNet` person detector, trained on simulator renders.

    weights: a radteach weights file (a bare name is looked up in ``radteach/weights/``).
    score_threshold: minimum centre-heatmap score. max_people: most detections per frame.
    nms_iou: IoU above which the weaker of two boxes is dropped (after the heatmap's max-pool NMS).
    image_size: (width, height) of the frames; None: the first frame's. num_threads: torch's CPU
    threads (None: leave as is).
    """

    def __init__(
        self,
        weights: str | Path = "teacher_detector.pt",
        score_threshold: float = 0.3,
        max_people: int = 20,
        nms_iou: float = 0.6,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ):
        self.model, self.meta = load_weights(weights, "synthetic person detector", TRAIN_HOW, expected=TinyCenterNet)
        self._setup(score_threshold, max_people, nms_iou, image_size, num_threads)

    @classmethod
    def from_model(cls, model: TinyCenterNet, **kwargs) -> SyntheticDetector:
        """Wrap a network in memory (e.g. during training) instead of loading a file."""
        self = cls.__new__(cls)
        self.model, self.meta = model.eval(), {}
        self._setup(**kwargs)
        return self

    def _setup(
        self,
        score_threshold: float = 0.3,
        max_people: int = 20,
        nms_iou: float = 0.6,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ) -> None:
        if not 0.0 <= score_threshold <= 1.0:
            raise ConfigError(f"teacher.detector.score_threshold is {score_threshold}, expected 0..1")
        self.score_threshold = float(score_threshold)
        self.max_people = int(max_people)
        self.nms_iou = nms_iou
        self.check = ImageChecker("SyntheticDetector", image_size)
        _set_threads(num_threads)

    def detect(self, images: Sequence[np.ndarray]) -> list[Detections]:
        self.check(images)
        if len(images) == 0:
            return []
        h, w = images[0].shape[:2]
        s = self.model.input_scale
        in_h, in_w = detector_input_size(h, w, s)
        m = np.array([[s, 0, 0], [0, s, 0]], dtype=np.float64)
        batch = np.zeros((len(images), in_h, in_w, 3), np.uint8)
        vh, vw = int(round(h * s)), int(round(w * s))
        for k, img in enumerate(images):
            batch[k, :vh, :vw] = cv2.warpAffine(img, m, (vw, vh), flags=cv2.INTER_LINEAR)
        x = torch.from_numpy(batch).permute(0, 3, 1, 2).float().div_(255.0)
        with torch.inference_mode():
            out = self.model(x)
            decoded = decode_centernet(out, self.max_people, self.score_threshold, self.model.stride)
        return [_finish(b / s, sc, w, h, self.nms_iou) for b, sc in decoded]


class HogDetector:
    """OpenCV's default HOG people detector (64×128 window, linear SVM trained on INRIA pedestrians).

    upscale: frames are enlarged by this factor first, since the window finds only people about
    96 px tall and taller (2: a 320×240 frame finds people from about 50 px). hit_threshold: SVM
    margin threshold; score_threshold: minimum of the score ``sigmoid(margin)``. win_stride, scale:
    of ``detectMultiScale``. nms_iou: IoU NMS over the raw windows. tighten: shrink each window by
    15 % of its width and 5 % of its height per side (OpenCV's peopledetect sample), since the
    window is padded around the person.
    """

    def __init__(
        self,
        upscale: float = 2.0,
        hit_threshold: float = 0.0,
        score_threshold: float = 0.5,
        win_stride: int = 8,
        scale: float = 1.05,
        nms_iou: float = 0.45,
        tighten: bool = True,
        image_size: Sequence[int] | None = None,
    ):
        if upscale <= 0:
            raise ConfigError(f"teacher.detector.upscale is {upscale}, expected > 0")
        self.hog = cv2.HOGDescriptor()
        self.hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
        self.upscale = float(upscale)
        self.hit_threshold = float(hit_threshold)
        self.score_threshold = float(score_threshold)
        self.win_stride = int(win_stride)
        self.scale = float(scale)
        self.nms_iou = float(nms_iou)
        self.tighten = bool(tighten)
        self.check = ImageChecker("HogDetector", image_size)

    def detect(self, images: Sequence[np.ndarray]) -> list[Detections]:
        self.check(images)
        out = []
        for img in images:
            h, w = img.shape[:2]
            big = cv2.resize(img, None, fx=self.upscale, fy=self.upscale, interpolation=cv2.INTER_LINEAR)
            if big.shape[0] < 128 or big.shape[1] < 64:
                out.append(Detections.empty())
                continue
            rects, margins = self.hog.detectMultiScale(
                big,
                hitThreshold=self.hit_threshold,
                winStride=(self.win_stride, self.win_stride),
                padding=(8, 8),
                scale=self.scale,
            )
            if len(rects) == 0:
                out.append(Detections.empty())
                continue
            r = np.asarray(rects, dtype=np.float32).reshape(-1, 4)
            if self.tighten:
                r = r + np.column_stack([0.15 * r[:, 2], 0.05 * r[:, 3], -0.3 * r[:, 2], -0.1 * r[:, 3]])
            boxes = np.column_stack([r[:, 0], r[:, 1], r[:, 0] + r[:, 2], r[:, 1] + r[:, 3]]) / self.upscale
            scores = 1.0 / (1.0 + np.exp(-np.asarray(margins, dtype=np.float32).reshape(-1)))
            keep = scores >= self.score_threshold
            out.append(_finish(torch.from_numpy(boxes[keep]), torch.from_numpy(scores[keep]), w, h, self.nms_iou))
        return out


def load_torchvision_state(path: str | Path, what: str, file_name: str) -> dict[str, torch.Tensor]:
    """A torchvision state dict from a local ``.pth`` (as downloaded) or a radteach weights file.

    A missing file is a `MissingWeightsError` naming ``file_name`` and where to download it from.
    """
    how = (
        f"download {TORCHVISION_URL}{file_name} (torchvision's COCO weights) and give its path as weights=PATH, "
        f"or put it in {Path('radteach/weights') / file_name} and give weights={file_name}"
    )
    if path in (None, "", "???"):
        raise MissingWeightsError(f"{what}: no weights file given; {how}")
    p = require_file(path, what, how)
    try:
        blob = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many types for a corrupt file
        raise DataFormatError(f"{p}: not a readable weights file ({type(e).__name__}: {e})") from e
    if isinstance(blob, dict) and blob.get("format") == FORMAT:
        blob = blob["state_dict"]
    if not isinstance(blob, dict) or not all(isinstance(v, torch.Tensor) for v in blob.values()):
        raise DataFormatError(f"{p}: not a state dict of tensors (expected torchvision's {file_name})")
    return blob


def load_into(model: torch.nn.Module, state: dict[str, torch.Tensor], path: str | Path, file_name: str) -> None:
    """``load_state_dict`` with a `DataFormatError` naming the file when the keys or shapes do not fit."""
    try:
        model.load_state_dict(state)
    except RuntimeError as e:
        first = str(e).strip().splitlines()[0]
        raise DataFormatError(f"{path}: does not fit the network ({first}); expected torchvision's {file_name}") from e


class FasterRcnnDetector:
    """torchvision's COCO Faster R-CNN, weights from a local file; keeps class 1 (person).

    weights: the ``.pth`` as downloaded from download.pytorch.org (see `FASTER_RCNN_FILES`) or a
    radteach weights file holding the same state dict. backbone: ``resnet50_fpn`` or ``mobilenet_v3``
    (large, FPN). score_threshold: minimum person score. min_size / max_size: torchvision's internal
    resize (800 / 1333 as trained; smaller is faster on a CPU). nms_iou: the box head's NMS.
    """

    def __init__(
        self,
        weights: str | Path | None = None,
        backbone: str = "resnet50_fpn",
        score_threshold: float = 0.5,
        min_size: int = 800,
        max_size: int = 1333,
        nms_iou: float = 0.5,
        image_size: Sequence[int] | None = None,
        num_threads: int | None = None,
    ):
        from torchvision.models.detection import fasterrcnn_mobilenet_v3_large_fpn, fasterrcnn_resnet50_fpn

        builders = {"resnet50_fpn": fasterrcnn_resnet50_fpn, "mobilenet_v3": fasterrcnn_mobilenet_v3_large_fpn}
        if backbone not in builders:
            raise ConfigError(f"teacher.detector.backbone is {backbone!r}, expected one of {sorted(builders)}")
        file_name = FASTER_RCNN_FILES[backbone]
        state = load_torchvision_state(weights, f"Faster R-CNN ({backbone}) person detector", file_name)
        self.model = builders[backbone](
            weights=None,
            weights_backbone=None,
            num_classes=91,
            box_score_thresh=float(score_threshold),
            box_nms_thresh=float(nms_iou),
            min_size=int(min_size),
            max_size=int(max_size),
        )
        load_into(self.model, state, weights, file_name)
        self.model.eval()
        self.score_threshold = float(score_threshold)
        self.check = ImageChecker("FasterRcnnDetector", image_size)
        _set_threads(num_threads)

    def detect(self, images: Sequence[np.ndarray]) -> list[Detections]:
        self.check(images)
        if len(images) == 0:
            return []
        h, w = images[0].shape[:2]
        x = [torch.from_numpy(np.ascontiguousarray(img[:, :, ::-1].transpose(2, 0, 1))).float() / 255 for img in images]
        with torch.inference_mode():
            outs = self.model(x)
        dets = []
        for o in outs:
            keep = (o["labels"] == COCO_PERSON) & (o["scores"] >= self.score_threshold)
            dets.append(_finish(o["boxes"][keep], o["scores"][keep], w, h, None))
        return dets
