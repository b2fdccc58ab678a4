"""The camera-labeled radar experiment (`train +exp=har_indoor`, and `env_sweep` over environments).

1. Simulate ``sessions.count`` sessions of ``cfg.env`` (cached by the hash of their settings).
2. Per session (parallel, cached): radar DSP → tracks; camera teacher → camera tracks; correlation
   labeler → labels on the radar track frames (`tasks.prepare_sessions`).
3. Split by session 60/20/20 (never windows of one session on two sides). With
   ``sessions.train_env`` the training and validation sessions are that environment's (same seeds),
   the test sessions ``cfg.env``'s: the seed paper's low-light protocol, where the radar learns from
   daytime labels of the room and is tested at night. A list of environments trains on the sessions
   of each (the cross-environment row: trained on three environments, tested on the fourth).
4. Train the student on the teacher's labels (validation on the teacher's labels of the validation
   sessions, as a user without ground truth would), and the same student on ground-truth labels.
5. Test both on the test sessions against ground truth; the teacher alone is measured on the same
   sessions' camera frames.

With ``learning_curve=[k1, k2, ...]`` the camera-labeled student is also trained on only the first k
training sessions for each k (same validation and test sessions): ``curve/<k>/test/acc`` and
``learning_curve.png``.

metrics.json: ``test/camera_acc``, ``test/radar_acc``, ``test/radar_gt_acc``, ``test/similarity`` =
1 − |camera − radar|, ``test/radar_minus_camera``, per-class F1 of both students (``radar/test/f1/...``,
``radar_gt/test/f1/...``), the labeler's ``label/*`` (configured assignment) and ``label_paper/*``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from radteach.config import config_dir, to_settings
from radteach.errors import ConfigError
from radteach.tasks.common import simulated_sessions
from radteach.tasks.train import fit_and_test, run_folder


@dataclass
class SessionSettings:
    """``sessions`` of conf/exp/har_indoor.yaml: how many sessions, their first seed, the split, where to train."""

    count: int = 40
    first_seed: int = 0
    split: list[float] = field(default_factory=lambda: [0.6, 0.2, 0.2])
    train_env: Any = None  # null, an environment name or a list of names (`train_envs`)


def split_sessions(n: int, fractions: list[float], seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of the train / val / test sessions: a seeded shuffle cut by ``fractions``, each part ≥ 1."""
    if n < 3:
        raise ConfigError(f"sessions.count is {n}, expected at least 3 (train, validation and test sessions)")
    if len(fractions) != 3 or min(fractions) < 0 or abs(sum(fractions) - 1) > 1e-6:
        raise ConfigError(f"sessions.split is {list(fractions)}, expected 3 fractions (train, val, test) summing to 1")
    order = np.random.default_rng(seed).permutation(n)
    n_val = max(1, int(round(fractions[1] * n)))
    n_test = max(1, int(round(fractions[2] * n)))
    n_train = n - n_val - n_test
    return np.sort(order[:n_train]), np.sort(order[n_train : n_train + n_val]), np.sort(order[n_train + n_val :])


def train_envs(value: object) -> list[str]:
    """``sessions.train_env`` as a list of environment names: null → [], a name → [name], a list as it is."""
    if value is None:
        return []
    names = [value] if isinstance(value, str) else list(value)
    if not names or not all(isinstance(n, str) and n for n in names):
        raise ConfigError(f"sessions.train_env is {value!r}, expected null, an environment name or a list of names")
    return names


def load_prepared(folder: Path, truth_labels: bool, assignment: str = "labels"):
    """One prepared session as a `LabeledSession`: the teacher's labels, or the ground truth's."""
    from radteach.data.labeled import LabeledSession
    from radteach.radar.track_frames import TrackFrames

    frames = TrackFrames.load(folder / "track_frames.npz")
    if truth_labels:
        with np.load(folder / "truth.npz") as z:
            return LabeledSession(frames, z["activity"], session=folder.name)
    with np.load(folder / f"{assignment}.npz") as z:
        return LabeledSession(frames, z["label"], probs=z["prob"], weights=z["confidence"], session=folder.name)


