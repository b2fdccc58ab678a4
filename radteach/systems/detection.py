"""`CenterNetSystem`: trains a CenterNet-style detector (`radteach.models.teacher_nets.TinyCenterNet`).

Loss: CenterNet's penalty-reduced pixel-wise focal loss on the centre heatmap (Zhou et al. 2019;
α = 2, β = 4, cells in ignored regions weighted 0), normalised by the number of people, plus
TTFNet's GIoU loss of the boxes predicted at the cells around each centre (Liu et al. 2020; cells
weighted by the Gaussian, log(area) per person). Batches are the dicts of
`radteach.data.teacher_frames.DetectionFrames`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import lightning as L
import torch
from torch import nn

from radteach.models.teacher_nets import cell_boxes


def focal_heatmap_loss(
    logits: torch.Tensor, target: torch.Tensor, weight: torch.Tensor, alpha: float = 2.0, beta: float = 4.0
) -> torch.Tensor:
    """CenterNet's focal loss summed over cells and divided by the number of peaks (target == 1)."""
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = target.ge(0.999).float()
    log_p = nn.functional.logsigmoid(logits)
    log_1mp = nn.functional.logsigmoid(-logits)
    pos_loss = -((1 - p) ** alpha) * log_p * pos
    neg_loss = -((1 - target) ** beta) * (p**alpha) * log_1mp * (1 - pos)
    n = pos.sum().clamp_min(1.0)
    return ((pos_loss + neg_loss) * weight).sum() / n


def giou_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """``1 − GIoU`` of boxes ``[..., 4]`` (x0, y0, x1, y1), elementwise over the leading dimensions."""
    area_p = (pred[..., 2] - pred[..., 0]).clamp_min(0) * (pred[..., 3] - pred[..., 1]).clamp_min(0)
    area_t = (target[..., 2] - target[..., 0]).clamp_min(0) * (target[..., 3] - target[..., 1]).clamp_min(0)
    lt = torch.maximum(pred[..., :2], target[..., :2])
    rb = torch.minimum(pred[..., 2:], target[..., 2:])
    inter = (rb - lt).clamp_min(0).prod(dim=-1)
    union = area_p + area_t - inter
    iou = inter / union.clamp_min(1e-6)
    hull = (torch.maximum(pred[..., 2:], target[..., 2:]) - torch.minimum(pred[..., :2], target[..., :2])).prod(-1)
    return 1 - (iou - (hull - union) / hull.clamp_min(1e-6))


class CenterNetSystem(L.LightningModule):
    """model: a `TinyCenterNet`; optimizer / scheduler: partials taking the parameters / the optimizer;
    box_weight: weight of the GIoU loss (TTFNet's 5); scheduler_interval: ``step`` or ``epoch``."""

    def __init__(
        self,
        model: nn.Module,
        optimizer: Callable[..., torch.optim.Optimizer],
        scheduler: Callable[..., Any] | None = None,
        box_weight: float = 5.0,
        scheduler_interval: str = "step",
    ):
        super().__init__()
        self.model = model
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.box_weight = box_weight
        self.scheduler_interval = scheduler_interval

    def forward(self, image: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.model(image)

    def losses(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        out = self.model(batch["image"].contiguous(memory_format=torch.channels_last))
        out = {k: v.float() for k, v in out.items()}  # losses in float32 under bf16 autocast
        heat = focal_heatmap_loss(out["heatmap"], batch["heatmap"], batch["weight"])
        w = batch["box_weight"][:, 0]
        pred = cell_boxes(out["ltrb"], self.model.stride).permute(0, 2, 3, 1)
        cells = w > 0
        box = (giou_loss(pred[cells], batch["box"].permute(0, 2, 3, 1)[cells]) * w[cells]).sum() / w.sum().clamp_min(
            1e-4
        )
        return {"loss": heat + self.box_weight * box, "heatmap": heat, "box": box}

    def training_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        losses = self.losses(batch)
        bs = len(batch["image"])
        self.log("train/loss", losses["loss"], prog_bar=True, batch_size=bs)
        for k in ("heatmap", "box"):
            self.log(f"train/{k}_loss", losses[k], batch_size=bs)
        return losses["loss"]

    def validation_step(self, batch: dict[str, torch.Tensor], batch_idx: int) -> torch.Tensor:
        losses = self.losses(batch)
        self.log("val/loss", losses["loss"], prog_bar=True, batch_size=len(batch["image"]))
        return losses["loss"]

    def configure_optimizers(self) -> Any:
        optimizer = self.optimizer_factory(params=self.model.parameters())
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}
