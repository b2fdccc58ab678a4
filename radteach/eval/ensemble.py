"""The student and a gradient-boosting baseline averaged: ``p = w · p_student + (1 − w) · p_hgb``.

The two see the same windows through different eyes (a network over the points, boosted trees over
hand-made window statistics), so their errors differ and the average beats both when neither is much
better. The weight ``w`` is chosen on the validation windows only (files never in training), then the
test windows are scored once with it. `ensemble_metrics` gives ``ensemble/weight``,
``ensemble/val_acc``, ``ensemble/test_acc`` and ``ensemble/test_file_acc`` (majority vote per file).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from radteach.errors import DataFormatError

WEIGHTS = tuple(np.round(np.linspace(0.0, 1.0, 11), 2))


class MeanOfClassifiers(torch.nn.Module):
    """Several trained classifiers as one: the log of their mean class probabilities (usable as logits)."""

    def __init__(self, models: Sequence[torch.nn.Module]) -> None:
        super().__init__()
        self.models = torch.nn.ModuleList(models)

    def forward(self, batch: dict) -> torch.Tensor:
        return torch.stack([m(batch).float().softmax(-1) for m in self.models]).mean(0).log()


@torch.no_grad()
def window_probs(model: torch.nn.Module, loader: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(softmax probabilities float64 [W, C], labels int64 [W]) of ``model`` over ``loader`` in order."""
    model.eval()
    probs, labels = [], []
    for batch in loader:
        probs.append(torch.softmax(model(batch).float(), dim=1).numpy())
        labels.append(batch["label"].numpy())
    return np.concatenate(probs).astype(np.float64), np.concatenate(labels)


def choose_weight(p_student: np.ndarray, p_other: np.ndarray, labels: np.ndarray) -> tuple[float, float]:
    """(w, accuracy) of the `WEIGHTS` value that scores best on these (validation) windows; ties go to the
    weight nearest 0.5, the plain average."""
    scores = [float(np.mean((w * p_student + (1 - w) * p_other).argmax(1) == labels)) for w in WEIGHTS]
    best = max(scores)
    w = min((w for w, s in zip(WEIGHTS, scores, strict=True) if s == best), key=lambda w: abs(w - 0.5))
    return float(w), best


def file_accuracy(pred: np.ndarray, labels: np.ndarray, files: Sequence[str]) -> float:
    """Share of files whose majority-vote prediction is their label."""
    correct = []
    for f in dict.fromkeys(files):
        rows = np.flatnonzero(np.asarray(files) == f)
        correct.append(np.bincount(pred[rows]).argmax() == labels[rows[0]])
    return float(np.mean(correct))


def ensemble_metrics(
    student: tuple[np.ndarray | None, np.ndarray],
    other: tuple[np.ndarray | None, np.ndarray],
    val_labels: np.ndarray | None,
    test_labels: np.ndarray,
    test_files: Sequence[str],
    weight: float | None = None,
) -> dict[str, float]:
    """student, other: (validation, test) probabilities [W, C] of each model on the same windows in the same
    order; the weight from the validation windows (or ``weight``, chosen before: the validation entries are then
    unused and ``ensemble/val_acc`` is left out), the figures of the test windows."""
    for name, (val, test) in (("student", student), ("baseline", other)):
        if (weight is None and len(val) != len(val_labels)) or len(test) != len(test_labels):
            raise DataFormatError(
                f"ensemble: {name} has {None if val is None else len(val)} / {len(test)} validation / test windows, "
                f"expected {None if val_labels is None else len(val_labels)} / {len(test_labels)}"
            )
    out = {}
    if weight is None:
        weight, out["ensemble/val_acc"] = choose_weight(student[0], other[0], val_labels)
    pred = (weight * student[1] + (1 - weight) * other[1]).argmax(1)
    out.update(
        {
            "ensemble/weight": float(weight),
            "ensemble/test_acc": float(np.mean(pred == test_labels)),
            "ensemble/test_file_acc": file_accuracy(pred, test_labels, test_files),
        }
    )
    return out