def _datamodule(cfg: DictConfig, train, val, test, classes):
    from radteach.data.labeled import LabeledDataModule

    w = cfg.windows
    return LabeledDataModule(
        train=train,
        val=val,
        test=test,
        class_names=list(classes),
        window=int(w.window),
        stride=int(w.stride),
        max_points=int(w.max_points),
        batch_size=int(w.batch_size),
        seed=int(cfg.seed),
        context=int(w.get("context") or 0),
    )


def teacher_scores(prepared: list[Path], classes: Sequence[str]) -> dict[str, float]:
    """The teacher's per-person-frame activity against the truth over ``prepared`` sessions (their eval.json):
    ``camera/test/acc``, ``camera/test/f1/<class>`` and the confusion ``camera/test/confusion/<true>/<predicted>``."""
    from sklearn.metrics import confusion_matrix, f1_score

    pred, true = [], []
    for p in prepared:
        ev = json.loads((p / "eval.json").read_text())["teacher"]
        pred += ev["act_pred"]
        true += ev["act_true"]
    if not true:
        return {"camera/test/acc": 0.0}
    labels = list(range(len(classes)))
    f1 = f1_score(true, pred, labels=labels, average=None, zero_division=0)
    confusion = confusion_matrix(true, pred, labels=labels)
    scores = {"camera/test/acc": float(np.mean(np.array(pred) == np.array(true)))}
    scores.update({f"camera/test/f1/{name}": float(f1[k]) for k, name in enumerate(classes)})
    scores.update({f"camera/test/confusion/{classes[t]}/{classes[k]}": float(confusion[t, k])
                   for t in labels for k in labels})  # fmt: skip
    return scores


