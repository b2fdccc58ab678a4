"""Per session, everything the camera-labeled radar experiments need, computed once and cached.

For one session folder (`prepare_session`):

1. radar: `radar.track_frames` (DSP, world-frame tracks, cluster points, range-Doppler and
   micro-Doppler crops) → ``track_frames.npz``;
2. camera: the teacher (`camera.Teacher`) → ``camera_tracks.npz``;
3. labeler: `label.Labeler` with the configured assignment and with the paper's rule →
   ``labels.npz`` / ``labels_paper.npz``, one row per track-frame row (label −1 where unlabeled);
4. measuring only, for simulated sessions: the ground-truth activity of each track-frame row
   (``truth.npz``), the teacher's per-person-frame activity predictions against the truth, and the
   labeler's counts (``eval.json``). None of the steps above reads these.

The cache key hashes the session folder's name (which carries the simulator's settings hash), the
radar, teacher and label configs and the teacher's weights files, so a changed setting recomputes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from radteach.cache_key import settings_key
from radteach.tasks.session_cache import compute_missing, writing

_TEACHERS: dict[str, Any] = {}  # per worker process: the teacher built once per config


def _weights_digest(teacher_cfg: dict) -> str:
    from radteach.models.weights import resolve_weights

    h = hashlib.sha256()
    for part in ("detector", "pose", "activity"):
        w = teacher_cfg.get(part, {}).get("weights")
        if w:
            p = resolve_weights(w)
            h.update(p.read_bytes() if p.is_file() else str(p).encode())
    return h.hexdigest()


# An option added after prepared folders existed stays out of the key at the value that leaves the output as
# it was, so the folders prepared before it keep their names (`radteach.cache_key`).
_NEUTRAL_LATER_OPTIONS = {"label": {"extend_s": 0.0}}


def prepare_key(session: Path, cfg: dict) -> str:
    """12 hex digits of the SHA-256 of the session's name, the stage settings and the teacher's weights."""
    settings = {
        "session": session.name,
        "radar": cfg["radar"],
        "teacher": cfg["teacher"],
        "label": cfg["label"],
        "weights": _weights_digest(cfg["teacher"]),
        "version": 1,
    }
    return settings_key(settings, _NEUTRAL_LATER_OPTIONS)


def _empty_rows(n: int, c: int) -> dict[str, np.ndarray]:
    return {
        "label": np.full(n, -1, np.int64),
        "prob": np.zeros((n, c), np.float32),
        "confidence": np.zeros(n, np.float32),
        "camera_track": np.full(n, -1, np.int64),
        "r": np.zeros(n, np.float32),
    }


def _labels_on_rows(labeled, tf) -> dict[str, np.ndarray]:
    """LabeledSet rows → arrays aligned with the TrackFrames rows (label −1 where unlabeled)."""
    out = _empty_rows(len(tf), len(labeled.classes))
    index = {(int(k), int(f)): i for i, (k, f) in enumerate(zip(tf.track_id, tf.frame, strict=True))}
    for j, (k, f) in enumerate(zip(labeled.track_id, labeled.frame, strict=True)):
        i = index.get((int(k), int(f)))
        if i is None:
            continue
        out["label"][i] = labeled.label[j]
        out["prob"][i] = labeled.prob[j]
        out["confidence"][i] = labeled.confidence[j]
        out["camera_track"][i] = labeled.camera_track_id[j]
        out["r"][i] = labeled.r[j]
    return out


def label_track_frames(tf, tracks, settings, where: str) -> tuple[dict[str, np.ndarray], float | None]:
    """The labeler on a session's radar track frames and camera tracks: (rows aligned with ``tf``, the
    residual clock offset it removed, s); every row unlabeled and no offset when either side is empty."""
    from radteach.label.align import RadarTracks
    from radteach.label.labeler import Labeler

    radar = RadarTracks.from_columns(tf.columns(), where=where)
    if not (len(radar) and len(tracks)):
        return _empty_rows(len(tf), len(tracks.classes)), None
    labeled = Labeler(settings).run(radar, tracks, where=where)
    return _labels_on_rows(labeled, tf), float(labeled.offset_s)


def measure_labels(session, gt, truth, tf, rows: dict[str, np.ndarray], tracks) -> dict[str, float]:
    """`eval.label_truth.label_metrics` counts of labelled rows against the ground truth."""
    from radteach.eval.label_truth import label_metrics

    xy = np.column_stack([tf.x, tf.y])
    return label_metrics(session, gt, tf.t, tf.frame, xy, rows["label"] >= 0, rows["label"], rows["camera_track"],
                         tracks, truth)  # fmt: skip


def prepare_session(session_path: str, cfg: dict, out_path: str) -> str:
    """Do steps 1–4 of the module docstring for one session into the new folder ``out_path``."""
    import cv2
    import torch

    from radteach.config import to_settings
    from radteach.eval.camera_truth import camera_truth
    from radteach.eval.label_truth import radar_rows_truth
    from radteach.eval.teacher_eval import evaluate_session
    from radteach.io.session import load_ground_truth, load_session
    from radteach.label.labeler import LabelSettings
    from radteach.radar.pipeline import RadarSettings
    from radteach.radar.track_frames import track_frames

    torch.set_num_threads(int(cfg.get("threads_per_worker") or 1))
    cv2.setNumThreads(1)
    out = Path(out_path)
    with writing(out) as partial:
        session = load_session(session_path)

        tf = track_frames(
            session.radar_cfg,
            session.radar_frames(),
            session.radar_times,
            session.calibration,
            to_settings(RadarSettings, cfg["radar"], "radar"),
        )
        tf.save(partial / "track_frames.npz")

        teacher = cached_teacher(cfg["teacher"])
        gt = load_ground_truth(session) if session.simulated else None
        truth = camera_truth(session, gt) if gt is not None else None
        if truth is not None:
            teacher_result, tracks = evaluate_session(teacher, session, truth)
        else:
            teacher_result, tracks = None, teacher.run(session)
        tracks.save(partial / "camera_tracks.npz")

        settings = to_settings(LabelSettings, cfg["label"], "label")
        evaluation: dict[str, Any] = {"session": session.name}
        for name, assign in (("labels", settings.assign), ("labels_paper", "paper")):
            rows, offset_s = label_track_frames(tf, tracks, dataclasses.replace(settings, assign=assign), session.name)
            if offset_s is not None:
                evaluation[f"{name}_offset_s"] = offset_s
            np.savez_compressed(partial / f"{name}.npz", **rows)
            if gt is not None:
                evaluation[name] = measure_labels(session, gt, truth, tf, rows, tracks)
        if gt is not None:
            person, activity = radar_rows_truth(tf.t, np.column_stack([tf.x, tf.y]), gt)
            np.savez_compressed(partial / "truth.npz", person=person, activity=activity)
            evaluation["teacher"] = {
                "act_pred": teacher_result.act_pred,
                "act_true": teacher_result.act_true,
                "person_frames": teacher_result.truth_people_frames,
            }
        (partial / "eval.json").write_text(json.dumps(evaluation))
    return out_path


def check_settings(cfg: dict) -> None:
    """Build ``cfg``'s radar, label and teacher settings (the teacher's weights included) once, so that a wrong
    value is a `ConfigError` before any session is simulated or prepared."""

    from radteach.config import to_settings
    from radteach.label.labeler import LabelSettings
    from radteach.radar.pipeline import RadarSettings

    to_settings(RadarSettings, cfg["radar"], "radar")
    to_settings(LabelSettings, cfg["label"], "label")
    cached_teacher(cfg["teacher"])  # kept: the sessions prepared in this process (or forked from it) use it


def cached_teacher(teacher_cfg: dict):
    """The camera teacher of ``teacher_cfg``, built once per process and config."""
    from omegaconf import OmegaConf

    from radteach.tasks.common import build_teacher

    key = json.dumps(teacher_cfg, sort_keys=True)
    if key not in _TEACHERS:
        _TEACHERS[key] = build_teacher(OmegaConf.create(teacher_cfg))
    return _TEACHERS[key]


def prepared_folder(cache_dir: Path, session: Path, cfg: dict) -> Path:
    """``session``'s prepared folder for ``cfg`` (its ``radar``, ``teacher``, ``label``) in ``cache_dir``."""
    return Path(cache_dir) / f"{Path(session).name}_{prepare_key(Path(session), cfg)}"


def prepare_sessions(
    sessions: Sequence[Path],
    cfg: dict,
    cache_dir: Path,
    workers: int = 1,
    on_done: Callable[[Path], None] | None = None,
) -> list[Path]:
    """Prepared folders for ``sessions`` (in order), computing the missing ones in ``workers`` processes."""
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    outs = [prepared_folder(cache_dir, Path(s), cfg) for s in sessions]
    compute_missing(prepare_session, sessions, cfg, outs, "eval.json", workers, on_done)
    return outs
