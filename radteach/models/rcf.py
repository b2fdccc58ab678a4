"""Faster R-CNN (Ren et al. 2015) on a small backbone, and the RCF-style camera–radar fusion of it (plain nn.Modules).

Built from torchvision's detection parts, not written again: `AnchorGenerator`, `RPNHead` and
`RegionProposalNetwork` propose boxes from the image features and give the RPN losses; `RoIHeads` samples
the proposals against the targets and post-processes (score threshold, per-class NMS); `MultiScaleRoIAlign`
pools each proposal's image features, `TwoMLPHead` and `FastRCNNPredictor` classify and refine them, and
`fastrcnn_loss` trains them. Backbone (``backbone``): radteach's CSPDarknet (`models.yolox`, YOLOX's sizes)
with torchvision's `FeaturePyramidNetwork`, or torchvision's MobileNetV3-Large with its FPN
(``mobilenet_v3``); both give feature maps at strides 8, 16, 32 and a max-pooled 64.

With ``radar=True`` it is the RCF-style detector ("Research of Target Detection and Classification Techniques
Using Millimeter-Wave Radar and Vision Sensors", RCF-Faster R-CNN):

- **radar proposals** (``radar_proposals``): the batch's ``radar_boxes`` (per image the boxes of the frame's
  radar clusters, their projected 3D extent with a margin: `radteach.data.radar_proposals`) join the RPN's
  own proposals, so a person the camera barely sees still gets a region of interest;
- **a radar feature per proposal** (``radar_features``), camera or radar proposal alike: RoIAlign (7×7, every
  pixel sampled) of the 3-channel radar pseudo-image (depth, radial velocity, SNR; `data.radar_image`) over the
  box, and `box_point_stats` of the radar points whose pixel lies in the box: log(1 + n), whether any, mean and
  spread of their radial velocity (limbs move faster than the torso), mean range and largest SNR; and, with
  ``radar_doppler_frames`` K > 0, the proposal's **micro-Doppler patch** (`box_doppler_patch`): the Doppler
  profiles of the last K radar frames' range-Doppler maps at the range of its radar points, a short
  spectrogram of what moves there (the RCF paper's micro-Doppler signatures);
- **a fusion block** (`RadarRoIFusion`) before the box predictor: ``h + ReLU(W [h; MLP(r)])`` on the box
  head's representation h and the radar feature r.

``radar=False`` is the camera-only Faster R-CNN baseline (``student=faster_rcnn``) with the same backbone,
RPN and heads. Classes: radteach's labels 0..C−1 are torchvision's 1..C (0 is its background); boxes flagged
``ignore`` are left out of the training targets (torchvision has no ignore regions). Images (RGB in [0, 1])
are zero-padded at the bottom and right to a multiple of 32; proposals and detections are clipped to the
unpadded size, so pixel coordinates are those of the input.

`forward(batch)` returns the loss dict in training mode (`losses`) and the detections in eval mode (`detect`),
as torchvision's detectors do. Weights: ``weights`` names a local torchvision state dict (never downloaded),
e.g. ImageNet's ``mobilenet_v3_large-8738ca79.pth`` for the MobileNetV3 backbone; every tensor whose name and
shape fit is loaded.
"""

from __future__ import annotations

import functools
import math
from collections import OrderedDict
from pathlib import Path
from typing import Any

import torch
import torchvision
from torch import nn
from torch.nn import functional as F
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.models.detection.image_list import ImageList
from torchvision.models.detection.roi_heads import RoIHeads, fastrcnn_loss
from torchvision.models.detection.rpn import RegionProposalNetwork, RPNHead
from torchvision.ops.feature_pyramid_network import FeaturePyramidNetwork, LastLevelMaxPool

from radteach.errors import ConfigError, DataFormatError
from radteach.models.base import InputSpec
from radteach.models.weights import require_file
from radteach.models.yolox import CSPDarknet, size_multipliers

