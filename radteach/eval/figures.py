"""Figures shared by the evaluation code: confusion matrices."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def confusion_figure(confusion: np.ndarray, class_names: Sequence[str], title: str = ""):
    """A row-normalised confusion matrix (true rows, predicted columns) with counts in the cells."""
    confusion = np.asarray(confusion, dtype=float)
    norm = confusion / np.maximum(confusion.sum(axis=1, keepdims=True), 1)
    n = len(class_names)
    fig, ax = plt.subplots(figsize=(1.1 * n + 2, 1.0 * n + 1.5), constrained_layout=True)
    ax.imshow(norm, cmap="Blues", vmin=0, vmax=1)
    for i in range(n):
        for j in range(n):
            ax.text(
                j,
                i,
                f"{int(confusion[i, j])}\n{norm[i, j]:.0%}",
                ha="center",
                va="center",
                fontsize=8,
                color="white" if norm[i, j] > 0.5 else "black",
            )
    ax.set_xticks(range(n), class_names, rotation=45, ha="right")
    ax.set_yticks(range(n), class_names)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(title or "confusion matrix")
    return fig


def save_confusion(confusion: np.ndarray, class_names: Sequence[str], path: Path, title: str = "") -> None:
    fig = confusion_figure(confusion, class_names, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def save_learning_curve(metrics: dict[str, float], full_sessions: int, path: Path) -> None:
    """Radar accuracy against the number of labeled training sessions (``curve/<k>/test/acc`` and, at
    ``full_sessions``, ``radar/test/acc``), with the teacher's and the ground-truth student's accuracy
    as reference lines."""
    points = {int(k.split("/")[1]): v for k, v in metrics.items() if k.startswith("curve/") and k.endswith("/acc")}
    if "radar/test/acc" in metrics:
        points[full_sessions] = metrics["radar/test/acc"]
    ks = sorted(points)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(ks, [points[k] for k in ks], "o-", label="radar, camera labels")
    for key, style, label in (
        ("test/camera_acc", "--", "camera teacher"),
        ("radar_gt/test/acc", ":", "radar, ground truth (all sessions)"),
    ):
        if key in metrics:
            ax.axhline(metrics[key], linestyle=style, color="gray", label=label)
    ax.set_xlabel("labeled training sessions")
    ax.set_ylabel("test accuracy")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
