"""YOLOX (Ge et al. 2021) and RV-YOLOX's camera–radar fusion (plain nn.Modules, no training logic).

`YOLOX`: a CSPDarknet backbone (Focus stem, CSP stages, SPP) → PAFPN neck → anchor-free decoupled
head at strides 8, 16, 32 (per level: a 1×1 stem, then two 3×3 convs to the class logits and two to
the box offsets and objectness). With ``radar=True`` it is RV-YOLOX: a second CSPDarknet reads the
radar pseudo-image (`radteach.data.radar_image`), and at each of the three backbone outputs

    F_fusion = F_image · W1 τ(W0 σ(F_radar))       (σ sigmoid, τ ReLU, W0 / W1 1×1 convs)

a one-channel spatial attention map computed from the radar features re-weights every image channel
(`RadarAttentionFusion`) before the neck. ``radar=False`` is the same network without the radar
branch: the camera-only baseline. ``radar_input="learned"`` replaces the fixed pseudo-image channels by
RV-YOLOX's learned ones: a small point transformer (`PointFeatureNet`) gives each radar point 3 features
in (0, 1), drawn differentiably as disks at the point's pixel (`rasterize_points`).

Sizes: ``depth`` and ``width`` multiply YOLOX's base depth (3 CSP blocks) and width (64 channels);
`SIZES` lists YOLOX's own (nano 0.33/0.25, tiny 0.33/0.375, s 0.33/0.50, m 0.67/0.75, l 1.0/1.0,
x 1.33/1.25) and ``cpu`` (0.33/0.125) for training on two CPU cores.

`forward(batch)` takes ``image`` float [B, 3, H, W] (RGB in [0, 1]) and, with radar, ``radar_image``
[B, 3, H, W]; H and W need not be multiples of 32 (the inputs are zero-padded at the bottom and right,
which leaves pixel coordinates unchanged). It returns the raw predictions of every anchor point
(`YoloxOutput` as a dict); `detect` decodes them into boxes, scores and labels after NMS.
"""

from __future__ import annotations

import math
from typing import Any

import torch
import torchvision
from torch import nn
from torch.nn import functional as F

from radteach.errors import ConfigError
from radteach.models.base import InputSpec

SIZES: dict[str, tuple[float, float]] = {
    "cpu": (0.33, 0.125),
    "nano": (0.33, 0.25),
    "tiny": (0.33, 0.375),
    "s": (0.33, 0.50),
    "m": (0.67, 0.75),
    "l": (1.0, 1.0),
    "x": (1.33, 1.25),
}
"""(depth, width) multipliers of YOLOX's sizes (the official exps), plus ``cpu``."""


def size_multipliers(size: str, depth: float | None, width: float | None) -> tuple[float, float]:
    """(depth, width) of YOLOX's ``size`` (`SIZES`), each replaced by ``depth`` / ``width`` when given;
    ConfigError naming ``student.<field>`` for an unknown size or a multiplier outside (0, 4]."""
    if size not in SIZES:
        raise ConfigError(f"student.size is {size!r}, expected one of {', '.join(SIZES)}")
    d0, w0 = SIZES[size]
    depth, width = float(depth if depth is not None else d0), float(width if width is not None else w0)
    for name, v in (("depth", depth), ("width", width)):
        if not 0 < v <= 4:
            raise ConfigError(f"student.{name} is {v}, expected a multiplier in (0, 4]")
    return depth, width


STRIDES = (8, 16, 32)
RADAR_INPUTS = ("image", "learned")
MAX_LOG_WH = math.log(4096.0 / 8.0)  # box size predictions are clamped below this before exp()


