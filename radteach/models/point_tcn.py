"""`PointStatsTcn`: per-frame point statistics (and optionally a PointNet encoder) → a dilated temporal
convolution network, with the window's summary statistics beside it in the head.

The student reads one object's points over a window (DESIGN.md's batch): ``points`` float32 ``[B, T, P, F]``
with columns x, y, z (m, radar frame), radial velocity (m/s), intensity (dB), and ``mask`` bool
``[B, T, P]``. Everything it computes from them is masked, so padded points never change the output.

Per frame it computes, without parameters, the statistics a gradient-boosting model is given
(:data:`FRAME_STATS`: point count, centroid relative to the window's centroid, spread and extent in x, y,
z, velocity mean / std / min / max, intensity mean / std); a PointNet branch (``point_encoder=True``)
adds learnt max- and mean-pooled point features. A residual stack of dilated 1D convolutions mixes the
frames; its output is pooled over time (mean and max, optionally attention; with ``centre_frames`` also
the mean over the middle frames, whose row carries a labelled window's label), and the head also sees
the window's summary (:func:`window_summary`: each frame statistic's mean, std, min and max over the
window, the window centroid, and FFT magnitudes of chosen frame-statistic series, ``fft_stats``: by default
the centroid height and the mean velocity), so
the network starts from what the feature baseline knows and learns what the statistics miss.
With ``track_speed`` it also reads ``speed`` ``[B, T]`` (the radar track's ground speed, m/s, from
`radteach.data.labeled`) as one more frame statistic: the strongest single cue between walking and
running when a person crosses the line of sight. With ``micro_doppler`` it also reads ``spec``
``[B, T·S, F]`` (the track's micro-Doppler columns, S per frame): each frame's mean and max velocity
profile goes through a small MLP into the frame's features, so the spread of the limbs' velocities
(a runner's wider swing, a fall's burst) is seen frame by frame beside the point statistics.
"""

from __future__ import annotations

import torch
from torch import nn

from radteach.models.base import InputSpec

FRAME_STATS = (
    "log_count",
    "cx",
    "cy",
    "cz",
    "sx",
    "sy",
    "sz",
    "ex",
    "ey",
    "ez",
    "v_mean",
    "v_std",
    "v_min",
    "v_max",
    "i_mean",
    "i_std",
)
"""Per-frame statistics (:func:`frame_statistics`): log(1 + point count); centroid minus the window's
centroid (m); std and extent (max − min) of x, y, z (m); velocity mean, std, min, max (m/s); intensity
mean and std, standardised by the model's ``intensity_db``."""

FFT_STATS = ("cz", "v_mean")
"""The frame statistics whose spectra the window summary carries by default."""


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean over axis −2 of ``x`` ``[..., P, C]`` where ``mask`` ``[..., P]``; 0 where no point is real."""
    w = mask[..., None].to(x.dtype)
    return (x * w).sum(dim=-2) / w.sum(dim=-2).clamp_min(1.0)


def masked_max(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Max over axis −2 of ``x`` ``[..., P, C]`` where ``mask`` ``[..., P]``; 0 where no point is real."""
    filled = x.masked_fill(~mask[..., None], float("-inf")).max(dim=-2).values
    return torch.where(torch.isfinite(filled), filled, torch.zeros_like(filled))


def frame_statistics(
    points: torch.Tensor, mask: torch.Tensor, centre: torch.Tensor, intensity_db: tuple[float, float] = (28.6, 3.5)
) -> torch.Tensor:
    """float [B, T, 16]: :data:`FRAME_STATS` of every frame of ``points`` ``[B, T, P, 5]`` / ``mask``
    ``[B, T, P]``; ``centre`` ``[B, 3]`` (m) is subtracted from the frame centroids. A frame without
    points gets zeros (its log count is 0)."""
    w = mask[..., None].to(points.dtype)
    n = w.sum(dim=-2).clamp_min(1.0)
    mean = (points * w).sum(dim=-2) / n
    std = (((points - mean[..., None, :]) ** 2 * w).sum(dim=-2) / n).clamp_min(0.0).sqrt()
    big = torch.finfo(points.dtype).max
    has = mask.any(dim=-1, keepdim=True)
    hi = torch.where(has, points.masked_fill(~mask[..., None], -big).max(dim=-2).values, 0.0)
    lo = torch.where(has, points.masked_fill(~mask[..., None], big).min(dim=-2).values, 0.0)
    count = torch.log1p(mask.sum(dim=-1, keepdim=True).to(points.dtype))
    centroid = torch.where(has, mean[..., :3] - centre[:, None, :], 0.0)
    i0, i1 = intensity_db
    return torch.cat(
        [
            count,
            centroid,
            std[..., :3],
            (hi - lo)[..., :3],
            mean[..., 3:4],
            std[..., 3:4],
            lo[..., 3:4],
            hi[..., 3:4],
            torch.where(has, (mean[..., 4:5] - i0) / i1, 0.0),
            std[..., 4:5] / i1,
        ],
        dim=-1,
    )


