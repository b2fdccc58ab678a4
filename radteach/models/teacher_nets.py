"""The synthetic teacher's small networks: a CenterNet-style person detector and a top-down pose net.

Both are plain `nn.Module`s built from plain keyword values (so `radteach.models.weights` can save
and rebuild them) and carry their own input normalisation: they take BGR images scaled to 0..1,
``float32 [B, 3, H, W]``. Training logic lives in `radteach.systems.detection` / `.pose`; the
wrappers that turn frames into `Detections` and keypoints live in `radteach.camera`.

`TinyCenterNet` (Zhou et al., "Objects as Points", 2019, with TTFNet's box regression) predicts at
stride 4 of its input a person centre heatmap (logits) and, per cell, the distances to the four
edges of the box; `decode_centernet` turns them into boxes. `TinyPoseNet` (SimpleBaseline-style,
Xiao et al. 2018, with a small U-Net decoder) maps a person crop to 17 COCO keypoint heatmaps at
stride 4 (or 2), as spatial log-probabilities; `decode_heatmaps` takes a sub-pixel arg-max of each.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from radteach.coco import COCO17_FLIP, NUM_KEYPOINTS

# Mean and spread of the simulator's renders (BGR, 0..1); only a fixed input scaling.
_MEAN = 0.45
_STD = 0.25


def _conv(cin: int, cout: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class _Encoder(nn.Module):
    """Plain 3×3 conv stages; returns the features at strides 2, 4, 8, 16."""

    def __init__(self, widths: tuple[int, int, int, int], first_stride: int = 2):
        super().__init__()
        w1, w2, w3, w4 = widths
        self.s2 = nn.Sequential(_conv(3, w1, first_stride), _conv(w1, w1))
        self.s4 = nn.Sequential(_conv(w1, w2, 2), _conv(w2, w2))
        self.s8 = nn.Sequential(_conv(w2, w3, 2), _conv(w3, w3))
        self.s16 = nn.Sequential(_conv(w3, w4, 2), _conv(w4, w4), _conv(w4, w4, dilation=2))

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        f2 = self.s2(x)
        f4 = self.s4(f2)
        f8 = self.s8(f4)
        f16 = self.s16(f8)
        return [f2, f4, f8, f16]


class _UpMerge(nn.Module):
    """Upsample the coarse map ×2, add a 1×1 projection of the finer one, refine with a 3×3 conv."""

    def __init__(self, c_coarse: int, c_fine: int, cout: int):
        super().__init__()
        self.reduce = nn.Conv2d(c_coarse, cout, 1)
        self.lateral = nn.Conv2d(c_fine, cout, 1)
        self.refine = _conv(cout, cout)

    def forward(self, coarse: torch.Tensor, fine: torch.Tensor) -> torch.Tensor:
        up = F.interpolate(self.reduce(coarse), size=fine.shape[-2:], mode="nearest")
        return self.refine(up + self.lateral(fine))


class TinyCenterNet(nn.Module):
    """Person detector: a centre heatmap and per-cell box edges at stride 4 of its input.

    The centre heatmap is CenterNet's; the box is regressed as TTFNet does (Liu et al., "Training-Time-
    Friendly Network for Real-Time Object Detection", 2020): every cell near a person's centre
    predicts its distances to the four box edges, so many cells per person train the box, which
    converges far faster than CenterNet's single size sample.
    width: channels of the first stage (the later ones are 2×, 4×, 6×). head_width: of the decoder.
    input_scale: the factor by which the wrapper resizes a frame before the network (0.5: a
        320×240 frame enters as 160×120); kept here so the weights file carries it.
    forward(x ``[B, 3, H, W]`` BGR 0..1, H and W multiples of 16) →
    ``{"heatmap": [B, 1, H/4, W/4] logits, "ltrb": [B, 4, H/4, W/4]}``, the distances (input px)
    from each cell's centre ``((i + 0.5) · 4, (j + 0.5) · 4)`` to the left, top, right, bottom edges.
    """

    stride = 4

    def __init__(self, width: int = 16, head_width: int = 32, input_scale: float = 0.5):
        super().__init__()
        self.width = int(width)
        self.input_scale = float(input_scale)
        w = self.width
        widths = (w, 2 * w, 4 * w, 6 * w)
        self.encoder = _Encoder(widths)
        self.up8 = _UpMerge(widths[3], widths[2], head_width)
        self.up4 = _UpMerge(head_width, widths[1], head_width)
        self.head = _conv(head_width, head_width)
        self.heatmap = nn.Conv2d(head_width, 1, 1)
        self.ltrb = nn.Conv2d(head_width, 4, 1)
        # Focal-loss prior: start with every cell at p = 0.1 (CenterNet's bias −2.19); edges 16 px away.
        nn.init.constant_(self.heatmap.bias, -2.19)
        nn.init.constant_(self.ltrb.bias, 1.4)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        f2, f4, f8, f16 = self.encoder((x - _MEAN) / _STD)
        y = self.head(self.up4(self.up8(f16, f8), f4))
        return {"heatmap": self.heatmap(y), "ltrb": torch.exp(self.ltrb(y).clamp(max=6.0)) * self.stride}


def cell_boxes(ltrb: torch.Tensor, stride: int = 4) -> torch.Tensor:
    """``ltrb [B, 4, h, w]`` → boxes ``[B, 4, h, w]`` (x0, y0, x1, y1 in input px) around each cell's centre."""
    _, _, h, w = ltrb.shape
    cy = (torch.arange(h, dtype=ltrb.dtype, device=ltrb.device)[:, None] + 0.5) * stride
    cx = (torch.arange(w, dtype=ltrb.dtype, device=ltrb.device)[None, :] + 0.5) * stride
    return torch.stack([cx - ltrb[:, 0], cy - ltrb[:, 1], cx + ltrb[:, 2], cy + ltrb[:, 3]], dim=1)