class ConvBnAct(nn.Module):
    """Conv → BatchNorm → SiLU (YOLOX's BaseConv)."""

    def __init__(self, c_in: int, c_out: int, k: int = 1, s: int = 1):
        super().__init__()
        self.conv = nn.Conv2d(c_in, c_out, k, s, (k - 1) // 2, bias=False)
        self.bn = nn.BatchNorm2d(c_out, eps=1e-3, momentum=0.03)
        self.act = nn.SiLU(inplace=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(self.bn(self.conv(x)))


class Bottleneck(nn.Module):
    def __init__(self, c_in: int, c_out: int, shortcut: bool = True):
        super().__init__()
        self.conv1 = ConvBnAct(c_in, c_out, 1)
        self.conv2 = ConvBnAct(c_out, c_out, 3)
        self.shortcut = shortcut and c_in == c_out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.conv2(self.conv1(x))
        return x + y if self.shortcut else y


class CSPLayer(nn.Module):
    """Cross-stage partial layer: half the channels through ``n`` bottlenecks, half straight across."""

    def __init__(self, c_in: int, c_out: int, n: int = 1, shortcut: bool = True):
        super().__init__()
        hidden = max(1, c_out // 2)
        self.conv1 = ConvBnAct(c_in, hidden, 1)
        self.conv2 = ConvBnAct(c_in, hidden, 1)
        self.blocks = nn.Sequential(*(Bottleneck(hidden, hidden, shortcut) for _ in range(n)))
        self.conv3 = ConvBnAct(2 * hidden, c_out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv3(torch.cat([self.blocks(self.conv1(x)), self.conv2(x)], dim=1))


class Focus(nn.Module):
    """Space-to-depth (2×2 pixels → 4× channels) then a conv: the stem, at stride 2."""

    def __init__(self, c_in: int, c_out: int, k: int = 3):
        super().__init__()
        self.conv = ConvBnAct(4 * c_in, c_out, k)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(torch.cat([x[..., ::2, ::2], x[..., 1::2, ::2], x[..., ::2, 1::2], x[..., 1::2, 1::2]], dim=1))


class SPP(nn.Module):
    """Spatial pyramid pooling (max pools of 5, 9, 13) between two 1×1 convs."""

    def __init__(self, c_in: int, c_out: int, kernels: tuple[int, ...] = (5, 9, 13)):
        super().__init__()
        hidden = c_in // 2
        self.conv1 = ConvBnAct(c_in, hidden, 1)
        self.pools = nn.ModuleList(nn.MaxPool2d(k, 1, k // 2) for k in kernels)
        self.conv2 = ConvBnAct(hidden * (len(kernels) + 1), c_out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.conv1(x)
        return self.conv2(torch.cat([x, *(p(x) for p in self.pools)], dim=1))


def _channels(width: float) -> tuple[int, int, int]:
    base = max(4, int(round(64 * width)))
    return 4 * base, 8 * base, 16 * base


class CSPDarknet(nn.Module):
    """YOLOX's backbone; returns the stage outputs at strides 8, 16, 32 (``channels`` of them)."""

    def __init__(self, c_in: int = 3, depth: float = 0.33, width: float = 0.5):
        super().__init__()
        base = max(4, int(round(64 * width)))
        n = max(round(3 * depth), 1)
        self.channels = _channels(width)
        self.stem = Focus(c_in, base, 3)
        self.dark2 = nn.Sequential(ConvBnAct(base, 2 * base, 3, 2), CSPLayer(2 * base, 2 * base, n))
        self.dark3 = nn.Sequential(ConvBnAct(2 * base, 4 * base, 3, 2), CSPLayer(4 * base, 4 * base, 3 * n))
        self.dark4 = nn.Sequential(ConvBnAct(4 * base, 8 * base, 3, 2), CSPLayer(8 * base, 8 * base, 3 * n))
        self.dark5 = nn.Sequential(
            ConvBnAct(8 * base, 16 * base, 3, 2),
            SPP(16 * base, 16 * base),
            CSPLayer(16 * base, 16 * base, n, shortcut=False),
        )

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        c3 = self.dark3(self.dark2(self.stem(x)))
        c4 = self.dark4(c3)
        return c3, c4, self.dark5(c4)


class PAFPN(nn.Module):
    """YOLOX's path-aggregation neck: top-down then bottom-up CSP fusion of the three stages."""

    def __init__(self, channels: tuple[int, int, int], depth: float):
        super().__init__()
        c3, c4, c5 = channels
        n = max(round(3 * depth), 1)
        self.lateral5 = ConvBnAct(c5, c4, 1)
        self.td4 = CSPLayer(2 * c4, c4, n, shortcut=False)
        self.reduce4 = ConvBnAct(c4, c3, 1)
        self.td3 = CSPLayer(2 * c3, c3, n, shortcut=False)
        self.down3 = ConvBnAct(c3, c3, 3, 2)
        self.bu4 = CSPLayer(2 * c3, c4, n, shortcut=False)
        self.down4 = ConvBnAct(c4, c4, 3, 2)
        self.bu5 = CSPLayer(2 * c4, c5, n, shortcut=False)

    def forward(self, feats: tuple[torch.Tensor, ...]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        x3, x4, x5 = feats
        p5 = self.lateral5(x5)
        f4 = self.td4(torch.cat([F.interpolate(p5, size=x4.shape[-2:], mode="nearest"), x4], 1))
        p4 = self.reduce4(f4)
        out3 = self.td3(torch.cat([F.interpolate(p4, size=x3.shape[-2:], mode="nearest"), x3], 1))
        out4 = self.bu4(torch.cat([self.down3(out3), p4], 1))
        out5 = self.bu5(torch.cat([self.down4(out4), p5], 1))
        return out3, out4, out5


class DecoupledHead(nn.Module):
    """Per level: 1×1 stem; class branch (2 × 3×3 conv → C logits); box branch (2 × 3×3 conv → 4 box
    offsets and 1 objectness logit). Class and objectness biases start at the prior 0.01 (YOLOX)."""

    def __init__(self, num_classes: int, channels: tuple[int, ...], width: float, prior: float = 0.01):
        super().__init__()
        hidden = max(8, int(round(256 * width)))
        self.stems = nn.ModuleList(ConvBnAct(c, hidden, 1) for c in channels)
        self.cls_convs = nn.ModuleList(
            nn.Sequential(ConvBnAct(hidden, hidden, 3), ConvBnAct(hidden, hidden, 3)) for _ in channels
        )
        self.reg_convs = nn.ModuleList(
            nn.Sequential(ConvBnAct(hidden, hidden, 3), ConvBnAct(hidden, hidden, 3)) for _ in channels
        )
        self.cls_preds = nn.ModuleList(nn.Conv2d(hidden, num_classes, 1) for _ in channels)
        self.reg_preds = nn.ModuleList(nn.Conv2d(hidden, 4, 1) for _ in channels)
        self.obj_preds = nn.ModuleList(nn.Conv2d(hidden, 1, 1) for _ in channels)
        bias = -math.log((1 - prior) / prior)
        for conv in (*self.cls_preds, *self.obj_preds):
            nn.init.constant_(conv.bias, bias)

    def forward(self, feats: tuple[torch.Tensor, ...]) -> list[torch.Tensor]:
        """Per level ``[B, 4 + 1 + C, h, w]``: box offsets, objectness logit, class logits."""
        outs = []
        for k, x in enumerate(feats):
            x = self.stems[k](x)
            reg = self.reg_convs[k](x)
            outs.append(
                torch.cat([self.reg_preds[k](reg), self.obj_preds[k](reg), self.cls_preds[k](self.cls_convs[k](x))], 1)
            )
        return outs


class RadarAttentionFusion(nn.Module):
    """RV-YOLOX's fusion block: ``F_image · W1 τ(W0 σ(F_radar))``, a one-channel spatial attention map.

    W0 is one conv per entry of ``kernels``, run in parallel on σ(F_radar) and concatenated (RV-YOLOX's
    "three parallel convolution layers of 1×1, 3×3 and 5×5 for multi-scale fusion" with ``(1, 3, 5)``; the
    default ``(1,)`` is the plain 1×1 W0); each gives ``hidden`` channels. W1's bias starts at 1 and its weights
    small, so the fused network starts close to the camera-only one.
    """

    def __init__(self, radar_channels: int, hidden: int | None = None, kernels: tuple[int, ...] = (1,)):
        super().__init__()
        kernels = tuple(int(k) for k in kernels)
        if not kernels or any(k < 1 or k % 2 == 0 for k in kernels):
            raise ConfigError(f"student.fusion_kernels is {list(kernels)}, expected odd kernel sizes >= 1")
        hidden = hidden or max(4, radar_channels // 2)
        self.w0 = nn.ModuleList(nn.Conv2d(radar_channels, hidden, k, padding=k // 2) for k in kernels)
        self.w1 = nn.Conv2d(hidden * len(kernels), 1, 1)
        with torch.no_grad():
            self.w1.weight.mul_(0.1)
            self.w1.bias.fill_(1.0)

    def _load_from_state_dict(self, state_dict: dict, prefix: str, *args: Any, **kwargs: Any) -> None:
        """Checkpoints from before ``kernels`` (one 1×1 W0 as ``w0.weight``) load as ``kernels=(1,)``."""
        for name in ("weight", "bias"):
            if f"{prefix}w0.{name}" in state_dict:
                state_dict[f"{prefix}w0.0.{name}"] = state_dict.pop(f"{prefix}w0.{name}")
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def attention(self, radar: torch.Tensor) -> torch.Tensor:
        """``[B, 1, h, w]`` attention from radar features ``[B, C_r, h, w]``."""
        gate = torch.sigmoid(radar)
        return self.w1(torch.relu(torch.cat([conv(gate) for conv in self.w0], dim=1)))

    def forward(self, image: torch.Tensor, radar: torch.Tensor) -> torch.Tensor:
        return image * self.attention(radar)


class PointFeatureNet(nn.Module):
    """RV-YOLOX's point encoder, small: each point's (x, y, z, velocity, snr_db), divided by ``scale``, through
    an MLP, one transformer encoder layer over the frame's points (padding masked), and a linear layer
    to 3 features squashed into (0, 1) by a sigmoid. Padded points give 0."""

    def __init__(self, dim: int = 32, heads: int = 4, layers: int = 1, scale: tuple[float, ...] = (5, 10, 2, 5, 40)):
        super().__init__()
        self.register_buffer("scale", torch.tensor([float(v) for v in scale]))
        self.embed = nn.Sequential(nn.Linear(len(scale), dim), nn.ReLU(), nn.Linear(dim, dim))
        layer = nn.TransformerEncoderLayer(dim, heads, 2 * dim, dropout=0.0, batch_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.out = nn.Linear(dim, 3)

    def forward(self, points: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """points float [B, P, 5], mask bool [B, P] → features [B, P, 3] in (0, 1), 0 where padded."""
        if points.shape[1] == 0:
            return points.new_zeros(*points.shape[:2], 3)
        attend = mask.clone()
        attend[:, 0] |= ~mask.any(dim=1)  # a frame without points attends to its first (padded) slot
        x = self.encoder(self.embed(points / self.scale), src_key_padding_mask=~attend)
        return torch.sigmoid(self.out(x)) * mask[..., None]


def disk_offsets(radius: int, device: Any = None) -> torch.Tensor:
    """int64 [K, 2] (dx, dy) of the pixels within ``radius`` of a centre (dx² + dy² ≤ r²)."""
    r = int(radius)
    d = torch.arange(-r, r + 1, device=device)
    dy, dx = torch.meshgrid(d, d, indexing="ij")
    keep = dx**2 + dy**2 <= r * r
    return torch.stack([dx[keep], dy[keep]], dim=1)


def rasterize_points(
    features: torch.Tensor, pixels: torch.Tensor, mask: torch.Tensor, size: tuple[int, int], radius: int
) -> torch.Tensor:
    """Draw per-point features [B, P, C] (≥ 0) as filled disks at ``pixels`` [B, P, 2] (col, row) into a
    [B, C, H, W] image (``size`` = (H, W)); overlapping disks keep the channel-wise maximum (differentiable
    towards the point that wins). Masked points and pixels outside the image are skipped."""
    B, P, C = features.shape
    H, W = size
    out = features.new_zeros(B * H * W, C)
    if P:
        off = disk_offsets(radius, features.device)  # [K, 2]
        col = pixels[..., 0, None] + off[:, 0]  # [B, P, K]
        row = pixels[..., 1, None] + off[:, 1]
        valid = mask[..., None] & (col >= 0) & (col < W) & (row >= 0) & (row < H)
        b = torch.arange(B, device=features.device)[:, None, None]
        idx = (b * H * W + row.clamp(0, H - 1) * W + col.clamp(0, W - 1))[valid]  # [N]
        vals = features[:, :, None, :].expand(B, P, off.shape[0], C)[valid]  # [N, C]
        out = out.scatter_reduce(0, idx[:, None].expand(-1, C), vals, reduce="amax", include_self=True)
    return out.view(B, H, W, C).permute(0, 3, 1, 2)


def anchor_points(sizes: list[tuple[int, int]], strides: tuple[int, ...], device: Any) -> tuple[torch.Tensor, ...]:
    """Cell centres float [A, 2] (x, y px) and their strides float [A] of feature maps ``sizes`` (h, w)."""
    centres, stride_list = [], []
    for (h, w), s in zip(sizes, strides, strict=True):
        ys, xs = torch.meshgrid(torch.arange(h, device=device), torch.arange(w, device=device), indexing="ij")
        centres.append((torch.stack([xs, ys], -1).reshape(-1, 2).float() + 0.5) * s)
        stride_list.append(torch.full((h * w,), float(s), device=device))
    return torch.cat(centres), torch.cat(stride_list)


class YOLOX(nn.Module):
    """YOLOX, or RV-YOLOX with ``radar=True`` (see the module docstring).

    num_classes: object classes (the simulator's: 1, person). size: a key of `SIZES`; depth / width
    override its multipliers. radar_width: the radar backbone's width multiplier (default: ``width``).
    fusion_hidden: W0's output channels per kernel (default: half the radar stage's channels).
    fusion_kernels: W0's parallel conv kernel sizes (`RadarAttentionFusion`; RV-YOLOX's are 1, 3, 5).
    radar_input: ``image`` (the fixed depth / velocity / SNR pseudo-image of the batch, ``radar_image``) or
    ``learned`` (RV-YOLOX's: `PointFeatureNet` gives each drawn point 3 features, drawn as disks of
    ``radar_radius_px`` at its pixel, trained with the detector; reads ``radar_points``, ``radar_pixels``,
    ``radar_mask``).
    """

    task = "detection"

    def __init__(
        self,
        num_classes: int = 1,
        size: str = "cpu",
        depth: float | None = None,
        width: float | None = None,
        radar: bool = False,
        radar_width: float | None = None,
        fusion_hidden: int | None = None,
        fusion_kernels: tuple[int, ...] | list[int] = (1,),
        radar_input: str = "image",
        radar_radius_px: int = 4,
    ):
        super().__init__()
        depth, width = size_multipliers(size, depth, width)
        if int(num_classes) < 1:
            raise ConfigError(f"student.num_classes is {num_classes}, expected >= 1")
        if radar_width is not None and not 0 < float(radar_width) <= 4:
            raise ConfigError(f"student.radar_width is {radar_width}, expected a multiplier in (0, 4]")
        if radar_input not in RADAR_INPUTS:
            raise ConfigError(f"student.radar_input is {radar_input!r}, expected one of {', '.join(RADAR_INPUTS)}")
        self.num_classes = int(num_classes)
        self.radar = bool(radar)
        self.radar_input = radar_input
        self.radar_radius_px = int(radar_radius_px)
        self.strides = STRIDES
        self.backbone = CSPDarknet(3, depth, width)
        channels = self.backbone.channels
        if self.radar:
            if radar_input == "learned":
                self.point_net = PointFeatureNet()
            self.radar_backbone = CSPDarknet(3, depth, float(radar_width or width))
            self.fusion = nn.ModuleList(
                RadarAttentionFusion(c, fusion_hidden, tuple(fusion_kernels)) for c in self.radar_backbone.channels
            )
        self.neck = PAFPN(channels, depth)
        self.head = DecoupledHead(self.num_classes, channels, width)

    @property
    def input_spec(self) -> InputSpec:
        shapes = {"image": (3, -1, -1)}
        if self.radar and self.radar_input == "learned":
            shapes.update({"radar_points": (-1, 5), "radar_pixels": (-1, 2), "radar_mask": (-1,)})
        elif self.radar:
            shapes["radar_image"] = (3, -1, -1)
        return InputSpec(shapes)

    def radar_image(self, batch: dict[str, Any]) -> torch.Tensor | None:
        """The radar branch's input [B, 3, H, W]: the batch's pseudo-image, or the learned one."""
        if not self.radar:
            return None
        image = batch["image"]
        if self.radar_input == "learned":
            missing = [k for k in ("radar_points", "radar_pixels", "radar_mask") if k not in batch]
            if missing:
                raise ConfigError(f"rv_yolox (learned radar features): batch lacks {', '.join(missing)}")
            feats = self.point_net(batch["radar_points"].float(), batch["radar_mask"])
            return rasterize_points(
                feats, batch["radar_pixels"], batch["radar_mask"], tuple(image.shape[-2:]), self.radar_radius_px
            ).to(image.dtype)
        radar = batch.get("radar_image")
        if radar is None or radar.shape != image.shape:
            found = None if radar is None else list(radar.shape)
            raise ConfigError(f"rv_yolox: batch radar_image is {found}, expected {list(image.shape)} like image")
        return radar

    @staticmethod
    def _pad(x: torch.Tensor, multiple: int = 32) -> torch.Tensor:
        h, w = x.shape[-2:]
        return F.pad(x, (0, (-w) % multiple, 0, (-h) % multiple))

    def forward(self, batch: dict[str, Any]) -> dict[str, torch.Tensor]:
        """Raw predictions of every anchor point, in one dict:

        boxes: float [B, A, 4] x0, y0, x1, y1 (px of the input image); obj: [B, A] objectness logits;
        cls: [B, A, C] class logits; centres: [A, 2] anchor centres (px); strides: [A] (px).
        """
        image = batch["image"]
        radar = self.radar_image(batch)
        feats = self.backbone(self._pad(image))
        if radar is not None:
            rfeats = self.radar_backbone(self._pad(radar))
            feats = tuple(f(x, r) for f, x, r in zip(self.fusion, feats, rfeats, strict=True))
        levels = self.head(self.neck(feats))
        centres, strides = anchor_points([tuple(p.shape[-2:]) for p in levels], self.strides, image.device)
        pred = torch.cat([p.flatten(2) for p in levels], dim=2).transpose(1, 2)  # [B, A, 5 + C]
        s = strides[None, :, None]
        xy = centres[None] + pred[..., :2] * s
        wh = torch.exp(pred[..., 2:4].clamp(max=MAX_LOG_WH)) * s
        return {
            "boxes": torch.cat([xy - wh / 2, xy + wh / 2], dim=-1),
            "obj": pred[..., 4],
            "cls": pred[..., 5:],
            "centres": centres,
            "strides": strides,
        }


def detect(
    out: dict[str, torch.Tensor],
    image_size: tuple[int, int],
    score_thresh: float = 0.01,
    nms_iou: float = 0.65,
    max_det: int = 100,
) -> list[dict[str, torch.Tensor]]:
    """Per image: ``boxes`` [n, 4] (x0, y0, x1, y1 px, clipped to ``image_size`` (width, height)),
    ``scores`` [n] (objectness × class probability), ``labels`` [n] int64, after per-class NMS."""
    width, height = image_size
    scores_all = torch.sigmoid(out["obj"])[..., None] * torch.sigmoid(out["cls"])  # [B, A, C]
    results = []
    for boxes, scores in zip(out["boxes"].detach(), scores_all.detach(), strict=True):
        score, label = scores.max(dim=1)
        keep = score > score_thresh
        b = boxes[keep].clone()
        b[:, 0::2] = b[:, 0::2].clamp(0, width)
        b[:, 1::2] = b[:, 1::2].clamp(0, height)
        s, lab = score[keep], label[keep]
        valid = (b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])
        b, s, lab = b[valid], s[valid], lab[valid]
        idx = torchvision.ops.batched_nms(b, s, lab, nms_iou)[:max_det]
        results.append({"boxes": b[idx], "scores": s[idx], "labels": lab[idx]})
    return results