BACKBONES = ("cspdarknet", "mobilenet_v3")
STRIDES = (8, 16, 32, 64)
POINT_STATS = ("log_count", "any", "velocity_mean", "velocity_spread", "range_mean", "snr_max")
"""The radar point statistics of a proposal (`box_point_stats`), in order."""
DOPPLER_BINS = 32
"""Doppler bins of a micro-Doppler patch frame (the map's bins max-pooled to this many, whatever the chirp cfg)."""
IMAGENET_MEAN, IMAGENET_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)
WEIGHTS_HOW = (
    "download torchvision's https://download.pytorch.org/models/mobilenet_v3_large-8738ca79.pth (ImageNet, for "
    "backbone mobilenet_v3) once and give its path as student.weights=PATH, or student.weights=null for random init"
)


class CspFpn(nn.Module):
    """radteach's CSPDarknet (strides 8, 16, 32) with torchvision's FPN and its max-pooled level (stride 64)."""

    def __init__(self, depth: float, width: float, out_channels: int):
        super().__init__()
        self.body = CSPDarknet(3, depth, width)
        self.fpn = FeaturePyramidNetwork(list(self.body.channels), out_channels, extra_blocks=LastLevelMaxPool())
        self.out_channels = out_channels

    def forward(self, x: torch.Tensor) -> OrderedDict[str, torch.Tensor]:
        return self.fpn(OrderedDict(zip(("0", "1", "2"), self.body(x), strict=True)))


def mobilenet_fpn() -> nn.Module:
    """torchvision's MobileNetV3-Large (random init, trainable BatchNorm) with its FPN on the stages at strides
    8, 16 and 32 (plus the max-pooled 64); 256 channels."""
    from torchvision.models.detection.backbone_utils import mobilenet_backbone

    norm = functools.partial(nn.BatchNorm2d, eps=0.001, momentum=0.01)  # MobileNetV3's own BatchNorm settings
    return mobilenet_backbone(
        backbone_name="mobilenet_v3_large",
        weights=None,
        fpn=True,
        norm_layer=norm,
        trainable_layers=6,
        returned_layers=[2, 3, 5],
    )


def points_in_boxes(boxes: torch.Tensor, pixels: torch.Tensor) -> torch.Tensor:
    """bool [N, P]: whether point pixel ``pixels[p]`` (col, row) lies in box ``boxes[n]`` (x0, y0, x1, y1 px)."""
    col, row = pixels[:, 0].to(boxes.dtype), pixels[:, 1].to(boxes.dtype)
    return (col >= boxes[:, :1]) & (col <= boxes[:, 2:3]) & (row >= boxes[:, 1:2]) & (row <= boxes[:, 3:4])


@torch.no_grad()
def box_point_stats(
    boxes: torch.Tensor, points: torch.Tensor, pixels: torch.Tensor, scale: tuple[float, float, float]
) -> torch.Tensor:
    """float [N, 6] `POINT_STATS` of the radar points whose pixel lies in each box.

    boxes [N, 4] (x0, y0, x1, y1 px); points [P, 5] (x, y, z, velocity, snr_db; radar frame, m, m/s, dB) and
    pixels [P, 2] (col, row) of one image's valid points; scale: (velocity m/s, range m, SNR dB) divisors.
    A box without points gives zeros.
    """
    v_scale, r_scale, snr_scale = scale
    if len(points) == 0 or len(boxes) == 0:
        return boxes.new_zeros(len(boxes), len(POINT_STATS))
    inside = points_in_boxes(boxes, pixels)
    w = inside.to(boxes.dtype)  # [N, P]
    n = w.sum(dim=1)
    nz = n.clamp_min(1.0)
    p = points.to(boxes.dtype)
    v, rng, snr = p[:, 3], p[:, :3].norm(dim=1), p[:, 4]
    v_mean = w @ v / nz
    v_spread = ((w @ v.square()) / nz - v_mean.square()).clamp_min(0).sqrt()
    snr_max = torch.where(inside, snr[None], torch.full_like(w, -math.inf)).amax(dim=1)
    snr_max = torch.where(n > 0, snr_max, torch.zeros_like(snr_max))
    return torch.stack(
        [
            torch.log1p(n),
            (n > 0).to(w.dtype),
            v_mean / v_scale,
            v_spread / v_scale,
            w @ rng / nz / r_scale,
            snr_max / snr_scale,
        ],
        dim=1,
    )


