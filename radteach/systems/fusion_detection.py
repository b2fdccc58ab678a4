"""`FusionDetectionSystem`: trains and evaluates the fusion detectors and their camera-only baselines.

Loss: for a YOLOX-family detector (`radteach.models.yolox`) `radteach.systems.yolox_loss` (SimOTA, BCE
objectness and class, GIoU boxes); a detector that computes its own losses (one with a ``losses(batch)``
method, the Faster R-CNN family of `radteach.models.rcf`: torchvision's RPN and box-head losses) is trained
on the sum it returns, and its ``detect(batch, score_thresh, nms_iou, max_det)`` gives the detections (it
has no validation loss: torchvision computes its losses in training mode only). Evaluation: COCO's
box metrics through torchmetrics' `MeanAveragePrecision` on its pycocotools backend (`CocoMetrics`),
the figures of the RV-YOLOX table: AP (IoU .50:.95), AP50, AP75, APs / APm / APl (area < 32², < 96²,
larger, px²), AR1 / AR10 / AR100. Ground-truth boxes flagged ``ignore`` are passed as COCO "crowd"
regions: detections on them count neither as true nor as false positives. COCO's −1 means "no ground
truth of that kind" (e.g. APl without large objects).

Batches (`radteach.data.fusion_frames`): ``image`` [B, 3, H, W], ``radar_image`` [B, 3, H, W],
``targets`` (per image ``boxes`` [n, 4] px, ``labels`` [n], ``ignore`` [n]) and ``meta`` (per image a
dict with ``group``, the name results are broken down by, e.g. the session's environment).
Test metrics come overall (``test/AP50``) and per group (``test/<group>/AP50``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import lightning as L
import torch
from torch import nn
from torchmetrics.detection import MeanAveragePrecision

from radteach.models.yolox import detect
from radteach.systems.yolox_loss import YoloxLossSettings, yolox_loss

COCO_NAMES = {
    "map": "AP",
    "map_50": "AP50",
    "map_75": "AP75",
    "map_small": "APs",
    "map_medium": "APm",
    "map_large": "APl",
    "mar_1": "AR1",
    "mar_10": "AR10",
    "mar_100": "AR100",
}
"""torchmetrics' keys → the names radteach reports (in pycocotools' ``stats`` order, 0..8)."""


def coco_target(target: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A radteach target (boxes, labels, optional ignore) as torchmetrics' target: iscrowd, area on CPU."""
    boxes = target["boxes"].detach().float().cpu().reshape(-1, 4)
    ignore = target.get("ignore")
    crowd = torch.zeros(len(boxes), dtype=torch.long) if ignore is None else ignore.detach().cpu().long()
    area = (boxes[:, 2] - boxes[:, 0]).clamp_min(0) * (boxes[:, 3] - boxes[:, 1]).clamp_min(0)
    return {"boxes": boxes, "labels": target["labels"].detach().cpu().long(), "iscrowd": crowd, "area": area}


class CocoMetrics:
    """COCO box metrics overall and per group; kept on the CPU (pycocotools runs there). In a DDP run each
    process holds its own frames until `compute`, which gathers every process's and scores them all."""

    def __init__(self, max_det: int = 100):
        self.max_det = int(max_det)
        self.items: list[tuple[dict, dict, str | None]] = []

    def update(
        self,
        preds: Sequence[dict[str, torch.Tensor]],
        targets: Sequence[dict[str, torch.Tensor]],
        groups: Sequence[str] | None = None,
    ) -> None:
        """preds: per image boxes, scores, labels; targets: per image boxes, labels, ignore; groups: per image."""
        p = [{k: v.detach().cpu() for k, v in d.items()} for d in preds]
        t = [coco_target(d) for d in targets]
        self.items += list(zip(p, t, groups if groups is not None else [None] * len(p), strict=True))

    def compute(self) -> dict[str, float]:
        """``AP``, ``AP50``, ... overall and ``<group>/AP``, ... per group (floats; −1: no such ground truth)."""
        items = self.items
        if torch.distributed.is_available() and torch.distributed.is_initialized():
            shares: list[Any] = [None] * torch.distributed.get_world_size()
            torch.distributed.all_gather_object(shares, items)
            items = [item for share in shares for item in share]
        by_group: dict[str, list[tuple[dict, dict]]] = {"": [(p, t) for p, t, _ in items]}
        for p, t, group in items:
            if group is not None:
                by_group.setdefault(str(group), []).append((p, t))
        out: dict[str, float] = {}
        for group in ["", *sorted(g for g in by_group if g)]:
            metric = MeanAveragePrecision(
                box_format="xyxy",
                iou_type="bbox",
                backend="pycocotools",
                max_detection_thresholds=[1, 10, self.max_det],
                sync_on_compute=False,  # the frames are gathered above
            )
            pairs = by_group[group]
            metric.update([p for p, _ in pairs], [t for _, t in pairs])
            values = metric.compute()
            prefix = f"{group}/" if group else ""
            out.update({prefix + name: float(values[key]) for key, name in COCO_NAMES.items()})
        return out

    def reset(self) -> None:
        self.items = []


