"""The camera teacher's activity networks: plain `nn.Module`s on windows of one person's track.

Both follow the student contract (``forward(batch) -> logits [B, classes]`` and a declared
`InputSpec`), take plain keyword values (so `radteach.models.weights` can rebuild them), and read
inputs made by `radteach.camera.activity` (its docstring defines every channel):

- `SkeletonImageCnn`: the seed paper's CNN on skeleton images (the pose drawn as an image), here a
  stack ``image [B, C, S, S]`` with time in the channels, beside a small 1D convolution over the
  window's box and floor motion ``motion [B, T, M]``; the two are pooled and joined by an MLP.
- `KeypointTemporalNet`: the keypoint sequence ``pose_seq [B, T, F]`` (normalised keypoints, scores,
  motion) through a residual dilated 1D CNN (``kind="cnn"``) or a bidirectional GRU (``kind="gru"``).

The label is the activity at the window's centre sample, so both heads see the centre sample's
features beside the window's mean and max: at a change of activity the centre decides.
"""

from __future__ import annotations

import torch
from torch import nn

from radteach.errors import ConfigError
from radteach.models.base import InputSpec

KINDS = ("cnn", "gru")


def _positive(name: str, value: object, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{name} is {value!r}, expected an integer >= {low}")
    return value


def _conv2d(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def _pool_time(h: torch.Tensor, centre: int) -> torch.Tensor:
    """[B, D, T] → [B, 3D]: mean, max and the centre sample over time."""
    return torch.cat([h.mean(dim=2), h.amax(dim=2), h[:, :, centre]], dim=1)


class SkeletonImageCnn(nn.Module):
    """CNN on a skeleton-image stack plus a 1D CNN on the window's motion features.

    num_classes: C outputs. in_channels: image channels (time groups). image_size: S (px).
    motion_features: M per sample (0 disables the motion branch). width: channels of the first conv
    (doubling twice). dropout: before the last layer.
    """

    def __init__(
        self,
        num_classes: int = 4,
        in_channels: int = 10,
        image_size: int = 64,
        motion_features: int = 9,
        width: int = 16,
        dropout: float = 0.2,
    ):
        super().__init__()
        self.num_classes = _positive("num_classes", num_classes, 2)
        self.in_channels = _positive("in_channels", in_channels)
        self.image_size = _positive("image_size", image_size, 8)
        self.motion_features = _positive("motion_features", motion_features, 0)
        w = _positive("width", width)
        self.image = nn.Sequential(
            _conv2d(in_channels, w, 2),  # S/2
            _conv2d(w, 2 * w, 2),  # S/4
            _conv2d(2 * w, 4 * w, 2),  # S/8
            _conv2d(4 * w, 4 * w, 2),  # S/16
            nn.AdaptiveAvgPool2d(1),
            nn.Flatten(),
        )
        joined = 4 * w
        if motion_features:
            h = 2 * w
            self.motion_norm = nn.BatchNorm1d(motion_features)
            self.motion = nn.Sequential(
                nn.Conv1d(motion_features, h, 3, padding=1), nn.ReLU(inplace=True),
                nn.Conv1d(h, h, 3, padding=1), nn.ReLU(inplace=True),
            )  # fmt: skip
            joined += 3 * h
        self.head = nn.Sequential(
            nn.Linear(joined, 4 * w), nn.ReLU(inplace=True), nn.Dropout(dropout), nn.Linear(4 * w, num_classes)
        )
        shapes: dict[str, tuple[int, ...]] = {"image": (in_channels, image_size, image_size)}
        if motion_features:
            shapes["motion"] = (-1, motion_features)
        self.input_spec = InputSpec(shapes)

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        feats = [self.image(batch["image"])]
        if self.motion_features:
            m = self.motion_norm(batch["motion"].transpose(1, 2))  # [B, M, T]
            feats.append(_pool_time(self.motion(m), m.shape[2] // 2))
        return self.head(torch.cat(feats, dim=1))


class _TemporalBlock(nn.Module):
    def __init__(self, width: int, kernel: int, dilation: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv1d(width, width, kernel, padding=dilation * (kernel // 2), dilation=dilation, bias=False),
            nn.BatchNorm1d(width),
            nn.ReLU(inplace=True),
            nn.Dropout(dropout),
            nn.Conv1d(width, width, 1),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(x + self.net(x))


class KeypointTemporalNet(nn.Module):
    """Keypoint sequence → logits, with a residual dilated 1D CNN or a bidirectional GRU over time.

    num_classes: C outputs. in_features: F per sample. hidden: channels / GRU units per direction.
    layers: residual blocks (dilations 1, 2, 4, ...) or GRU layers. kernel: CNN kernel (odd).
    kind: ``cnn`` or ``gru``. dropout: inside the blocks and before the last layer.
    """

    def __init__(
        self,
        num_classes: int = 4,
        in_features: int = 60,
        hidden: int = 64,
        layers: int = 3,
        kernel: int = 5,
        kind: str = "cnn",
        dropout: float = 0.2,
    ):
        super().__init__()
        self.num_classes = _positive("num_classes", num_classes, 2)
        self.in_features = _positive("in_features", in_features)
        hidden = _positive("hidden", hidden)
        layers = _positive("layers", layers)
        if kind not in KINDS:
            raise ConfigError(f"kind is {kind!r}, expected one of {', '.join(KINDS)}")
        if _positive("kernel", kernel) % 2 == 0:
            raise ConfigError(f"kernel is {kernel}, expected an odd integer")
        self.kind = kind
        self.norm = nn.BatchNorm1d(in_features)
        self.embed = nn.Sequential(nn.Conv1d(in_features, hidden, 1), nn.ReLU(inplace=True))
        if kind == "cnn":
            self.body = nn.Sequential(*(_TemporalBlock(hidden, kernel, 2**i, dropout) for i in range(layers)))
            out = hidden
        else:
            self.body = nn.GRU(hidden, hidden, num_layers=layers, batch_first=True, bidirectional=True,
                               dropout=dropout if layers > 1 else 0.0)  # fmt: skip
            out = 2 * hidden
        self.head = nn.Sequential(
            nn.Linear(3 * out, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout), nn.Linear(hidden, num_classes)
        )
        self.input_spec = InputSpec({"pose_seq": (-1, in_features)})

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        x = self.embed(self.norm(batch["pose_seq"].transpose(1, 2)))  # [B, H, T]
        if self.kind == "cnn":
            h = self.body(x)
        else:
            h = self.body(x.transpose(1, 2))[0].transpose(1, 2)  # [B, 2H, T]
        return self.head(_pool_time(h, h.shape[2] // 2))