@torch.no_grad()
def box_doppler_patch(
    boxes: torch.Tensor,
    points: torch.Tensor,
    pixels: torch.Tensor,
    rd: torch.Tensor,
    range_m: torch.Tensor,
    gate_m: float,
    db_scale: float,
) -> torch.Tensor:
    """float [N, K·D]: per box the micro-Doppler patch at the mean range of the radar points whose pixel lies in it.

    boxes [N, 4] px; points [P, 5] / pixels [P, 2] of one image's valid points (as `box_point_stats`); rd
    [K, D, R] that image's last K range-Doppler maps (dB), range_m [R] their range bins. Per box: the maximum
    over the range bins within ``gate_m`` of the points' mean range, per frame and Doppler bin, minus the frame's
    median (its noise floor), clipped at 0 and divided by ``db_scale``. A box without points gives zeros.
    """
    K, D, R = rd.shape
    out = boxes.new_zeros(len(boxes), K * D)
    if len(points) == 0 or len(boxes) == 0:
        return out
    inside = points_in_boxes(boxes, pixels)
    n = inside.sum(dim=1)
    if not bool((n > 0).any()):
        return out
    rng = points[:, :3].to(boxes.dtype).norm(dim=1)
    r_mean = (inside.to(boxes.dtype) @ rng) / n.clamp_min(1)
    step = float(range_m[1] - range_m[0]) if R > 1 else 1.0
    half = max(0, int(round(gate_m / step)))
    centre = torch.round((r_mean - float(range_m[0])) / step).long()
    bins = (centre[:, None] + torch.arange(-half, half + 1, device=boxes.device)[None]).clamp(0, R - 1)  # [N, G]
    floor = rd.flatten(1).median(dim=1).values  # [K]
    level = ((rd - floor[:, None, None]).clamp_min(0) / db_scale).to(boxes.dtype)  # [K, D, R]
    patch = level[:, :, bins].amax(dim=-1).permute(2, 0, 1).reshape(len(boxes), K * D)  # [N, K·D]
    return torch.where((n > 0)[:, None], patch, out)


def pooled_doppler_patch(patch: torch.Tensor, frames: int, doppler_bins: int) -> torch.Tensor:
    """[N, K·D] patches (`box_doppler_patch`, K = ``frames``) → [N, K·doppler_bins], each frame's Doppler
    profile max-pooled to ``doppler_bins``."""
    n = len(patch)
    pooled = F.adaptive_max_pool1d(patch.reshape(n * frames, 1, -1), doppler_bins)
    return pooled.reshape(n, frames * doppler_bins)


