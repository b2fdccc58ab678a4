"""`radteach label session=DIR out=DIR`: label a session's radar tracks with the camera teacher.

Writes into the new folder ``out`` (format: data_schema/labeled.md): ``track_frames.npz`` (radar
track frames with their points, range-Doppler and micro-Doppler crops), ``camera_tracks.npz``,
``labels.npz`` (one row per track frame: label, probabilities, confidence, camera track, r),
``associations.npz``, ``summary.json``, ``association.png`` (tracks from above with the pairs) and
``alignment.png`` (one radar track aligned to the camera's times). For a simulated session it also
writes ``metrics.json`` with ``label/assoc_precision``, ``label/assoc_recall``, ``label/label_acc`` and
``label/coverage`` against the ground truth (which nothing else in the run reads).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from radteach.config import compose, to_settings
from radteach.errors import ConfigError
from radteach.io.folders import new_folder


def label_session(cfg: DictConfig, progress: bool = True) -> dict[str, float]:
    """The task function: composed config in, summary (and metrics for simulated sessions) out."""
    from rich.progress import Progress

    from radteach.eval.label_plots import plot_alignment, plot_association
    from radteach.io.session import load_session
    from radteach.label.align import RadarTracks
    from radteach.label.labeler import Labeler, LabelSettings
    from radteach.radar.pipeline import RadarSettings
    from radteach.radar.track_frames import track_frames
    from radteach.tasks.common import build_teacher
    from radteach.tasks.prepare_sessions import _labels_on_rows

    if cfg.get("threads"):
        torch.set_num_threads(int(cfg.threads))
    for key in ("session", "out"):
        if OmegaConf.is_missing(cfg, key):
            raise ConfigError(f"{key} is missing, expected {key}=DIR")
    session = load_session(str(cfg.session))
    out = new_folder(Path(str(cfg.out)), label="out=", force=False, create=True)
    teacher = build_teacher(cfg.teacher)
    with Progress(disable=not progress) as bar:
        task = bar.add_task("radar DSP", total=session.num_radar_frames)
        tf = track_frames(
            session.radar_cfg,
            session.radar_frames(),
            session.radar_times,
            session.calibration,
            to_settings(RadarSettings, cfg.radar, "radar"),
            on_frame=lambda n: bar.update(task, completed=n),
        )
        task = bar.add_task("camera teacher", total=session.num_camera_frames)
        camera = teacher.run(session, progress=lambda done, total: bar.update(task, completed=done))
    radar = RadarTracks.from_columns(tf.columns(), where=session.name)
    labeled = Labeler(to_settings(LabelSettings, cfg.label, "label")).run(radar, camera, where=session.name)
    rows = _labels_on_rows(labeled, tf)
    tf.save(out / "track_frames.npz")
    camera.save(out / "camera_tracks.npz")
    np.savez_compressed(out / "labels.npz", **rows)
    np.savez_compressed(out / "associations.npz", **labeled.associations.to_columns())
    plot_association(radar, camera, labeled.associations, out / "association.png", title=session.name)
    if len(labeled.associations):
        k = int(np.argmax(labeled.associations.num_frames))
        plot_alignment(
            radar,
            camera,
            int(labeled.associations.radar_track_id[k]),
            int(labeled.associations.camera_track_id[k]),
            out / "alignment.png",
            labeled.offset_s,
        )
    summary = {
        "session": session.name,
        "radar_track_frames": len(tf),
        "radar_tracks": int(np.unique(tf.track_id).size),
        "camera_rows": len(camera),
        "camera_tracks": int(camera.track_ids().size),
        "labeled_rows": int((rows["label"] >= 0).sum()),
        "offset_s": float(labeled.offset_s),
        "classes": list(camera.classes),
        "label_counts": np.bincount(rows["label"][rows["label"] >= 0], minlength=len(camera.classes)).tolist(),
        "config": OmegaConf.to_container(cfg, resolve=True),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    metrics: dict[str, float] = {"label/offset_s": float(labeled.offset_s)} if cfg.label.estimate_offset else {}
    if session.simulated:
        from radteach.eval.camera_truth import camera_truth
        from radteach.eval.label_truth import label_metrics, summarise_label_counts
        from radteach.io.session import load_ground_truth

        gt = load_ground_truth(session)
        counts = label_metrics(
            session,
            gt,
            tf.t,
            tf.frame,
            np.column_stack([tf.x, tf.y]),
            rows["label"] >= 0,
            rows["label"],
            rows["camera_track"],
            camera,
            camera_truth(session, gt),
        )
        metrics.update(summarise_label_counts([counts]))
    if metrics:
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True))
    if progress:
        print(f"{summary['labeled_rows']} of {len(tf)} radar track frames labeled -> {out}")
        if cfg.label.estimate_offset:
            print(f"residual clock offset (camera - radar) {labeled.offset_s:+.3f} s, estimated and removed")
        for k, v in metrics.items():
            print(f"{k:28s} {v:.4f}")
    return {"labeled_rows": float(summary["labeled_rows"]), **metrics}


def main(argv: list[str]) -> int:
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__.strip())
        return 0
    label_session(compose("label_session", argv))
    return 0