def har_indoor(cfg: DictConfig) -> dict[str, float]:
    """The job function named by ``exp/har_indoor.yaml`` (called by `tasks.train.train`)."""
    from rich.progress import Progress

    from radteach.camera.types import CameraTracks
    from radteach.eval.label_truth import summarise_label_counts
    from radteach.tasks.prepare_sessions import check_settings, prepare_sessions

    s = to_settings(SessionSettings, cfg.sessions, "sessions")
    train_i, val_i, test_i = split_sessions(s.count, s.split, int(cfg.seed))
    fit_envs = train_envs(s.train_env)
    n_train = len(train_i) * max(1, len(fit_envs))
    curve_sizes = sorted({int(k) for k in cfg.get("learning_curve") or []})
    if curve_sizes and not 1 <= curve_sizes[0] <= curve_sizes[-1] <= n_train:
        raise ConfigError(f"learning_curve is {curve_sizes}, expected sizes in 1 .. {n_train} (the training sessions)")
    out = run_folder(cfg)
    seeds = [s.first_seed + k for k in range(s.count)]
    job_cfg = OmegaConf.to_container(cfg, resolve=True)
    prep_cfg = {k: job_cfg[k] for k in ("radar", "teacher", "label")}
    prep_cfg["threads_per_worker"] = job_cfg.get("threads_per_worker", 1)
    check_settings(prep_cfg)  # a wrong radar, teacher or label setting fails now, not after the simulation
    paths = simulated_sessions(cfg, seeds)
    if fit_envs:  # labels from other environments' sessions (the camera cannot label in the dark)
        fit_seeds = [seeds[i] for i in sorted([*train_i, *val_i])]
        by_env = []
        for name in fit_envs:
            env = OmegaConf.load(config_dir() / "env" / f"{name}.yaml")
            by_env.append(dict(zip(fit_seeds, simulated_sessions(cfg, fit_seeds, env=env), strict=True)))
        train_paths = [by_seed[seeds[i]] for by_seed in by_env for i in train_i]
        val_paths = [by_seed[seeds[i]] for by_seed in by_env for i in val_i]
    else:
        train_paths, val_paths = [paths[i] for i in train_i], [paths[i] for i in val_i]
    unique = list(dict.fromkeys([*paths, *train_paths, *val_paths]))
    with Progress() as bar:
        task = bar.add_task("DSP + teacher + labeler", total=len(unique))
        done = prepare_sessions(
            unique,
            prep_cfg,
            Path(str(cfg.cache_dir)).expanduser() / "prepared",
            workers=int(cfg.workers),
            on_done=lambda _p: bar.advance(task),
        )
    folder_of = dict(zip(unique, done, strict=True))
    prepared = [folder_of[p] for p in paths]
    classes = CameraTracks.load(prepared[0] / "camera_tracks.npz").classes
    pick = lambda fit, truth: [load_prepared(folder_of[p], truth) for p in fit]  # noqa: E731
    test = [load_prepared(prepared[i], True) for i in test_i]
    metrics: dict[str, float] = {}
    truth_cfg = cfg.copy()  # ground truth has no teacher probabilities: its student trains on hard labels
    truth_cfg.system.target = "hard"
    metrics.update(
        fit_and_test(
            cfg, _datamodule(cfg, pick(train_paths, False), pick(val_paths, False), test, classes), out, prefix="radar/"
        )
    )
    metrics.update(
        fit_and_test(
            truth_cfg,
            _datamodule(cfg, pick(train_paths, True), pick(val_paths, True), test, classes),
            out,
            prefix="radar_gt/",
        )
    )
    for k in curve_sizes:
        dm = _datamodule(cfg, pick(train_paths[:k], False), pick(val_paths, False), test, classes)
        curve = fit_and_test(cfg, dm, out, prefix=f"curve/{k}/")
        metrics[f"curve/{k}/test/acc"] = curve.get(f"curve/{k}/test/acc", 0.0)
    metrics.update(teacher_scores([prepared[i] for i in test_i], classes))
    camera = metrics["camera/test/acc"]
    radar = metrics.get("radar/test/acc", 0.0)
    metrics.update(
        {
            "test/camera_acc": camera,
            "test/radar_acc": radar,
            "test/radar_gt_acc": metrics.get("radar_gt/test/acc", 0.0),
            "test/similarity": 1.0 - abs(camera - radar),
            "test/radar_minus_camera": radar - camera,
            "sessions/train": float(len(train_paths)),
            "sessions/val": float(len(val_paths)),
            "sessions/test": float(len(test_i)),
        }
    )
    evals = [json.loads((p / "eval.json").read_text()) for p in prepared]
    for name, prefix in (("labels", "label"), ("labels_paper", "label_paper")):
        metrics.update(summarise_label_counts([e[name] for e in evals if name in e], prefix))
        offsets = [e[f"{name}_offset_s"] for e in evals if f"{name}_offset_s" in e]
        if cfg.label.estimate_offset and offsets:  # the residual clock offsets found and removed, s
            metrics[f"{prefix}/offset_s_mean"] = float(np.mean(offsets))
            metrics[f"{prefix}/offset_s_max_abs"] = float(np.max(np.abs(offsets)))
    if any(k.startswith("curve/") for k in metrics):
        from radteach.eval.figures import save_learning_curve

        save_learning_curve(metrics, len(train_paths), out / "learning_curve.png")
    print_table(metrics)
    return metrics


def print_table(metrics: dict[str, float]) -> None:
    keys = [
        "test/camera_acc",
        "test/radar_acc",
        "test/radar_gt_acc",
        "test/similarity",
        "test/radar_minus_camera",
        "label/assoc_precision",
        "label/assoc_recall",
        "label/label_acc",
        "label/coverage",
        "label/offset_s_mean",
        "label_paper/assoc_precision",
        "label_paper/label_acc",
    ]
    for k in keys:
        if k in metrics:
            print(f"{k:30s} {metrics[k]:8.4f}")
