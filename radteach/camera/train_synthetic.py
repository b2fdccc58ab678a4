"""Training the synthetic teacher's detector and pose network on simulator renders.

`train_detector` and `train_pose` take frames already in memory (``uint8 [N, H, W, 3]`` BGR, e.g.
from `radteach.data.teacher_frames.stack_sessions`) with their `FrameTargets`, train on the CPU
with Lightning, write the weights with `radteach.models.weights.save_weights` and return flat
metrics. The experiment task (``train +exp=teacher_synth``) reads the sessions, builds the targets
from the simulator's camera truth, and calls these; they know nothing of sessions or configs.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass
from datetime import timedelta
from functools import partial
from pathlib import Path
from typing import Any

import cv2
import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader

from radteach.camera.detect import SyntheticDetector
from radteach.camera.pose import SyntheticPose
from radteach.camera.types import Detections
from radteach.data.teacher_frames import DetectionFrames, EpochSampler, FrameTargets, PoseCrops
from radteach.errors import ConfigError
from radteach.models.teacher_nets import TinyCenterNet, TinyPoseNet
from radteach.models.weights import save_weights
from radteach.systems.detection import CenterNetSystem
from radteach.systems.pose import HeatmapPoseSystem


@dataclass
class DetectorTrainSettings:
    """Settings of `train_detector`.

    width, head_width, input_scale: `TinyCenterNet`'s. epochs, batch_size: the schedule (one
    epoch = ``samples_per_epoch`` random frames, all when None). lr, weight_decay: AdamW with a
    one-cycle schedule. max_time_s: hard stop (s) whatever the epochs. num_threads: torch CPU threads
    of the training process; num_workers: data-loading processes (1 + 1 keeps two cores busy).
    paste_prob: share of frames that get people pasted from other moments of their session (needs
    ``frame_session``). lying_boost: frames with n people lying are drawn 1 + lying_boost · n times
    as often, and lying people are pasted as often more (falls are rare and matter). near_prob:
    share of the pastes that overlap someone already in the frame (occlusion). precision:
    Lightning's, or ``auto`` (`cpu_precision`).
    score_threshold: for the validation AP. seed: weights and augmentation. progress: show
    Lightning's progress bar.
    """

    width: int = 16
    head_width: int = 32
    input_scale: float = 0.5
    epochs: int = 22
    batch_size: int = 16
    samples_per_epoch: int | None = 1500
    lr: float = 3e-3
    weight_decay: float = 1e-4
    max_time_s: float = 900.0
    num_threads: int = 1
    num_workers: int = 1
    paste_prob: float = 0.6
    lying_boost: float = 2.0
    near_prob: float = 0.3
    precision: str = "auto"
    score_threshold: float = 0.05
    seed: int = 0
    progress: bool = False


@dataclass
class PoseTrainSettings:
    """Settings of `train_pose`.

    width, input_height, input_width, decoder_width, output_stride: `TinyPoseNet`'s. margin: box
    enlargement of the crops (stored in the weights' meta, used by `SyntheticPose`). sigma: target Gaussian (heatmap
    cells). box_jitter: relative box noise in training. hidden_weight: loss weight of keypoints hidden
    behind someone (1 for visible ones). loss: ``kl`` or ``mse`` (`HeatmapPoseSystem`).
    rotate_deg, rotate_prob: rotation augmentation. lying_boost: lying people are drawn
    1 + lying_boost times as often. bent_arm_boost: people with an arm bent at the
    elbow (runners) are drawn 1 + bent_arm_boost times as often (`radteach.data.teacher_frames.has_bent_arm`).
    Others as `DetectorTrainSettings`.
    """

    width: int = 24
    input_height: int = 96
    input_width: int = 64
    decoder_width: int = 48
    output_stride: int = 4
    margin: float = 1.2
    sigma: float = 1.0
    box_jitter: float = 0.12
    hidden_weight: float = 0.5
    epochs: int = 18
    batch_size: int = 32
    samples_per_epoch: int | None = 3000
    lr: float = 3e-3
    weight_decay: float = 1e-4
    max_time_s: float = 900.0
    num_threads: int = 1
    num_workers: int = 1
    paste_prob: float = 0.5
    loss: str = "kl"
    rotate_deg: float = 20.0
    rotate_prob: float = 0.0
    lying_boost: float = 2.0
    bent_arm_boost: float = 0.0
    precision: str = "auto"
    seed: int = 0
    progress: bool = False


def cpu_precision(precision: str) -> str:
    """Lightning's precision for ``auto``: ``bf16-mixed`` where the CPU has bfloat16 matrix units (AMX or
    AVX512-BF16: twice as fast for these small convolutions), else ``32-true``; other values pass through."""
    if precision != "auto":
        return precision
    try:
        fast = torch.cpu._is_amx_tile_supported() or torch.cpu._is_avx512_bf16_supported()
    except AttributeError:  # private helpers of torch.cpu; without them stay exact
        fast = False
    return "bf16-mixed" if fast else "32-true"


def _trainer(epochs: int, max_time_s: float, progress: bool, precision: str) -> L.Trainer:
    return L.Trainer(
        accelerator="cpu",
        devices=1,
        precision=cpu_precision(precision),
        max_epochs=epochs,
        max_time=timedelta(seconds=float(max_time_s)),
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=progress,
        enable_model_summary=False,
        num_sanity_val_steps=0,
    )


def _worker_init(worker_id: int) -> None:
    torch.set_num_threads(1)
    cv2.setNumThreads(1)


def _loader(
    dataset: Any, batch_size: int, samples: int | None, seed: int, workers: int, weights: np.ndarray | None = None
) -> DataLoader:
    sampler = EpochSampler(len(dataset), samples, seed, weights)
    n = len(sampler)
    # workers fork and share the in-memory frames; a persistent worker keeps its copy-on-write pages
    return DataLoader(
        dataset,
        batch_size=batch_size,
        sampler=sampler,
        drop_last=n > batch_size,
        num_workers=workers,
        persistent_workers=workers > 0,
        worker_init_fn=_worker_init,
    )


def _optim(lr: float, weight_decay: float, total_steps: int) -> tuple[Any, Any]:
    opt = partial(torch.optim.AdamW, lr=lr, weight_decay=weight_decay)
    sched = partial(torch.optim.lr_scheduler.OneCycleLR, max_lr=lr, total_steps=max(total_steps, 1), pct_start=0.15)
    return opt, sched


def _check(frames: np.ndarray, targets: FrameTargets, what: str) -> None:
    if len(frames) == 0 or len(targets) == 0:
        raise ConfigError(f"{what}: no training frames or no people in them, expected some of each")


def _fit(trainer: L.Trainer, system: L.LightningModule, loader: DataLoader) -> dict[str, float]:
    """Train in this process (the frames are in memory) and return the flat training metrics."""
    t0 = time.perf_counter()
    with warnings.catch_warnings():  # in-process loading is deliberate
        warnings.filterwarnings("ignore", message=".*does not have many workers.*")
        warnings.filterwarnings("ignore", message=".*no `val_dataloader`.*")
        trainer.fit(system, loader)
    return {
        "train/loss": float(trainer.callback_metrics.get("train/loss", math.nan)),
        "train/time_s": time.perf_counter() - t0,
        "train/epochs": float(trainer.current_epoch),
    }


def train_detector(
    frames: np.ndarray,
    targets: FrameTargets,
    out_path: str | Path,
    settings: DetectorTrainSettings | None = None,
    val: tuple[np.ndarray, FrameTargets] | None = None,
    frame_session: np.ndarray | None = None,
) -> dict[str, float]:
    """Train a `TinyCenterNet` on ``frames`` and write it to ``out_path`` (refuses to overwrite).

    val: optional held-out (frames, targets) for ``val/det_ap50``. frame_session: int64 [N] session of
    each frame (from `stack_sessions`), for the paste augmentation. Returns flat metrics
    (``train/loss``, ``train/time_s``, ``train/epochs`` and the val AP when given).
    """
    s = settings or DetectorTrainSettings()
    _check(frames, targets, "train_detector")
    if Path(out_path).exists():
        raise FileExistsError(f"{out_path}: exists; radteach never overwrites a file")
    torch.set_num_threads(s.num_threads)
    L.seed_everything(s.seed, verbose=False)
    kwargs = {"width": s.width, "head_width": s.head_width, "input_scale": s.input_scale}
    model = TinyCenterNet(**kwargs).to(memory_format=torch.channels_last)
    data = DetectionFrames(
        frames,
        targets,
        input_scale=s.input_scale,
        augment=True,
        seed=s.seed,
        frame_session=frame_session,
        paste_prob=s.paste_prob,
        lying_boost=s.lying_boost,
        near_prob=s.near_prob,
    )
    weights = data.sample_weights(s.lying_boost) if s.lying_boost > 0 else None
    loader = _loader(data, s.batch_size, s.samples_per_epoch, s.seed, s.num_workers, weights)
    opt, sched = _optim(s.lr, s.weight_decay, s.epochs * len(loader))
    system = CenterNetSystem(model, opt, sched)
    trainer = _trainer(s.epochs, s.max_time_s, s.progress, s.precision)
    metrics = _fit(trainer, system, loader)
    model = model.to(memory_format=torch.contiguous_format).eval()
    if val is not None:
        from radteach.eval.teacher_metrics import det_ap50

        vf, vt = val
        det = SyntheticDetector.from_model(model, score_threshold=s.score_threshold)
        dets: list[Detections] = []
        for start in range(0, len(vf), 16):
            dets.extend(det.detect(list(vf[start : start + 16])))
        rows = [np.flatnonzero(vt.frame == k) for k in range(len(vf))]
        metrics["val/det_ap50"] = det_ap50(dets, [vt.box[r] for r in rows], [vt.ignore[r] for r in rows])
    meta = {"trained_on_frames": int(len(frames)), "settings": asdict(s), "metrics": metrics}
    save_weights(model, out_path, kwargs, meta)
    return metrics


def train_pose(
    frames: np.ndarray,
    targets: FrameTargets,
    out_path: str | Path,
    settings: PoseTrainSettings | None = None,
    val: tuple[np.ndarray, FrameTargets] | None = None,
    frame_session: np.ndarray | None = None,
) -> dict[str, float]:
    """Train a `TinyPoseNet` on crops of the people in ``frames`` and write it to ``out_path``.

    val: optional held-out (frames, targets) for ``val/pose_pck`` (PCK@0.2 on the truth boxes).
    frame_session: as in `train_detector`.
    Returns flat metrics like `train_detector`.
    """
    s = settings or PoseTrainSettings()
    _check(frames, targets, "train_pose")
    if Path(out_path).exists():
        raise FileExistsError(f"{out_path}: exists; radteach never overwrites a file")
    torch.set_num_threads(s.num_threads)
    L.seed_everything(s.seed, verbose=False)
    kwargs = {
        "width": s.width,
        "input_height": s.input_height,
        "input_width": s.input_width,
        "decoder_width": s.decoder_width,
        "output_stride": s.output_stride,
    }
    model = TinyPoseNet(**kwargs).to(memory_format=torch.channels_last)
    data = PoseCrops(
        frames,
        targets,
        s.input_height,
        s.input_width,
        margin=s.margin,
        sigma=s.sigma,
        augment=True,
        box_jitter=s.box_jitter,
        hidden_weight=s.hidden_weight,
        seed=s.seed,
        frame_session=frame_session,
        paste_prob=s.paste_prob,
        rotate_deg=s.rotate_deg,
        rotate_prob=s.rotate_prob,
        output_stride=s.output_stride,
    )
    if len(data) == 0:
        raise ConfigError("train_pose: no person with enough visible keypoints in the training frames")
    boost = s.lying_boost > 0 or s.bent_arm_boost > 0
    weights = data.sample_weights(s.lying_boost, s.bent_arm_boost) if boost else None
    loader = _loader(data, s.batch_size, s.samples_per_epoch, s.seed, s.num_workers, weights)
    opt, sched = _optim(s.lr, s.weight_decay, s.epochs * len(loader))
    system = HeatmapPoseSystem(model, opt, sched, loss=s.loss)
    trainer = _trainer(s.epochs, s.max_time_s, s.progress, s.precision)
    metrics = _fit(trainer, system, loader)
    model = model.to(memory_format=torch.contiguous_format).eval()
    if val is not None:
        metrics["val/pose_pck"] = pose_pck_on_truth_boxes(model, s.margin, *val)
    meta = {"margin": s.margin, "trained_on_people": int(len(data)), "settings": asdict(s), "metrics": metrics}
    save_weights(model, out_path, kwargs, meta)
    return metrics


def pose_pck_on_truth_boxes(model: TinyPoseNet, margin: float, frames: np.ndarray, targets: FrameTargets) -> float:
    """PCK@0.2 of ``model`` on the non-ignored truth boxes of ``frames`` (pose alone, no detector)."""
    from radteach.eval.teacher_metrics import pose_pck

    pose = SyntheticPose.from_model(model, margin=margin)
    rows = np.flatnonzero(~targets.ignore)
    preds = []
    for start in range(0, len(rows), 64):
        r = rows[start : start + 64]
        imgs = [frames[targets.frame[k]] for k in r]
        dets = [Detections(targets.box[k][None], np.ones(1)) for k in r]
        preds.extend(kp[0] for kp in pose.estimate(imgs, dets))
    return pose_pck(np.array(preds), targets.keypoints[rows]) if preds else float("nan")