def detector_input_size(height: int, width: int, scale: float, multiple: int = 16) -> tuple[int, int]:
    """(rows, cols) of `TinyCenterNet`'s input for a frame: scaled by ``scale``, padded up to a multiple of 16.

    The scaled frame fills the top-left corner; the rest is zero padding.
    """
    h = int(round(height * scale))
    w = int(round(width * scale))
    return -(-h // multiple) * multiple, -(-w // multiple) * multiple


def decode_centernet(
    out: dict[str, torch.Tensor], max_people: int = 20, score_threshold: float = 0.1, stride: int = 4
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Per image ``(boxes [n, 4] x0 y0 x1 y1 in input pixels, scores [n])`` from the network's output.

    A cell is a candidate when it is the maximum of its 3×3 neighbourhood (CenterNet's max-pool NMS);
    the ``max_people`` best candidates above ``score_threshold`` become boxes, best first.
    """
    heat = torch.sigmoid(out["heatmap"])
    peaks = heat * (F.max_pool2d(heat, 3, stride=1, padding=1) == heat)
    b, _, h, w = heat.shape
    k = min(max_people, h * w)
    scores, index = peaks.view(b, -1).topk(k, dim=1)
    boxes = cell_boxes(out["ltrb"], stride).view(b, 4, -1)
    results = []
    for i in range(b):
        keep = scores[i] >= score_threshold
        results.append((boxes[i][:, index[i][keep]].T, scores[i][keep]))
    return results


class TinyPoseNet(nn.Module):
    """Top-down pose network: a person crop → 17 COCO keypoint heatmaps at stride 2 or 4.

    input_height / input_width: the crop size in pixels (multiples of 16); the wrapper pads each box
    to this aspect ratio. width: channels of the first stage (then 2×, 4×, 6×). decoder_width: of
    the upsampling path. output_stride: 2 or 4 (SimpleBaseline's; cheaper, with the sub-pixel
    decoding as precise for these crops).
    forward(x ``[B, 3, input_height, input_width]`` BGR 0..1) → ``[B, 17, H/s, W/s]`` logits of one
    spatial softmax per keypoint (trained towards a normalised Gaussian at the keypoint: a
    classification over cells, which converges far faster than regressing heatmaps with MSE).
    Cell j is centred on crop pixel ``s · j + (s − 1) / 2``.
    """

    def __init__(
        self,
        width: int = 24,
        input_height: int = 96,
        input_width: int = 64,
        decoder_width: int = 48,
        output_stride: int = 4,
    ):
        super().__init__()
        if input_height % 16 or input_width % 16:
            raise ValueError(f"TinyPoseNet: input {input_height}×{input_width}, expected multiples of 16")
        if output_stride not in (2, 4):
            raise ValueError(f"TinyPoseNet: output_stride {output_stride}, expected 2 or 4")
        self.input_height = int(input_height)
        self.input_width = int(input_width)
        self.stride = int(output_stride)
        w = int(width)
        widths = (w, 2 * w, 4 * w, 6 * w)
        self.encoder = _Encoder(widths)
        self.up8 = _UpMerge(widths[3], widths[2], decoder_width)
        self.up4 = _UpMerge(decoder_width, widths[1], decoder_width)
        self.up2 = _UpMerge(decoder_width, widths[0], decoder_width) if self.stride == 2 else None
        self.head = nn.Conv2d(decoder_width, NUM_KEYPOINTS, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f2, f4, f8, f16 = self.encoder((x - _MEAN) / _STD)
        y = self.up4(self.up8(f16, f8), f4)
        if self.up2 is not None:
            y = self.up2(y, f2)
        return self.head(y)

    def forward_flip(self, x: torch.Tensor) -> torch.Tensor:
        """Logits averaged with those of the mirrored crop (flip test; left and right swapped back)."""
        flipped = self(torch.flip(x, dims=[3]))
        flipped = torch.flip(flipped, dims=[3])[:, list(COCO17_FLIP)]
        return 0.5 * (self(x) + flipped)


def decode_heatmaps(logits: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Sub-pixel peak of each keypoint's spatial log-probabilities (`TinyPoseNet`'s output).

    Returns ``(uv [..., K, 2] in heatmap cells (x, y), score [..., K])``. The arg-max cell is refined
    per axis by the vertex of the parabola through it and its two neighbours (shift clipped to
    ±0.5 cell), which is exact for a Gaussian (a parabola in the log domain); cells are addressed by
    their centres (cell i is at i). score: the softmax mass in the 3×3 cells around the peak (0..1),
    high when the network is sure of the place.
    """
    *lead, h, w = logits.shape
    flat = logits.reshape(-1, h, w).float()
    _, index = flat.view(len(flat), -1).max(dim=1)
    y = torch.div(index, w, rounding_mode="floor")
    x = index % w
    n = torch.arange(len(flat))

    def shift(center: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor) -> torch.Tensor:
        denom = lo - 2 * center + hi
        d = torch.where(denom < -1e-6, 0.5 * (lo - hi) / denom.clamp(max=-1e-6), torch.zeros_like(center))
        return d.clamp(-0.5, 0.5)

    xl, xr = (x - 1).clamp(min=0), (x + 1).clamp(max=w - 1)
    yu, yd = (y - 1).clamp(min=0), (y + 1).clamp(max=h - 1)
    c = flat[n, y, x]
    dx = shift(c, flat[n, y, xl], flat[n, y, xr]) * ((x > 0) & (x < w - 1))
    dy = shift(c, flat[n, yu, x], flat[n, yd, x]) * ((y > 0) & (y < h - 1))
    uv = torch.stack([x.float() + dx, y.float() + dy], dim=1)
    prob = torch.softmax(flat.view(len(flat), -1), dim=1).view(-1, 1, h, w)
    mass = F.avg_pool2d(prob, 3, stride=1, padding=1, count_include_pad=True) * 9
    score = mass[n, 0, y, x].clamp(0, 1)
    return uv.reshape(*lead, 2), score.reshape(*lead)
