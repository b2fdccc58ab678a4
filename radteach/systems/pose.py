"""`HeatmapPoseSystem`: trains a top-down heatmap pose network (`radteach.models.teacher_nets.TinyPoseNet`).

Loss: mean squared error between predicted and target Gaussian heatmaps, each keypoint weighted by
its visibility weight (1 seen, less when hidden behind someone, 0 outside the image or the crop),
as in SimpleBaseline's ``JointsMSELoss(use_target_weight=True)``. Batches are the dicts of
`radteach.data.teacher_frames.PoseCrops`.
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


class HeatmapPoseSystem(L.LightningModule):
    """model: a `TinyPoseNet`; optimizer / scheduler: partials taking the parameters / the optimizer;
    loss_scale: multiplies the (small) MSE so that Adam's steps are not dominated by epsilon."""

    def __init__(
        self,
        model: nn.Module,
        optimizer: Callable[..., torch.optim.Optimizer],
        scheduler: Callable[..., Any] | None = None,
        loss_scale: float = 1000.0,
        scheduler_interval: str = "step",
    ):
        super().__init__()
        self.model = model
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.loss_scale = loss_scale
        self.scheduler_interval = scheduler_interval

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.model(image)

    def loss(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.loss_scale * weighted_heatmap_mse(self.model(batch["image"]), batch["heatmap"], batch["weight"])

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
