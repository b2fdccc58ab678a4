"""`ClassificationSystem`: cross-entropy training of any student, with EMA weights for evaluation.

Metrics (torchmetrics): accuracy, per-class F1 and the confusion matrix (logged as a figure to
TensorBoard); at test time also the file-level accuracy (majority vote of a file's windows, from the
batch's ``meta``). Validation and test use the exponential moving average of the weights, so one
unlucky last epoch does not decide the result; checkpoints keep both.
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from collections.abc import Callable, Sequence
from typing import Any

import lightning as L
import torch
from torch import nn
from torch.optim.swa_utils import AveragedModel
from torchmetrics.classification import MulticlassAccuracy, MulticlassConfusionMatrix, MulticlassF1Score

from radteach.errors import ConfigError


def _warmup_ema(decay: float) -> Callable[[torch.Tensor, torch.Tensor, torch.Tensor], torch.Tensor]:
    def average(averaged: torch.Tensor, current: torch.Tensor, num_averaged: torch.Tensor) -> torch.Tensor:
        d = min(decay, (1.0 + float(num_averaged)) / (10.0 + float(num_averaged)))
        return d * averaged + (1.0 - d) * current

    return average


class ClassificationSystem(L.LightningModule):
    """model: a student (`forward(batch) -> logits`); optimizer / scheduler: partials taking the
    parameters / the optimizer (Hydra ``_partial_: true``); ema_decay: None disables EMA;
    label_smoothing: of the cross-entropy; use_weights: the training loss is the mean of the samples' losses
    weighted by ``batch["weight"]`` (teacher confidence) when the batch has it; target: ``hard`` (cross-entropy
    with ``batch["label"]``) or ``soft`` (cross-entropy with the teacher's probabilities ``batch["prob"]``
    ``[B, C]``, i.e. ``−Σ_c p_c log softmax(logits)_c``; validation and test always score ``label``);
    scheduler_interval: ``step`` for schedules defined over optimiser steps (OneCycleLR), else ``epoch``;
    gce_q: 0 trains with cross-entropy; q in (0, 1] with the generalised cross-entropy
    ``Σ_c t_c (1 − softmax_c^q) / q`` (Zhang & Sabuncu, NeurIPS 2018), which bounds the loss of a sample the
    network disagrees with, so wrong teacher labels pull less (q → 0 is cross-entropy, q = 1 the MAE);
    frame_loss: weight of a second cross-entropy on the student's per-frame logits (``model(batch,
    per_frame=True)``) against every row's own label ``batch["frame_label"]`` [B, T] (−1 ignored; weighted by
    ``frame_weight`` with ``use_weights``), so the network also learns where in a window the activity
    changes; 0 is off, and a student without a frame head trains without it (with a warning)."""

    def __init__(
        self,
        model: nn.Module,
        class_names: Sequence[str],
        optimizer: Callable[..., torch.optim.Optimizer],
        scheduler: Callable[..., Any] | None = None,
        ema_decay: float | None = 0.99,
        label_smoothing: float = 0.0,
        use_weights: bool = True,
        scheduler_interval: str = "epoch",
        target: str = "hard",
        gce_q: float = 0.0,
        frame_loss: float = 0.0,
    ):
        super().__init__()
        if frame_loss < 0:
            raise ConfigError(f"system.frame_loss is {frame_loss}, expected 0 (off) or a positive weight")
        if frame_loss and getattr(model, "frame_head", None) is None:  # e.g. har_indoor with another student
            warnings.warn(
                f"system.frame_loss is {frame_loss} but {type(model).__name__} has no frame head: "
                "it trains on the windows' labels only",
                stacklevel=2,
            )
            frame_loss = 0.0
        self.frame_loss = float(frame_loss)
        if target not in ("hard", "soft"):
            raise ConfigError(f"system.target is '{target}', expected hard or soft")
        if not 0.0 <= gce_q <= 1.0:
            raise ConfigError(f"system.gce_q is {gce_q}, expected 0 (cross-entropy) or a value in (0, 1]")
        self.gce_q = float(gce_q)
        self.target = target
        self.model = model
        self.class_names = list(class_names)
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        # Buffers (BatchNorm statistics) are averaged too; the decay warms up as (1 + n) / (10 + n) so that
        # early evaluations are not dominated by the random initial weights.
        self.ema = AveragedModel(model, avg_fn=_warmup_ema(ema_decay), use_buffers=True) if ema_decay else None
        self.label_smoothing = label_smoothing
        self.use_weights = use_weights
        n = len(self.class_names)
        self.metrics = nn.ModuleDict(
            {
                stage: nn.ModuleDict(
                    {
                        "acc": MulticlassAccuracy(n, average="micro"),
                        "f1": MulticlassF1Score(n, average=None),
                        "confusion": MulticlassConfusionMatrix(n),
                    }
                )
                for stage in ("val", "test")
            }
        )
        self._file_votes: dict[str, list[int]] = defaultdict(list)
        self._file_label: dict[str, int] = {}
        self.file_accuracy: float | None = None
        self.scheduler_interval = scheduler_interval

    # ------------------------------------------------------------------ forward / loss
    def eval_model(self) -> nn.Module:
        return self.ema.module if self.ema is not None else self.model

    def forward(self, batch: dict[str, Any]) -> torch.Tensor:
        return self.eval_model()(batch)

    def _loss(self, logits: torch.Tensor, batch: dict[str, Any]) -> torch.Tensor:
        if self.target == "soft":
            if "prob" not in batch:
                raise ConfigError(
                    "system.target is soft but the batch has no 'prob', expected the teacher's "
                    "class probabilities [B, classes] from the data"
                )
            target = batch["prob"].to(logits.dtype)
        else:
            target = batch["label"]
        if self.gce_q:
            n = logits.shape[1]
            dist = target if target.dim() == 2 else nn.functional.one_hot(target, n).to(logits.dtype)
            dist = dist * (1 - self.label_smoothing) + self.label_smoothing / n
            loss = (dist * (1 - logits.softmax(dim=1) ** self.gce_q)).sum(dim=1) / self.gce_q
        else:
            loss = nn.functional.cross_entropy(logits, target, reduction="none", label_smoothing=self.label_smoothing)
        if self.use_weights and "weight" in batch:
            w = batch["weight"].to(loss.dtype)
            return (loss * w).sum() / w.sum().clamp_min(1e-6)
        return loss.mean()

    def _frame_loss(self, frame_logits: torch.Tensor, batch: dict[str, Any]) -> torch.Tensor:
        target = batch["frame_label"].reshape(-1)
        loss = nn.functional.cross_entropy(
            frame_logits.reshape(-1, frame_logits.shape[-1]), target, ignore_index=-1, reduction="none",
            label_smoothing=self.label_smoothing,
        )
        w = (target >= 0).to(loss.dtype)
        if self.use_weights and "frame_weight" in batch:
            w = w * batch["frame_weight"].reshape(-1).to(loss.dtype)
        return (loss * w).sum() / w.sum().clamp_min(1e-6)

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        if self.frame_loss:
            if "frame_label" not in batch:
                raise ConfigError("system.frame_loss is set but the batch has no 'frame_label', expected [B, T] labels")
            logits, frame_logits = self.model(batch, per_frame=True)
            loss = self._loss(logits, batch) + self.frame_loss * self._frame_loss(frame_logits, batch)
        else:
            logits = self.model(batch)
            loss = self._loss(logits, batch)
        acc = (logits.argmax(dim=1) == batch["label"]).float().mean()
        self.log("train/loss", loss, prog_bar=True, batch_size=len(batch["label"]))
        self.log("train/acc", acc, prog_bar=True, batch_size=len(batch["label"]))
        return loss

    def on_train_batch_end(self, outputs: Any, batch: Any, batch_idx: int) -> None:
        if self.ema is not None:
            self.ema.update_parameters(self.model)

    def _eval_step(self, stage: str, batch: dict[str, Any]) -> torch.Tensor:
        logits = self(batch)
        loss = nn.functional.cross_entropy(logits, batch["label"])
        preds = logits.argmax(dim=1)
        for metric in self.metrics[stage].values():
            metric.update(preds, batch["label"])
        self.log(f"{stage}/loss", loss, prog_bar=stage == "val", batch_size=len(preds), sync_dist=True)
        if stage == "test" and "meta" in batch:
            for meta, p, y in zip(batch["meta"], preds.tolist(), batch["label"].tolist(), strict=True):
                if "file" not in meta:  # windows of tracks (no file-level label) are not voted
                    continue
                self._file_votes[meta["file"]].append(p)
                self._file_label[meta["file"]] = y
        return loss

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        return self._eval_step("val", batch)

    def test_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        return self._eval_step("test", batch)

    def _log_epoch(self, stage: str) -> None:
        m = self.metrics[stage]
        # torchmetrics already gathers every DDP process's windows: the values agree, sync_dist only says so
        self.log(f"{stage}/acc", m["acc"].compute(), prog_bar=True, sync_dist=True)
        for name, value in zip(self.class_names, m["f1"].compute(), strict=True):
            self.log(f"{stage}/f1/{name}", value, sync_dist=True)
        confusion = m["confusion"].compute()
        self.last_confusion = {stage: confusion.cpu().numpy()}
        experiment = getattr(self.logger, "experiment", None)
        if experiment is not None and hasattr(experiment, "add_figure"):
            from radteach.eval.figures import confusion_figure

            experiment.add_figure(
                f"{stage}/confusion", confusion_figure(confusion.cpu().numpy(), self.class_names), self.current_epoch
            )
        for metric in m.values():
            metric.reset()

    def on_validation_epoch_end(self) -> None:
        self._log_epoch("val")

    def on_test_epoch_start(self) -> None:
        self._file_votes.clear()
        self._file_label.clear()

    def on_test_epoch_end(self) -> None:
        self._log_epoch("test")
        if self.trainer.world_size > 1:  # DDP: every process tested its own share of the windows
            shares: list[Any] = [None] * self.trainer.world_size
            torch.distributed.all_gather_object(shares, (dict(self._file_votes), self._file_label))
            self._file_votes.clear()
            for votes, labels in shares:
                for file, v in votes.items():
                    self._file_votes[file].extend(v)
                self._file_label.update(labels)
        if self._file_votes:
            correct = [max(set(v), key=v.count) == self._file_label[f] for f, v in self._file_votes.items()]
            self.file_accuracy = sum(correct) / len(correct)
            self.log("test/file_acc", self.file_accuracy)

    # ------------------------------------------------------------------ optimisation
    def configure_optimizers(self) -> Any:
        optimizer = self.optimizer_factory(params=self.model.parameters())
        if self.scheduler_factory is None:
            return optimizer
        scheduler = self.scheduler_factory(optimizer=optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}