def window_summary(
    stats: torch.Tensor, centre: torch.Tensor, fft_bins: int = 8, fft_stats: tuple[str, ...] = FFT_STATS
) -> torch.Tensor:
    """float [B, 4·S + 3 + len(fft_stats)·fft_bins]: mean, std, min and max over time of ``stats``
    ``[B, T, S]`` (S = 16, or 17 with the track speed), the window centroid ``centre`` ``[B, 3]`` (m), and
    ``|rfft| / T`` bins 1..fft_bins of each mean-removed series named in ``fft_stats`` (default the centroid
    height cz and the mean velocity; bins beyond T's Nyquist are 0)."""
    t = stats.shape[1]
    parts = [stats.mean(dim=1), stats.std(dim=1, unbiased=False), stats.amin(dim=1), stats.amax(dim=1), centre]
    for name in fft_stats:
        s = stats[..., FRAME_STATS.index(name)]
        spec = torch.fft.rfft(s - s.mean(dim=1, keepdim=True), dim=1).abs()[:, 1 : 1 + fft_bins] / t
        parts.append(nn.functional.pad(spec, (0, fft_bins - spec.shape[1])))
    return torch.cat(parts, dim=-1)


def doppler_profiles(spec: torch.Tensor, frames: int) -> torch.Tensor:
    """``[B, T, 2F]``: each frame's mean and max over its S micro-Doppler columns (``spec`` ``[B, T·S, F]``)."""
    b, length, f = spec.shape
    if length % frames:
        raise ValueError(f"spec has {length} columns, expected a multiple of the window's {frames} frames")
    cols = spec.reshape(b, frames, length // frames, f)
    return torch.cat([cols.mean(dim=2), cols.amax(dim=2)], dim=-1)


class _TemporalBlock(nn.Module):
    """Residual block over ``[B, C, T]``: dilated conv (same length), BatchNorm, GELU, dropout, 1×1 conv, BN."""

    def __init__(self, channels: int, kernel: int, dilation: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv1d(channels, channels, kernel, padding=dilation * (kernel // 2), dilation=dilation),
            nn.BatchNorm1d(channels),
            nn.GELU(),
            nn.Dropout(dropout),
            nn.Conv1d(channels, channels, 1),
            nn.BatchNorm1d(channels),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return nn.functional.gelu(x + self.net(x))


class PointStatsTcn(nn.Module):
    """Frame statistics (+ optional PointNet) → dilated residual TCN → pooled over time + window summary → logits.

    num_classes: output size; in_features: point columns (5: x, y, z, velocity, intensity); width: the
    temporal channels are ``2 · width``; depth: residual blocks with dilations 1, 2, 4, ...; kernel: their
    (odd) kernel size in frames; point_encoder: add a PointNet branch (shared MLP on each point's offset
    from its frame centroid and from the window centroid, velocity and intensity; masked max and mean);
    summary: give the head :func:`window_summary`; attention: add attention pooling over time to mean
    and max pooling; fft_bins / fft_stats: the summary's spectrum bins per series and the `FRAME_STATS`
    series they are taken of; intensity_db: (mean, std) in dB used to standardise intensities; track_speed: read
    ``batch["speed"]`` as a 17th frame statistic (for camera-labelled radar tracks; RadHAR has none);
    micro_doppler: read ``batch["spec"]`` (``doppler_bins`` velocity bins) as per-frame Doppler profiles;
    centre_frames: also give the head the TCN output averaged over this many middle frames (0: off), so a
    window where the activity changes is read where its label is, not only pooled over all its frames;
    frame_head: also a linear layer giving logits per frame from the TCN output (``forward(batch,
    per_frame=True)``), which `ClassificationSystem` trains on every row's own label (``system.frame_loss``).
    """

    def __init__(
        self,
        num_classes: int,
        in_features: int = 5,
        width: int = 32,
        depth: int = 3,
        kernel: int = 5,
        dropout: float = 0.2,
        point_encoder: bool = False,
        summary: bool = True,
        attention: bool = False,
        fft_bins: int = 8,
        fft_stats: tuple[str, ...] = FFT_STATS,
        intensity_db: tuple[float, float] = (28.6, 3.5),
        track_speed: bool = False,
        micro_doppler: bool = False,
        doppler_bins: int = 64,
        centre_frames: int = 0,
        frame_head: bool = False,
    ):
        super().__init__()
        if in_features != 5:
            raise ValueError(f"in_features is {in_features}, expected 5 (x, y, z, velocity, intensity)")
        if kernel % 2 != 1 or kernel < 1:
            raise ValueError(f"kernel is {kernel}, expected an odd number >= 1")
        if centre_frames < 0:
            raise ValueError(f"centre_frames is {centre_frames}, expected 0 (off) or more frames")
        self.centre_frames = int(centre_frames)
        self.track_speed = bool(track_speed)
        shapes: dict[str, tuple[int, ...]] = {"points": (-1, -1, in_features), "mask": (-1, -1)}
        if self.track_speed:
            shapes["speed"] = (-1,)
        if micro_doppler:
            shapes["spec"] = (-1, int(doppler_bins))
        self.input_spec = InputSpec(shapes)
        self.intensity_db = (float(intensity_db[0]), float(intensity_db[1]))
        unknown = sorted(set(fft_stats) - set(FRAME_STATS))
        if unknown:
            raise ValueError(f"fft_stats has {', '.join(unknown)}, expected names from {', '.join(FRAME_STATS)}")
        self.fft_stats = tuple(fft_stats)
        self.fft_bins, self.use_points, self.use_summary = int(fft_bins), bool(point_encoder), bool(summary)
        n_stats = len(FRAME_STATS) + int(self.track_speed)
        d = 2 * width
        self.stat_norm = nn.BatchNorm1d(n_stats)
        frame_in = n_stats
        if self.use_points:
            self.point_mlp = nn.Sequential(nn.Linear(8, width), nn.GELU(), nn.Linear(width, 2 * width), nn.GELU())
            frame_in += 4 * width
        self.doppler_mlp = None
        if micro_doppler:
            self.doppler_mlp = nn.Sequential(nn.Linear(2 * int(doppler_bins), 2 * width), nn.GELU())
            frame_in += 2 * width
        self.frame_proj = nn.Sequential(nn.Linear(frame_in, d), nn.LayerNorm(d), nn.GELU())
        self.temporal = nn.Sequential(*[_TemporalBlock(d, kernel, 2**i, dropout) for i in range(depth)])
        self.attention = nn.Linear(d, 1) if attention else None
        self.frame_head = nn.Linear(d, num_classes) if frame_head else None
        pooled = (2 + int(attention) + int(self.centre_frames > 0)) * d
        summary_dim = 4 * n_stats + 3 + len(self.fft_stats) * self.fft_bins if self.use_summary else 0
        self.summary_norm = nn.BatchNorm1d(summary_dim) if self.use_summary else None
        self.head = nn.Sequential(
            nn.Dropout(dropout),
            nn.Linear(pooled + summary_dim, d),
            nn.GELU(),
            nn.Dropout(dropout),
            nn.Linear(d, num_classes),
        )

    def forward(
        self, batch: dict[str, torch.Tensor], per_frame: bool = False
    ) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
        """Logits [B, C]; with ``per_frame`` (needs ``frame_head``) also the per-frame logits [B, T, C]."""
        points, mask = batch["points"], batch["mask"]
        b, t, p, f = points.shape
        xyz = points[..., :3]
        centre = masked_mean(xyz.reshape(b, t * p, 3), mask.reshape(b, t * p))  # [B, 3]
        stats = frame_statistics(points, mask, centre, self.intensity_db)  # [B, T, 16]
        if self.track_speed:
            stats = torch.cat([stats, batch["speed"][..., None].to(stats.dtype)], dim=-1)
        parts = [self.stat_norm(stats.reshape(b * t, -1)).reshape(b, t, -1)]
        if self.use_points:
            i0, i1 = self.intensity_db
            local = xyz - masked_mean(xyz, mask)[..., None, :]
            feats = torch.cat(
                [local, xyz - centre[:, None, None, :], points[..., 3:4], (points[..., 4:5] - i0) / i1], dim=-1
            )
            h = self.point_mlp(feats)  # [B, T, P, 2w]
            parts += [masked_max(h, mask), masked_mean(h, mask)]
        if self.doppler_mlp is not None:
            parts.append(self.doppler_mlp(doppler_profiles(batch["spec"], t)))
        frames = self.frame_proj(torch.cat(parts, dim=-1))  # [B, T, d]
        z = self.temporal(frames.transpose(1, 2).contiguous()).transpose(1, 2)  # [B, T, d]
        pooled = [z.mean(dim=1), z.amax(dim=1)]
        if self.attention is not None:
            pooled.append((torch.softmax(self.attention(z), dim=1) * z).sum(dim=1))
        if self.centre_frames:
            start = max(0, t // 2 - self.centre_frames // 2)
            pooled.append(z[:, start : start + self.centre_frames].mean(dim=1))
        if self.summary_norm is not None:
            pooled.append(self.summary_norm(window_summary(stats, centre, self.fft_bins, self.fft_stats)))
        logits = self.head(torch.cat(pooled, dim=-1))
        if not per_frame:
            return logits
        if self.frame_head is None:
            raise ValueError("forward(per_frame=True) needs a student built with frame_head=True")
        return logits, self.frame_head(z)