class RadarRoIFusion(nn.Module):
    """The RCF-style fusion block of one proposal: ``h + ReLU(W [h; MLP(r)])``.

    h: the box head's image representation [N, image_dim]; r: the radar feature [N, radar_in] (pooled radar
    pseudo-image and point statistics). The residual keeps the camera path intact at the start of training.
    """

    def __init__(self, image_dim: int, radar_in: int, hidden: int):
        super().__init__()
        self.radar = nn.Sequential(nn.Linear(radar_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.mix = nn.Linear(image_dim + hidden, image_dim)

    def forward(self, h: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
        return h + torch.relu(self.mix(torch.cat([h, self.radar(r)], dim=1)))


def load_matching(model: nn.Module, path: str | Path) -> int:
    """Copy every tensor of the torchvision state dict at ``path`` whose name (``features.*`` of an ImageNet
    MobileNetV3 file read as ``backbone.body.*``) and shape fit ``model``; returns how many were copied."""
    p = require_file(path, "student.weights (torchvision weights)", WEIGHTS_HOW)
    try:
        state = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many types for a corrupt file
        raise DataFormatError(f"{p}: not a readable weights file ({type(e).__name__}: {e})") from e
    if isinstance(state, dict) and isinstance(state.get("state_dict"), dict):
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise DataFormatError(f"{p}: holds a {type(state).__name__}, expected a torchvision state dict")
    own = model.state_dict()
    fits = {}
    for key, value in state.items():
        name = "backbone.body." + key[len("features.") :] if key.startswith("features.") else key
        if name in own and torch.is_tensor(value) and value.shape == own[name].shape:
            fits[name] = value
    if not fits:
        raise DataFormatError(f"{p}: no tensor fits the network (names and shapes), expected {WEIGHTS_HOW}")
    model.load_state_dict(fits, strict=False)
    return len(fits)


class FasterRCNNDetector(nn.Module):
    """Faster R-CNN, or the RCF-style fusion detector with ``radar=True`` (module docstring).

    num_classes: object classes (the simulator's: 1, person). size: a key of `models.yolox.SIZES`; depth /
    width override its multipliers (the CSPDarknet's; ``width`` also scales the FPN channels
    ``max(32, 256·width)`` (MobileNetV3's FPN: 256) and the box head ``max(64, 1024·width)``). backbone:
    ``cspdarknet`` or ``mobilenet_v3``. weights: a local torchvision state dict to start from (null: random).
    anchor_sizes: per level (strides 8, 16, 32, 64) the anchor sizes (px, √area; null: 2 × stride);
    aspect_ratios: height / width of the anchors (people are tall). rpn_pre_nms_top_n / rpn_post_nms_top_n:
    [training, testing] proposals kept per level before NMS / per image after it; rpn_batch_size,
    box_batch_size: anchors / proposals sampled per image for the losses. radar_proposals, radar_features:
    the two radar parts of the RCF-style detector (``radar=True``; at least one). radar_scale: (velocity m/s,
    range m, SNR dB) divisors of the point statistics (the SNR one also of the micro-Doppler patch).
    radar_doppler_frames: K radar frames of each proposal's micro-Doppler patch (0: none; with radar_features),
    doppler_gate_m: the range gate about the proposal's radar points (m). score_thresh, nms_iou, max_det: the
    detections' defaults (`detect` takes them per call). bn_momentum: of every BatchNorm of the backbone (PyTorch's 0.1;
    with YOLOX's 0.03 the running statistics lagged so far behind the weights of a detector trained from
    scratch that for the first ~150 steps eval-mode features gave no detection even on the training images).
    """

    task = "detection"

    def __init__(
        self,
        num_classes: int = 1,
        size: str = "cpu",
        depth: float | None = None,
        width: float | None = None,
        backbone: str = "cspdarknet",
        weights: str | None = None,
        radar: bool = False,
        radar_proposals: bool = True,
        radar_features: bool = True,
        radar_scale: tuple[float, float, float] = (5.0, 15.0, 40.0),
        radar_doppler_frames: int = 0,
        doppler_gate_m: float = 0.3,
        anchor_sizes: list[list[float]] | None = None,
        aspect_ratios: tuple[float, ...] = (1.0, 2.0, 3.0),
        rpn_pre_nms_top_n: tuple[int, int] = (1000, 500),
        rpn_post_nms_top_n: tuple[int, int] = (500, 250),
        rpn_batch_size: int = 256,
        box_batch_size: int = 128,
        score_thresh: float = 0.01,
        nms_iou: float = 0.5,
        max_det: int = 100,
        bn_momentum: float = 0.1,
    ):
        super().__init__()
        depth, width = size_multipliers(size, depth, width)
        if int(num_classes) < 1:
            raise ConfigError(f"student.num_classes is {num_classes}, expected >= 1")
        if backbone not in BACKBONES:
            raise ConfigError(f"student.backbone is {backbone!r}, expected one of {', '.join(BACKBONES)}")
        if not 0 < float(bn_momentum) <= 1:
            raise ConfigError(f"student.bn_momentum is {bn_momentum}, expected a number in (0, 1]")
        if radar and not (radar_proposals or radar_features):
            raise ConfigError("student.radar is true with radar_proposals and radar_features false, expected one")
        if len(radar_scale) != 3 or min(float(s) for s in radar_scale) <= 0:
            raise ConfigError(f"student.radar_scale is {list(radar_scale)}, expected 3 positive divisors")
        sizes = [list(s) for s in anchor_sizes] if anchor_sizes else [[2.0 * s] for s in STRIDES]
        if len(sizes) != len(STRIDES) or not all(sizes):
            raise ConfigError(
                f"student.anchor_sizes has {len(sizes)} levels, expected {len(STRIDES)} lists (strides {STRIDES})"
            )
        for name, pair in (("rpn_pre_nms_top_n", rpn_pre_nms_top_n), ("rpn_post_nms_top_n", rpn_post_nms_top_n)):
            if len(pair) != 2 or min(int(v) for v in pair) < 1:
                raise ConfigError(f"student.{name} is {list(pair)}, expected [training, testing] counts >= 1")
        if int(radar_doppler_frames) < 0 or (int(radar_doppler_frames) and not (radar and radar_features)):
            raise ConfigError(
                f"student.radar_doppler_frames is {radar_doppler_frames}, expected 0, or > 0 with radar and "
                "radar_features true"
            )
        if float(doppler_gate_m) <= 0:
            raise ConfigError(f"student.doppler_gate_m is {doppler_gate_m}, expected a range gate > 0 (m)")
        self.num_classes = int(num_classes)
        self.doppler_frames = int(radar_doppler_frames)
        self.doppler_gate_m = float(doppler_gate_m)
        self.radar = bool(radar)
        self.use_radar_proposals = self.radar and bool(radar_proposals)
        self.use_radar_features = self.radar and bool(radar_features)
        self.radar_scale = tuple(float(s) for s in radar_scale)
        self.backbone_name = backbone
        if backbone == "cspdarknet":
            self.backbone = CspFpn(depth, width, max(32, int(round(256 * width))))
        else:
            self.backbone = mobilenet_fpn()
            self.register_buffer("mean", torch.tensor(IMAGENET_MEAN)[:, None, None], persistent=False)
            self.register_buffer("std", torch.tensor(IMAGENET_STD)[:, None, None], persistent=False)
        for m in self.backbone.modules():
            if isinstance(m, nn.BatchNorm2d):
                m.momentum = float(bn_momentum)
        channels = self.backbone.out_channels
        anchors = AnchorGenerator(tuple(tuple(float(v) for v in s) for s in sizes), (tuple(aspect_ratios),) * 4)
        self.rpn = RegionProposalNetwork(
            anchors,
            RPNHead(channels, anchors.num_anchors_per_location()[0]),
            fg_iou_thresh=0.7,
            bg_iou_thresh=0.3,
            batch_size_per_image=int(rpn_batch_size),
            positive_fraction=0.5,
            pre_nms_top_n={"training": int(rpn_pre_nms_top_n[0]), "testing": int(rpn_pre_nms_top_n[1])},
            post_nms_top_n={"training": int(rpn_post_nms_top_n[0]), "testing": int(rpn_post_nms_top_n[1])},
            nms_thresh=0.7,
        )
        representation = max(64, int(round(1024 * width)))
        self.roi_heads = RoIHeads(
            box_roi_pool=torchvision.ops.MultiScaleRoIAlign(["0", "1", "2"], output_size=7, sampling_ratio=2),
            box_head=TwoMLPHead(channels * 7 * 7, representation),
            box_predictor=FastRCNNPredictor(representation, self.num_classes + 1),
            fg_iou_thresh=0.5,
            bg_iou_thresh=0.5,
            batch_size_per_image=int(box_batch_size),
            positive_fraction=0.25,
            bbox_reg_weights=None,
            score_thresh=float(score_thresh),
            nms_thresh=float(nms_iou),
            detections_per_img=int(max_det),
        )
        if self.use_radar_features:
            self.radar_pool = torchvision.ops.RoIAlign(7, spatial_scale=1.0, sampling_ratio=0)  # every pixel
            radar_in = 3 * 7 * 7 + len(POINT_STATS) + self.doppler_frames * DOPPLER_BINS
            self.fusion = RadarRoIFusion(representation, radar_in, max(32, representation // 2))
        if weights:
            load_matching(self, weights)

    @property
    def input_spec(self) -> InputSpec:
        shapes: dict[str, tuple[int, ...]] = {"image": (3, -1, -1)}
        if self.use_radar_proposals:
            shapes["radar_boxes"] = (-1, 4)
        if self.use_radar_features:
            shapes.update({"radar_image": (3, -1, -1), "radar_points": (-1, 5), "radar_pixels": (-1, 2)})
            shapes["radar_mask"] = (-1,)
        if self.doppler_frames:
            shapes.update({"radar_rd": (self.doppler_frames, -1, -1), "rd_range_m": (-1,)})
        return InputSpec(shapes)

    def _check(self, batch: dict[str, Any]) -> None:
        missing = [k for k in self.input_spec.shapes if k not in batch]
        if missing:
            raise ConfigError(f"{'rcf' if self.radar else 'faster_rcnn'}: batch lacks {', '.join(missing)}")
        image = batch["image"]
        if self.doppler_frames and batch["radar_rd"].shape[1] < self.doppler_frames:
            raise ConfigError(
                f"rcf: batch radar_rd has {batch['radar_rd'].shape[1]} frames, expected >= radar_doppler_frames "
                f"({self.doppler_frames})"
            )
        if self.use_radar_features and batch["radar_image"].shape != image.shape:
            raise ConfigError(
                f"rcf: batch radar_image is {list(batch['radar_image'].shape)}, expected {list(image.shape)} like image"
            )

    @staticmethod
    def _valid_boxes(boxes: torch.Tensor, height: int, width: int) -> torch.Tensor:
        """Boxes [k, 4] clipped to the image, those with less than 1 px of width or height left out."""
        b = boxes.reshape(-1, 4).float()
        b = torch.stack(
            [b[:, 0].clamp(0, width), b[:, 1].clamp(0, height), b[:, 2].clamp(0, width), b[:, 3].clamp(0, height)],
            dim=1,
        )
        return b[((b[:, 2] - b[:, 0]) >= 1) & ((b[:, 3] - b[:, 1]) >= 1)]

    def radar_roi_features(self, batch: dict[str, Any], proposals: list[torch.Tensor]) -> torch.Tensor:
        """float [sum N, 3·7·7 + 6 (+ K·32)]: per proposal the pooled radar pseudo-image, `box_point_stats`
        and, with ``radar_doppler_frames`` K, its pooled micro-Doppler patch (`box_doppler_patch`)."""
        radar = batch["radar_image"].float()
        pooled = self.radar_pool(radar, [p.float() for p in proposals]).flatten(1)
        stats = []
        for b, boxes in enumerate(proposals):
            mask = batch["radar_mask"][b].bool()
            points, pixels = batch["radar_points"][b][mask], batch["radar_pixels"][b][mask]
            parts = [box_point_stats(boxes.float(), points, pixels, self.radar_scale)]
            if self.doppler_frames:
                rd = batch["radar_rd"][b, -self.doppler_frames :].float()
                patch = box_doppler_patch(
                    boxes.float(), points, pixels, rd, batch["rd_range_m"], self.doppler_gate_m, self.radar_scale[2]
                )
                parts.append(pooled_doppler_patch(patch, self.doppler_frames, DOPPLER_BINS))
            stats.append(torch.cat(parts, dim=1))
        return torch.cat([pooled, torch.cat(stats)], dim=1).to(pooled.dtype)

    def _targets(self, batch: dict[str, Any]) -> list[dict[str, torch.Tensor]]:
        """torchvision's targets: boxes without the ignored ones, labels shifted past the background (0)."""
        out = []
        for t in batch["targets"]:
            boxes, labels = t["boxes"].reshape(-1, 4).float(), t["labels"].reshape(-1).long()
            ignore = t.get("ignore")
            if ignore is not None:
                keep = ~ignore.reshape(-1).bool()
                boxes, labels = boxes[keep], labels[keep]
            out.append({"boxes": boxes, "labels": labels + 1})
        return out

    def _run(self, batch: dict[str, Any], targets: list[dict[str, torch.Tensor]] | None) -> Any:
        self._check(batch)
        image = batch["image"]
        h, w = int(image.shape[-2]), int(image.shape[-1])
        sizes = [(h, w)] * len(image)
        x = (image - self.mean) / self.std if self.backbone_name == "mobilenet_v3" else image
        x = F.pad(x, (0, (-w) % 32, 0, (-h) % 32))
        features = self.backbone(x)
        proposals, rpn_losses = self.rpn(ImageList(x, sizes), features, targets)
        if self.use_radar_proposals:
            radar = [self._valid_boxes(r.to(p), h, w) for p, r in zip(proposals, batch["radar_boxes"], strict=True)]
            proposals = [torch.cat([p, r]) for p, r in zip(proposals, radar, strict=True)]
        heads = self.roi_heads
        if targets is not None:
            proposals, _, labels, regression_targets = heads.select_training_samples(proposals, targets)
        rep = heads.box_head(heads.box_roi_pool(features, proposals, sizes))
        if self.use_radar_features:
            rep = self.fusion(rep, self.radar_roi_features(batch, proposals).to(rep.dtype))
        class_logits, box_regression = heads.box_predictor(rep)
        if targets is not None:
            loss_cls, loss_box = fastrcnn_loss(class_logits, box_regression, labels, regression_targets)
            return {
                "rpn_obj": rpn_losses["loss_objectness"],
                "rpn_box": rpn_losses["loss_rpn_box_reg"],
                "cls": loss_cls,
                "box": loss_box,
            }
        boxes, scores, labels = heads.postprocess_detections(class_logits, box_regression, proposals, sizes)
        return [
            {"boxes": b.float(), "scores": s.float(), "labels": lab - 1}  # float32 also under mixed precision
            for b, s, lab in zip(boxes, scores, labels, strict=True)
        ]

    def losses(self, batch: dict[str, Any]) -> dict[str, torch.Tensor]:
        """Training losses (call in training mode): ``loss`` (their sum), ``rpn_obj``, ``rpn_box`` (the RPN's
        objectness and box regression), ``cls``, ``box`` (the box head's); reads ``batch["targets"]``."""
        if not self.training:
            raise RuntimeError("FasterRCNNDetector.losses needs training mode (torchvision's RPN and RoI heads)")
        parts = self._run(batch, self._targets(batch))
        return {"loss": sum(parts.values()), **parts}

    @torch.no_grad()
    def detect(
        self,
        batch: dict[str, Any],
        score_thresh: float | None = None,
        nms_iou: float | None = None,
        max_det: int | None = None,
    ) -> list[dict[str, torch.Tensor]]:
        """Per image ``boxes`` [n, 4] (x0, y0, x1, y1 px), ``scores`` [n], ``labels`` [n] int64 (radteach's 0..C−1),
        after the score threshold and per-class NMS (call in eval mode; None: the constructor's values)."""
        if self.training:
            raise RuntimeError("FasterRCNNDetector.detect needs eval mode (torchvision's RPN and RoI heads)")
        heads = self.roi_heads
        if score_thresh is not None:
            heads.score_thresh = float(score_thresh)
        if nms_iou is not None:
            heads.nms_thresh = float(nms_iou)
        if max_det is not None:
            heads.detections_per_img = int(max_det)
        return self._run(batch, None)

    def forward(self, batch: dict[str, Any]) -> Any:
        """`losses` in training mode, `detect` in eval mode."""
        return self.losses(batch) if self.training else self.detect(batch)
