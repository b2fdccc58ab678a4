"""Train the camera teacher's activity network on per-person sequences and write its weights file.

`train_activity(train, val, out_path, settings)` is a plain function (the ``train +exp=teacher_synth``
task calls it with sequences built from its training sessions): windows and augmentation from
`radteach.data.activity_windows`, the loss, EMA weights and optimiser of
`radteach.systems.classification.ClassificationSystem`, a Lightning trainer on the CPU with a time
limit, then the EMA network saved with `radteach.models.weights.save_weights` together with the
window settings and class names that `radteach.camera.activity.ActivityClassifier` needs.

Two options (``settings.model``): ``temporal`` (`KeypointTemporalNet` on keypoint sequences,
``net.kind`` ``cnn`` or ``gru``; the default, chosen on held-out sessions) and ``skeleton_cnn``
(`SkeletonImageCnn` on skeleton images + motion, the seed paper's approach; slower to train: use
``epochs=8, epoch_windows=8000`` to stay inside the time limit on two busy cores).

The shipped weights were made from the simulator's kinematics (no rendering needed) with::

    from radteach.eval.activity_data import synthetic_activity_data
    train, val = synthetic_activity_data()  # seeds: activity_data.TRAIN_SEEDS / VAL_SEEDS
    train_activity(train, val, "radteach/weights/teacher_activity.pt", ActivityTrainSettings())
    train_activity(train, val, "radteach/weights/teacher_activity_skeleton.pt",
                   ActivityTrainSettings(model="skeleton_cnn", epochs=8, epoch_windows=8000))
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import timedelta
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import DataLoader, RandomSampler

from radteach.camera.activity import CLASSES, MOTION_FEATURES, SEQUENCE_FEATURES, WindowSettings
from radteach.data.activity_windows import ActivitySequence, ActivityWindows, AugmentSettings
from radteach.errors import ConfigError
from radteach.models.activity_nets import KeypointTemporalNet, SkeletonImageCnn
from radteach.models.weights import save_weights

MODELS = ("skeleton_cnn", "temporal")


@dataclass
class ActivityTrainSettings:
    """Settings of `train_activity` (config ``activity`` of the teacher_synth experiment).

    model: ``temporal`` or ``skeleton_cnn``. net: extra constructor kwargs of the network (e.g.
    ``width`` of SkeletonImageCnn; ``kind``, ``hidden``, ``layers`` of KeypointTemporalNet).
    window: `WindowSettings` fields. augment: `AugmentSettings` fields. classes: the class names.
    epochs: passes; epoch_windows: windows drawn per epoch (None: all, once each).
    batch_size, lr (AdamW, cosine schedule), weight_decay, label_smoothing, ema_decay.
    balance: class weights ∝ count^−balance (0: none, 1: fully balanced), normalised to mean 1.
    max_seconds: training stops after this wall time. threads: torch CPU threads (1 by default: these
    networks are small, and a second thread fighting other processes for the cores costs more than
    it gains). workers: data-loading processes (skeleton images are drawn there while the network
    trains; 0 draws them in the training process). seed: everything.
    """

    model: str = "temporal"
    net: dict[str, Any] = field(default_factory=dict)
    window: dict[str, Any] = field(default_factory=dict)
    augment: dict[str, Any] = field(default_factory=dict)
    classes: list[str] = field(default_factory=lambda: list(CLASSES))
    epochs: int = 12
    epoch_windows: int | None = 10000
    batch_size: int = 128
    lr: float = 3e-3
    weight_decay: float = 1e-4
    label_smoothing: float = 0.05
    ema_decay: float = 0.995
    balance: float = 0.5
    max_seconds: float = 270.0
    threads: int = 1
    workers: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ConfigError(f"activity.model is {self.model!r}, expected one of {', '.join(MODELS)}")
        for name in ("epochs", "batch_size", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"activity.{name} is {value!r}, expected an integer >= 1")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 0:
            raise ConfigError(f"activity.workers is {self.workers!r}, expected an integer >= 0")
        if self.epoch_windows is not None and self.epoch_windows < 1:
            raise ConfigError(f"activity.epoch_windows is {self.epoch_windows!r}, expected >= 1 or null")
        if not 0.0 <= self.balance <= 1.0:
            raise ConfigError(f"activity.balance is {self.balance!r}, expected 0..1")

    def window_settings(self) -> WindowSettings:
        try:
            return WindowSettings(**self.window)
        except TypeError as e:
            raise ConfigError(f"activity.window: {e}") from None

    def augment_settings(self) -> AugmentSettings:
        try:
            return AugmentSettings(**self.augment)
        except TypeError as e:
            raise ConfigError(f"activity.augment: {e}") from None


def build_network(settings: ActivityTrainSettings) -> tuple[torch.nn.Module, dict[str, Any], str]:
    """The untrained network of ``settings``, its constructor kwargs and its inputs (image / sequence)."""
    win = settings.window_settings()
    n = len(settings.classes)
    if settings.model == "skeleton_cnn":
        kwargs = {"num_classes": n, "in_channels": win.image_channels, "image_size": win.image_size,
                  "motion_features": MOTION_FEATURES, **settings.net}  # fmt: skip
        cls, inputs = SkeletonImageCnn, "image"
    else:
        kwargs = {"num_classes": n, "in_features": SEQUENCE_FEATURES, **settings.net}
        cls, inputs = KeypointTemporalNet, "sequence"
    try:
        return cls(**kwargs), kwargs, inputs
    except TypeError as e:
        raise ConfigError(f"activity.net: {e}") from None


def _worker_init(worker_id: int) -> None:
    import cv2

    torch.set_num_threads(1)
    cv2.setNumThreads(1)


def class_weights(counts: np.ndarray, balance: float) -> np.ndarray:
    """float32 [C]: ∝ count^−balance over the classes present, mean 1 over the windows (absent: 0)."""
    c = np.asarray(counts, dtype=np.float64)
    w = np.where(c > 0, np.maximum(c, 1.0) ** -balance, 0.0)
    w *= c.sum() / max((w * c).sum(), 1e-12)
    return w.astype(np.float32)


@torch.no_grad()
def predict_windows(model: torch.nn.Module, windows: ActivityWindows, batch_size: int = 512) -> np.ndarray:
    """int64 [len(windows)]: arg-max class of every window, in order."""
    model.eval()
    out = []
    for start in range(0, len(windows), batch_size):
        batch = windows.__getitems__(list(range(start, min(start + batch_size, len(windows)))))
        out.append(model(batch).argmax(dim=1).numpy())
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def confusion_matrix(y_true: np.ndarray, y_pred: np.ndarray, n: int) -> np.ndarray:
    """int64 [n, n] counts (true, predicted)."""
    cm = np.zeros((n, n), dtype=np.int64)
    np.add.at(cm, (y_true, y_pred), 1)
    return cm


def train_activity(
    train: Sequence[ActivitySequence],
    val: Sequence[ActivitySequence] | None,
    out_path: str | Path,
    settings: ActivityTrainSettings | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Train the activity network of ``settings`` on ``train`` and write it to ``out_path`` (a new file).

    val: held-out sequences (other sessions) scored per person-frame with clean and with corrupted
    poses (the augmentation's pose errors, no geometry changes), or None. Returns flat metrics
    (``activity/train_seconds``, ``activity/val_acc``, ``activity/val_acc_noisy``,
    ``activity/val_recall/<class>``, the confusion as ``activity/val_confusion`` [C][C] list).
    """
    import lightning as L

    from radteach.systems.classification import ClassificationSystem

    s = settings or ActivityTrainSettings()
    out_path = Path(out_path)
    if out_path.exists():
        raise FileExistsError(f"{out_path}: exists; radteach never overwrites a file")
    win, aug = s.window_settings(), s.augment_settings()
    n = len(s.classes)
    threads = torch.get_num_threads()
    torch.set_num_threads(s.threads)
    t0 = time.perf_counter()
    try:
        L.seed_everything(s.seed, workers=False, verbose=False)
        model, kwargs, inputs = build_network(s)
        windows = ActivityWindows(train, win, inputs, aug, seed=s.seed)
        if len(windows) == 0:
            raise ConfigError("activity: no labelled frames in the training sequences")
        counts = windows.class_counts(n)
        windows.class_weights = class_weights(counts, s.balance)
        per_epoch = len(windows) if s.epoch_windows is None else s.epoch_windows
        sampler = RandomSampler(windows, replacement=s.epoch_windows is not None and per_epoch > len(windows),
                                num_samples=per_epoch, generator=torch.Generator().manual_seed(s.seed))  # fmt: skip
        loader = DataLoader(windows, batch_size=s.batch_size, sampler=sampler, collate_fn=ActivityWindows.collate,
                            drop_last=per_epoch > s.batch_size, num_workers=s.workers,
                            persistent_workers=s.workers > 0, worker_init_fn=_worker_init,
                            multiprocessing_context="spawn" if s.workers > 0 else None)  # fmt: skip
        system = ClassificationSystem(
            model,
            s.classes,
            optimizer=partial(torch.optim.AdamW, lr=s.lr, weight_decay=s.weight_decay),
            scheduler=partial(torch.optim.lr_scheduler.CosineAnnealingLR, T_max=s.epochs),
            ema_decay=s.ema_decay,
            label_smoothing=s.label_smoothing,
        )
        trainer = L.Trainer(
            accelerator="cpu",
            devices=1,
            max_epochs=s.epochs,
            max_time=timedelta(seconds=s.max_seconds),
            logger=False,
            enable_checkpointing=False,
            enable_progress_bar=progress,
            enable_model_summary=False,
            num_sanity_val_steps=0,
            limit_val_batches=0,
        )
        with warnings.catch_warnings():  # no validation loop on purpose: held-out sequences are scored at the end
            warnings.filterwarnings("ignore", message=".*val_dataloader.*")
            warnings.filterwarnings("ignore", message=".*does not have many workers.*")
            trainer.fit(system, loader)
        net = system.eval_model().eval()
        train_s = time.perf_counter() - t0
        metrics: dict[str, Any] = {
            "activity/train_seconds": train_s,
            "activity/epochs": float(trainer.current_epoch),
            "activity/train_windows": float(len(windows)),
        }
        metrics.update({f"activity/train_count/{c}": float(k) for c, k in zip(s.classes, counts, strict=True)})
        if val:
            metrics.update(_score(net, val, win, inputs, None, s.classes, "val"))
            metrics.update(_score(net, val, win, inputs, aug, s.classes, "val_noisy"))
        meta = {
            "classes": list(s.classes),
            "window": dataclasses.asdict(win),
            "inputs": inputs,
            "train": {k: v for k, v in metrics.items() if not isinstance(v, list)},
            "settings": dataclasses.asdict(s),
        }
        save_weights(net, out_path, kwargs, meta)
    finally:
        torch.set_num_threads(threads)
    return metrics


def _score(
    net: torch.nn.Module,
    sequences: Sequence[ActivitySequence],
    win: WindowSettings,
    inputs: str,
    noise: AugmentSettings | None,
    classes: Sequence[str],
    name: str,
) -> dict[str, Any]:
    if noise is not None:  # pose errors only: the geometry changes are label-preserving, not errors
        noise = dataclasses.replace(noise, flip=0.0, scale=[1.0, 1.0], shift=0.0, stretch=[1.0, 1.0], miss_frame=0.0,
                                    no_ground=0.0)  # fmt: skip
    windows = ActivityWindows(sequences, win, inputs, noise, seed=12345)
    pred = predict_windows(net, windows)
    cm = confusion_matrix(windows.labels, pred, len(classes))
    out: dict[str, Any] = {f"activity/{name}_acc": float(np.trace(cm) / max(cm.sum(), 1))}
    for i, c in enumerate(classes):
        out[f"activity/{name}_recall/{c}"] = float(cm[i, i] / max(cm[i].sum(), 1))
    out[f"activity/{name}_confusion"] = cm.tolist()
    return out
