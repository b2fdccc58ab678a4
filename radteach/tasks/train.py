"""`radteach train +exp=NAME [key=value ...]`: train a student, evaluate it once on the test set.

Writes into the run folder (``out=`` or ``outputs/train/<date>/<time>/``): the resolved config,
TensorBoard logs, the best checkpoint, ``metrics.json`` (flat keys such as ``test/acc``,
``test/file_acc``, ``test/f1/<class>``, ``baseline/<name>/test_acc``) and ``confusion_test.png``.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from radteach.config import run_hydra_task
from radteach.errors import ConfigError

_RANK_VARIABLES = ("RANK", "SLURM_PROCID", "NODE_RANK", "LOCAL_RANK")  # set by torchrun, SLURM and Lightning


def uses_ddp(cfg: DictConfig) -> bool:
    return "ddp" in str(cfg.get("trainer", {}).get("strategy") or "")


def further_process(cfg: DictConfig) -> str | None:
    """A name for this process if it is a further one of a DDP run, None for the first or only one (and for any
    process of a run without DDP, e.g. one of several independent SLURM tasks).

    Every process of a DDP run does the whole job, so that each joins every fit; only the first one's files count.
    """
    ranks = [int(os.environ.get(name, 0)) for name in _RANK_VARIABLES]
    return "rank" + "-".join(map(str, ranks)) if uses_ddp(cfg) and any(ranks) else None


def run_folder(cfg: DictConfig) -> Path:
    """``out=`` or Hydra's output folder; for a further DDP process a private folder inside it (removed at the end),
    so that it never overwrites what the first process writes."""
    if cfg.get("out"):
        folder = Path(str(cfg.out))
    else:
        from hydra.core.hydra_config import HydraConfig

        folder = Path(HydraConfig.get().runtime.output_dir)
    worker = further_process(cfg)
    return folder / f".{worker}" if worker else folder


def _scalar(value: Any) -> float:
    return float(value.item() if hasattr(value, "item") else value)


def best_checkpoint_metrics(checkpoint) -> dict[str, float]:
    """The tested checkpoint's validation score, named after the monitored metric (``val/AP`` gives
    ``val/best_AP``), and its epoch (0-based); empty without a checkpoint callback or a saved checkpoint."""
    if checkpoint is None or checkpoint.best_model_score is None:
        return {}
    name = "val/best_" + str(checkpoint.monitor).removeprefix("val/")
    epoch = torch.load(checkpoint.best_model_path, map_location="cpu", weights_only=False)["epoch"]
    return {name: _scalar(checkpoint.best_model_score), "val/best_epoch": float(epoch)}


def _baseline_options(cfg: DictConfig, name: str) -> dict:
    node = cfg.get("baseline_options")
    return (OmegaConf.to_container(node, resolve=True) if node is not None else {}).get(name, {})


def run_baselines(cfg: DictConfig, datamodule) -> tuple[dict[str, float], dict[str, Any]]:
    """The baselines named in ``cfg.baselines`` (radteach.eval.baselines), on the same files and windows
    as the student, with keyword options from ``cfg.baseline_options``: their metrics, and each fitted
    model by name."""
    from radteach.eval import baselines

    metrics: dict[str, float] = {}
    models: dict[str, Any] = {}
    for name in cfg.get("baselines") or []:
        result = baselines.run(name, datamodule, seed=int(cfg.seed), **_baseline_options(cfg, name))
        models[name] = result["model"]
        metrics[f"baseline/{name}/val_acc"] = result["val_acc"]
        if result.get("test_acc") is not None:
            metrics[f"baseline/{name}/test_acc"] = result["test_acc"]
        metrics[f"baseline/{name}/seconds"] = result["seconds"]
    return metrics, models


def scheduler_from_config(cfg: DictConfig, datamodule, trainer_cfg: dict):
    """``cfg.scheduler`` instantiated (None without one); a ``total_steps: null`` is filled with the
    optimiser steps of the whole run (train batches, capped by ``limit_train_batches``, × max_epochs)."""
    if not cfg.get("scheduler"):
        return None
    steps = len(datamodule.train_dataloader())
    limit = trainer_cfg.get("limit_train_batches")
    if limit is not None:
        steps = min(steps, int(limit)) if limit >= 1 else max(1, int(steps * limit))
    sched = OmegaConf.to_container(cfg.scheduler, resolve=True)
    if "total_steps" in sched and sched["total_steps"] is None:
        sched["total_steps"] = max(1, steps * int(trainer_cfg["max_epochs"]))
    return instantiate(sched)


def callback_nodes(cfg: DictConfig) -> list[DictConfig]:
    """The callbacks to build: the entries of ``cfg.callbacks`` with a ``_target_``. An experiment's settings for a
    callback that the chosen group does not have (``+debug=fast``'s none) are left out."""
    return [c for c in (cfg.get("callbacks") or {}).values() if c is not None and "_target_" in c]


def fit_and_test(cfg: DictConfig, datamodule, out: Path, prefix: str = "") -> dict[str, float]:
    """Train ``cfg.student`` on ``datamodule`` with the trainer, logger and callbacks of ``cfg``, then
    test the best checkpoint once if the datamodule has a test set. Metric keys get ``prefix``; the
    test confusion matrix goes to ``out/confusion_<prefix>test.png``."""
    return fit_system(cfg, datamodule, out, prefix)[0]


def fit_system(cfg: DictConfig, datamodule, out: Path, prefix: str = "", test: bool = True):
    """`fit_and_test`'s metrics and the trained `ClassificationSystem` (the best checkpoint's weights
    when a test ran); ``test=False`` skips the test."""
    import lightning as L
    from hydra.utils import get_class

    from radteach.systems.classification import ClassificationSystem

    if getattr(get_class(str(cfg.student._target_)), "task", "classification") == "detection":
        raise ConfigError(
            f"student is {cfg.student._target_}, a detector; expected a classifier (detectors: +exp=fusion_det)"
        )
    # Every fit starts from cfg.seed, so a student does not depend on what trained before it in the same run
    # (har_indoor's ground-truth-trained student on the camera-labeled one's number of batches).
    seed_run(cfg)
    start = time.perf_counter()
    datamodule.setup("fit")
    model = instantiate(cfg.student, num_classes=datamodule.num_classes, in_features=datamodule.num_features)
    trainer_cfg = OmegaConf.to_container(cfg.trainer, resolve=True)
    scheduler = scheduler_from_config(cfg, datamodule, trainer_cfg)
    per_step = scheduler is not None and "total_steps" in cfg.scheduler
    system_options = OmegaConf.to_container(cfg.system, resolve=True)
    system = ClassificationSystem(
        model=model,
        class_names=datamodule.class_names,
        optimizer=instantiate(cfg.optimizer),
        scheduler=scheduler,
        scheduler_interval="step" if per_step else "epoch",
        **system_options,
    )
    run_dir = out / prefix.strip("/") if prefix else out
    ckpt_dir = {"dirpath": str(run_dir / "checkpoints")}
    callbacks = [instantiate(c, **(ckpt_dir if "ModelCheckpoint" in c._target_ else {})) for c in callback_nodes(cfg)]
    logger = instantiate(cfg.logger, save_dir=str(run_dir)) if cfg.get("logger") else False
    trainer = instantiate(cfg.trainer, callbacks=callbacks, logger=logger, default_root_dir=str(run_dir))
    trainer.fit(system, datamodule=datamodule)
    train_seconds = time.perf_counter() - start

    checkpoint = next((c for c in callbacks if isinstance(c, L.pytorch.callbacks.ModelCheckpoint)), None)
    ckpt = checkpoint.best_model_path if checkpoint is not None and checkpoint.best_model_path else None
    metrics: dict[str, float] = {"train/seconds": train_seconds}
    metrics.update({k: _scalar(v) for k, v in trainer.callback_metrics.items() if k.startswith("train/")})
    metrics.update(best_checkpoint_metrics(checkpoint))
    if test and getattr(datamodule, "has_test", bool(getattr(datamodule, "test_root", None))):
        metrics.update(evaluate_on_test(trainer, system, datamodule, out, prefix, ckpt))
    return {f"{prefix}{k}": v for k, v in metrics.items()}, system


def evaluate_on_test(
    trainer, system, datamodule, out: Path, prefix: str = "", ckpt: str | None = None
) -> dict[str, float]:
    """``system`` (or its checkpoint ``ckpt``) tested once on the datamodule's test set: the metrics (without
    ``prefix``; ``test/confusion/<true>/<predicted>`` counts the windows), and the confusion matrix in
    ``out/confusion_<prefix>test.png``."""
    from radteach.eval.figures import save_confusion

    datamodule.setup("test")
    loader = loader_for_test(trainer, datamodule)
    results = trainer.test(system, dataloaders=loader, ckpt_path=ckpt, weights_only=False)[0]
    metrics = {k: _scalar(v) for k, v in results.items()}
    confusion = getattr(system, "last_confusion", {}).get("test")
    if confusion is not None:
        save_confusion(confusion, datamodule.class_names, out / f"confusion_{prefix.replace('/', '_')}test.png",
                       title=f"{type(system.model).__name__} on the test set")  # fmt: skip
        names = datamodule.class_names
        metrics.update({f"test/confusion/{names[t]}/{names[p]}": float(confusion[t, p])
                        for t in range(len(names)) for p in range(len(names))})  # fmt: skip
    return metrics


def loader_for_test(trainer, datamodule):
    """The datamodule's test loader; in a DDP run each process tests its own share of the windows, every window
    exactly once (Lightning's own distributed sampler repeats some to even out the shares)."""
    loader = datamodule.test_dataloader()
    if trainer.world_size == 1:
        return loader
    from lightning.pytorch.overrides.distributed import UnrepeatedDistributedSampler
    from torch.utils.data import DataLoader

    share = UnrepeatedDistributedSampler(
        loader.dataset, num_replicas=trainer.world_size, rank=trainer.global_rank, shuffle=False
    )
    return DataLoader(loader.dataset, loader.batch_size, sampler=share, num_workers=loader.num_workers,
                      collate_fn=loader.collate_fn)  # fmt: skip


def _student_and_hgb(system, datamodule, hgb, split: str):
    """(student probabilities, HGB probabilities, labels, files) of the ``split`` windows, in one order."""
    from radteach.data.radhar import RadharWindows, window_feature_matrix
    from radteach.errors import DataFormatError
    from radteach.eval.ensemble import window_probs

    student, labels = window_probs(system.eval_model(), getattr(datamodule, f"{split}_dataloader")())
    recordings = getattr(datamodule, f"{split}_recordings")
    windows = RadharWindows(recordings, length=datamodule.window, stride=datamodule.stride)
    x, y = window_feature_matrix(windows)
    if not np.array_equal(labels, y):
        raise DataFormatError("ensemble: the student's and the baseline's windows differ in order or number")
    files = [str(windows.recordings[r].path) for r in windows.index[:, 0]]
    return student, hgb.predict_proba(x), labels, files


def ensemble_with_hgb(system, datamodule, hgb, weight: float | None = None) -> dict[str, float]:
    """`radteach.eval.ensemble` of the trained student and the fitted gradient-boosting baseline ``hgb``,
    weight chosen on the validation windows, or ``weight`` when chosen before (a refit student's)."""
    from radteach.eval.ensemble import ensemble_metrics

    test_student, test_hgb, test_labels, files = _student_and_hgb(system, datamodule, hgb, "test")
    if weight is not None:
        return ensemble_metrics((None, test_student), (None, test_hgb), None, test_labels, files, weight=weight)
    val_student, val_hgb, val_labels, _ = _student_and_hgb(system, datamodule, hgb, "val")
    return ensemble_metrics((val_student, test_student), (val_hgb, test_hgb), val_labels, test_labels, files)


def refit_count(cfg: DictConfig) -> int:
    """``cfg.refit``: how many students to train again on all training files (0: none)."""
    value = cfg.get("refit") or 0
    if isinstance(value, bool):
        return int(value)
    if not isinstance(value, int) or value < 0:
        raise ConfigError(f"refit is {value!r}, expected an integer >= 0 (students trained again on all files)")
    return value


def refit_config(cfg: DictConfig) -> DictConfig:
    """``cfg`` for training again on all training files: no validation split, no callback watching it,
    the same epochs (the final averaged weights are tested)."""
    from omegaconf import open_dict

    if "val_fraction" not in cfg.data:
        raise ConfigError(f"refit is set but data ({cfg.data._target_}) has no val_fraction, expected a data "
                          "module that splits validation files off the training root")  # fmt: skip
    out = cfg.copy()
    with open_dict(out):
        out.data.val_fraction = 0.0
        out.callbacks = {k: c for k, c in (cfg.get("callbacks") or {}).items()
                         if c is not None and not str(c.get("monitor", "")).startswith("val/")}  # fmt: skip
        out.trainer.limit_val_batches = 0
    return out


def refit_students(refit_cfg: DictConfig, count: int, out: Path):
    """``count`` students (seeds ``refit_cfg.seed``, ``+ 1``, ...) trained with `refit_config`'s ``refit_cfg`` on
    all training files and tested once as the mean of their probabilities: (metrics, the mean as a system, its
    datamodule)."""
    from radteach.eval.ensemble import MeanOfClassifiers
    from radteach.systems.classification import ClassificationSystem

    datamodule = instantiate(refit_cfg.data)
    metrics: dict[str, float] = {}
    students = []
    for i in range(count):
        seeded = refit_cfg.copy()
        seeded.seed = int(refit_cfg.seed) + i
        fitted_metrics, fitted = fit_system(seeded, datamodule, out, prefix=f"refit/{i}/", test=False)
        metrics.update(fitted_metrics)
        students.append(fitted.eval_model())
    metrics["train/seconds"] = sum(metrics[f"refit/{i}/train/seconds"] for i in range(count))
    system = ClassificationSystem(MeanOfClassifiers(students), datamodule.class_names, optimizer=None, ema_decay=None)
    trainer = instantiate(refit_cfg.trainer, logger=False, callbacks=[], enable_checkpointing=False,
                          default_root_dir=str(out))  # fmt: skip
    metrics.update(evaluate_on_test(trainer, system, datamodule, out))
    return metrics, system, datamodule


def train_student(cfg: DictConfig) -> dict[str, float]:
    """The default job: train one student on ``cfg.data``, test it, run the baselines beside it.

    With ``refit`` = k > 0, k students (and the ensemble's HGB) are trained again, for the same epochs, on the
    training and validation files together, and the mean of their probabilities is tested; the validated fit
    gives only the validation figures (``validated/``). The baselines stay on the validated fit's files.
    """
    from radteach.eval import baselines

    out = run_folder(cfg)
    refit = refit_count(cfg)
    refit_cfg = refit_config(cfg) if refit else None  # a data module that cannot refit fails before any training
    datamodule = instantiate(cfg.data)
    metrics, system = fit_system(cfg, datamodule, out, prefix="validated/" if refit else "", test=not refit)
    if refit and getattr(datamodule, "test_root", None):
        datamodule.setup("test")  # the baselines are tested beside the validated fit
    baseline_metrics, models = run_baselines(cfg, datamodule)
    metrics.update(baseline_metrics)
    ensemble = cfg.get("ensemble") == "hgb" and getattr(datamodule, "test_root", None)
    hgb_options = _baseline_options(cfg, "hgb")
    if ensemble:
        hgb = models.get("hgb")
        if hgb is None:  # not among the baselines: fitted for the ensemble alone
            hgb = baselines.run("hgb", datamodule, seed=int(cfg.seed), **hgb_options)["model"]
    if not refit:
        if ensemble:
            metrics.update(ensemble_with_hgb(system, datamodule, hgb))
        return metrics
    if ensemble:  # the weight from the validated fit, applied to the refit students and an HGB refit
        from radteach.eval.ensemble import choose_weight

        val_student, val_hgb, val_labels, _ = _student_and_hgb(system, datamodule, hgb, "val")
        weight, val_acc = choose_weight(val_student, val_hgb, val_labels)
        metrics.update({"validated/ensemble/weight": weight, "validated/ensemble/val_acc": val_acc})
    refit_metrics, system, datamodule = refit_students(refit_cfg, refit, out)
    metrics.update(refit_metrics)
    if ensemble:
        hgb = baselines.run("hgb", datamodule, seed=int(cfg.seed), **hgb_options)["model"]
        metrics.update(ensemble_with_hgb(system, datamodule, hgb, weight=weight))
    return metrics


def train(cfg: DictConfig) -> dict[str, float]:
    """The task function: a composed config in, the flat metrics dict out (also written to metrics.json).

    ``cfg.job`` names the function that does the work (`train_student` unless an experiment says
    otherwise, e.g. the teacher's or the camera-labeled radar experiment).
    """
    from hydra.utils import get_method

    check_distributed(cfg)
    out = run_folder(cfg)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    seed_run(cfg)
    job = get_method(str(cfg.get("job") or "radteach.tasks.train.train_student"))
    if further_process(cfg):  # its tables and files would repeat the first process's
        with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
            metrics = job(cfg)
        shutil.rmtree(out, ignore_errors=True)
        return metrics
    metrics = job(cfg)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True))
    return metrics