class FusionDetectionSystem(L.LightningModule):
    """model: a `YOLOX` (camera-only or RV-YOLOX) or a detector with its own ``losses`` and ``detect`` (Faster
    R-CNN or RCF); optimizer / scheduler: partials taking the parameters /
    the optimizer; loss: `YoloxLossSettings` or its dict; score_thresh, nms_iou, max_det: decoding for
    evaluation (COCO evaluates down to low scores, hence 0.01); scheduler_interval: ``step`` or ``epoch``."""

    def __init__(
        self,
        model: nn.Module,
        optimizer: Callable[..., torch.optim.Optimizer],
        scheduler: Callable[..., Any] | None = None,
        loss: YoloxLossSettings | dict | None = None,
        score_thresh: float = 0.01,
        nms_iou: float = 0.65,
        max_det: int = 100,
        scheduler_interval: str = "step",
    ):
        super().__init__()
        self.model = model
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.loss_settings = loss if isinstance(loss, YoloxLossSettings) else YoloxLossSettings(**(loss or {}))
        self.score_thresh, self.nms_iou, self.max_det = float(score_thresh), float(nms_iou), int(max_det)
        self.scheduler_interval = scheduler_interval
        self.coco = {"val": CocoMetrics(max_det), "test": CocoMetrics(max_det)}
        self.last_metrics: dict[str, dict[str, float]] = {}

    def forward(self, batch: dict[str, Any]) -> Any:
        return self.model(batch)

    @property
    def own_loss(self) -> bool:
        """Whether the model computes its own losses and detections (``losses`` / ``detect``), not YOLOX's."""
        return callable(getattr(self.model, "losses", None))

    def detections(self, batch: dict[str, Any], out: dict[str, torch.Tensor] | None = None) -> list[dict]:
        """Per image boxes, scores, labels (`radteach.models.yolox.detect`, or the model's own ``detect``)."""
        if self.own_loss:
            return self.model.detect(batch, self.score_thresh, self.nms_iou, self.max_det)
        out = self.model(batch) if out is None else out
        h, w = batch["image"].shape[-2:]
        return detect(out, (int(w), int(h)), self.score_thresh, self.nms_iou, self.max_det)

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        bs = len(batch["image"])
        if self.own_loss:
            losses = self.model.losses(batch)
            self.log("train/loss", losses["loss"], prog_bar=True, batch_size=bs)
            for k, v in losses.items():
                if k != "loss":
                    self.log(f"train/{k}_loss", v, batch_size=bs)
            return losses["loss"]
        losses = yolox_loss(self.model(batch), batch["targets"], self.loss_settings)
        self.log("train/loss", losses["loss"], prog_bar=True, batch_size=bs)
        for k in ("obj", "cls", "box"):
            self.log(f"train/{k}_loss", losses[k], batch_size=bs)
        self.log("train/num_fg", losses["num_fg"], batch_size=bs)
        return losses["loss"]

    def _eval_step(self, stage: str, batch: dict[str, Any]) -> None:
        groups = [m.get("group", "") for m in batch["meta"]] if batch.get("meta") and stage == "test" else None
        if self.own_loss:
            self.coco[stage].update(self.detections(batch), batch["targets"], groups)
            return
        out = self.model(batch)
        losses = yolox_loss(out, batch["targets"], self.loss_settings)
        self.log(f"{stage}/loss", losses["loss"], prog_bar=True, batch_size=len(batch["image"]), sync_dist=True)
        self.coco[stage].update(self.detections(batch, out), batch["targets"], groups)

    def _eval_end(self, stage: str) -> None:
        values = self.coco[stage].compute()
        self.coco[stage].reset()
        self.last_metrics[stage] = values
        for k, v in values.items():
            self.log(f"{stage}/{k}", v, prog_bar=k == "AP50", sync_dist=True)  # every process has the same values

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self._eval_step("val", batch)

    def on_validation_epoch_end(self) -> None:
        self._eval_end("val")

    def test_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self._eval_step("test", batch)

    def on_test_epoch_end(self) -> None:
        self._eval_end("test")

    def predict_step(self, batch: dict[str, Any], batch_idx: int) -> list[dict]:
        return self.detections(batch)

    def configure_optimizers(self) -> Any:
        optimizer = self.optimizer_factory(params=self.model.parameters())
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}
