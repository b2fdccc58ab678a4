"""`HeatmapPoseSystem`: trains a top-down heatmap pose network (`radteach.models.teacher_nets.TinyPoseNet`).

Loss, each keypoint weighted by its visibility weight (1 seen, less when hidden behind someone, 0
outside the image or the crop):

- ``kl`` (default): the network's output is a spatial softmax per keypoint, trained towards the
  target Gaussian normalised to a distribution (KL divergence; a classification over cells).
- ``mse``: the mean squared error between the raw output and the Gaussian heatmaps, as in
  SimpleBaseline's ``JointsMSELoss(use_target_weight=True)``.

With six minutes of CPU training on the simulator's renders (64×64 crops, the same network),
``kl`` reached PCK@0.2 0.63 on held-out sessions and ``mse`` 0.33 (on 24 and 12 training
sessions; 24 or 48 made no difference to ``kl``): MSE heatmaps start from an all-zero prediction
that is already a low loss and leave it slowly.

Batches are the dicts of `radteach.data.teacher_frames.PoseCrops`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import lightning as L
import torch
from torch import nn


def weighted_heatmap_mse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """``pred, target [B, K, H, W]``, ``weight [B, K]`` → mean over cells of the weighted squared error."""
    per_joint = ((pred - target) ** 2).mean(dim=(2, 3))
    return (per_joint * weight).sum() / weight.sum().clamp_min(1.0)


def heatmap_kl_loss(logits: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """KL(target ‖ softmax(logits)) per keypoint over its cells, weighted mean over keypoints.

    logits, target ``[B, K, H, W]`` (target: non-negative heatmaps, normalised here); weight ``[B, K]``.
    """
    b, k = logits.shape[:2]
    logp = torch.log_softmax(logits.reshape(b, k, -1), dim=2)
    t = target.reshape(b, k, -1)
    t = t / t.sum(dim=2, keepdim=True).clamp_min(1e-12)
    kl = (t * (torch.log(t.clamp_min(1e-12)) - logp)).sum(dim=2)
    return (kl * weight).sum() / weight.sum().clamp_min(1.0)


class HeatmapPoseSystem(L.LightningModule):
    """model: a `TinyPoseNet`; optimizer / scheduler: partials taking the parameters / the optimizer;
    loss: ``kl`` or ``mse`` (see the module); loss_scale: multiplies the MSE (small numbers)."""

    def __init__(
        self,
        model: nn.Module,
        optimizer: Callable[..., torch.optim.Optimizer],
        scheduler: Callable[..., Any] | None = None,
        loss: str = "kl",
        loss_scale: float = 1000.0,
        scheduler_interval: str = "step",
    ):
        super().__init__()
        self.model = model
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        if loss not in ("kl", "mse"):
            raise ValueError(f"HeatmapPoseSystem: loss {loss!r}, expected 'kl' or 'mse'")
        self.loss_kind = loss
        self.loss_scale = loss_scale
        self.scheduler_interval = scheduler_interval

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.model(image)

    def loss(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        out = self.model(batch["image"].contiguous(memory_format=torch.channels_last)).float()
        if self.loss_kind == "kl":
            return heatmap_kl_loss(out, batch["heatmap"], batch["weight"])
        return self.loss_scale * weighted_heatmap_mse(out, batch["heatmap"], batch["weight"])

    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        loss = self.loss(batch)
        self.log("train/loss", loss, prog_bar=True, batch_size=len(batch["image"]))
        return loss

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        loss = self.loss(batch)
        self.log("val/loss", loss, prog_bar=True, batch_size=len(batch["image"]))
        return loss

    def configure_optimizers(self) -> Any:
        optimizer = self.optimizer_factory(params=self.model.parameters())
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}