def check_distributed(cfg: DictConfig) -> None:
    """Refuse DDP where it cannot run: synchronised BatchNorm without a GPU, and a multirun that runs its jobs on
    this machine (Lightning starts each further DDP process with the command line of the process it runs in,
    which would be the whole sweep again)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not uses_ddp(cfg):
        return
    accelerator = str(cfg.trainer.get("accelerator") or "auto")
    on_cpu = accelerator == "cpu" or (accelerator == "auto" and not torch.cuda.is_available())
    if cfg.trainer.get("sync_batchnorm") and on_cpu:
        raise ConfigError(
            "trainer.sync_batchnorm is true on CPUs, expected false there (synchronised BatchNorm needs GPUs): "
            "add trainer.sync_batchnorm=false"
        )
    if not HydraConfig.initialized():
        return
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode == RunMode.MULTIRUN and "SlurmLauncher" not in str(hydra_cfg.launcher.get("_target_")):
        raise ConfigError(
            f"trainer.strategy is {cfg.trainer.strategy} in a multirun on this machine, expected one job at a time "
            "(no --multirun) or hydra/launcher=submitit_slurm with hydra.launcher.tasks_per_node = trainer.devices"
        )


def seed_run(cfg: DictConfig) -> None:
    """Seed everything from ``cfg.seed`` and set the torch thread count from ``cfg.threads``."""
    import lightning as L

    L.seed_everything(cfg.seed, workers=True, verbose=False)
    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))


def main(argv: list[str]) -> int:
    return run_hydra_task("train", train, argv)
