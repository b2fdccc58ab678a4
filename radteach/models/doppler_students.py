"""Doppler students: range-Doppler and micro-Doppler CNNs, and a points + micro-Doppler fusion.

Inputs (DESIGN.md's batch, as `radteach.data.labeled` makes them, dB maps normalised):
``rd`` float32 ``[B, T, D, R]`` (per radar frame, a range-Doppler crop around the track: Doppler bins
with zero velocity at D // 2, range bins with the track at R // 2); ``spec`` float32 ``[B, L, F]``
(micro-Doppler spectrogram: L time columns, F velocity bins with zero at F // 2).
The CNNs pool to a few Doppler bands instead of globally, so the sign and size of the velocity
(approaching or receding, slow or fast) survive the pooling.
"""

from __future__ import annotations

import torch
from torch import nn

from radteach.models.base import InputSpec
from radteach.models.point_students import PointNetTemporal

DOPPLER_BANDS = 4


def _conv_bn(c_in: int, c_out: int, stride: int = 1) -> list[nn.Module]:
    return [nn.Conv2d(c_in, c_out, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU()]


class RangeDopplerCnn(nn.Module):
    """Per-frame 2D CNN over the range-Doppler crop, then temporal convolutions over the window.

    Per frame ``[1, D, R]``: three 3 × 3 conv–BN–ReLU blocks (the first two with stride 2: the CNN runs
    on every frame of every window, so it must be cheap), average pooling to `DOPPLER_BANDS` Doppler
    bands × 1 range bin, a linear projection; over the window:
    two 1D convolutions, mean and max pooling over time, a linear classifier.
    in_features: accepted for the common constructor and ignored (no point input).
    doppler_bins / range_bins: the crop's size, declared in ``input_spec`` (the network itself takes any).
    """

    def __init__(
        self,
        num_classes: int,
        in_features: int = 5,
        width: int = 8,
        doppler_bins: int = 64,
        range_bins: int = 16,
        dropout: float = 0.2,
    ):
        super().__init__()
        self.input_spec = InputSpec({"rd": (-1, doppler_bins, range_bins)})
        c = width
        self.frame = nn.Sequential(
            *_conv_bn(1, c, stride=2), *_conv_bn(c, 2 * c, stride=2), *_conv_bn(2 * c, 4 * c),
            nn.AdaptiveAvgPool2d((DOPPLER_BANDS, 1)), nn.Flatten(),
            nn.Linear(4 * c * DOPPLER_BANDS, 4 * c), nn.ReLU(),
        )  # fmt: skip
        self.temporal = nn.Sequential(
            nn.Conv1d(4 * c, 4 * c, 3, padding=1, bias=False), nn.BatchNorm1d(4 * c), nn.ReLU(),
            nn.Conv1d(4 * c, 4 * c, 3, padding=1, bias=False), nn.BatchNorm1d(4 * c), nn.ReLU(),
        )  # fmt: skip
        self.embed_dim = 8 * c
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(self.embed_dim, num_classes))

    def embed(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """``[B, embed_dim]`` window features."""
        rd = batch["rd"]
        b, t, d, r = rd.shape
        f = self.frame(rd.reshape(b * t, 1, d, r)).reshape(b, t, -1)  # [B, T, 4c]
        z = self.temporal(f.transpose(1, 2).contiguous())  # [B, 4c, T]
        return torch.cat([z.mean(dim=2), z.amax(dim=2)], dim=1)

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.head(self.embed(batch))


class MicroDopplerCnn(nn.Module):
    """The RCF paper's kind of micro-Doppler classifier: a 2D CNN over the spectrogram image.

    ``spec`` ``[B, L, F]`` as a one-channel ``[L, F]`` image: four 3 × 3 conv–BN–ReLU blocks (the first
    with stride 2, max pooling after the second and third), then mean and max over time and average
    pooling to `DOPPLER_BANDS` velocity bands, a linear classifier. in_features: accepted and ignored.
    doppler_bins: F, declared in ``input_spec``.
    """

    def __init__(
        self,
        num_classes: int,
        in_features: int = 5,
        width: int = 8,
        doppler_bins: int = 64,
        dropout: float = 0.2,
    ):
        super().__init__()
        self.input_spec = InputSpec({"spec": (-1, doppler_bins)})
        c = width
        self.features = nn.Sequential(
            *_conv_bn(1, c, stride=2),
            *_conv_bn(c, 2 * c), nn.MaxPool2d(2, ceil_mode=True),
            *_conv_bn(2 * c, 4 * c), nn.MaxPool2d(2, ceil_mode=True),
            *_conv_bn(4 * c, 4 * c),
        )  # fmt: skip
        self.bands = nn.AdaptiveAvgPool1d(DOPPLER_BANDS)
        self.embed_dim = 2 * 4 * c * DOPPLER_BANDS
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(self.embed_dim, num_classes))

    def embed(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """``[B, embed_dim]`` spectrogram features."""
        x = self.features(batch["spec"][:, None])  # [B, 4c, L', F']
        pooled = torch.cat([x.mean(dim=2), x.amax(dim=2)], dim=1)  # [B, 8c, F']
        return self.bands(pooled).flatten(1)

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.head(self.embed(batch))


class FusionStudent(nn.Module):
    """Late fusion of the object's point clouds and its micro-Doppler spectrogram.

    A `PointNetTemporal` encoder (its classifier removed) over ``points`` / ``mask`` and a
    `MicroDopplerCnn` encoder over ``spec``; their window features are concatenated and classified.
    width: the point encoder's; spec_width: the spectrogram CNN's; temporal: ``conv`` or ``gru``.
    """

    def __init__(
        self,
        num_classes: int,
        in_features: int = 5,
        width: int = 32,
        spec_width: int = 8,
        doppler_bins: int = 64,
        temporal: str = "conv",
        dropout: float = 0.3,
    ):
        super().__init__()
        self.points = PointNetTemporal(num_classes, in_features=in_features, width=width, temporal=temporal)
        self.points.head = nn.Identity()
        self.spec = MicroDopplerCnn(num_classes, width=spec_width, doppler_bins=doppler_bins)
        self.spec.head = nn.Identity()
        self.input_spec = InputSpec({**self.points.input_spec.shapes, **self.spec.input_spec.shapes})
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(4 * width + self.spec.embed_dim, num_classes))

    def forward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.head(torch.cat([self.points(batch), self.spec.embed(batch)], dim=1))
