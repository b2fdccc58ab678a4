"""Diagnoses of the default job (`train +exp=har_indoor`) on its cached, prepared sessions (ground truth only
to measure). The figures of paper_tables.md, session 12, come from these commands:

    python experiments/har_diagnosis.py errors RUN [radar|radar_gt]
        a finished run's test windows by distance from their centre to the person's nearest true activity
        change, with the accuracy of the run's best checkpoint in each band;
    python experiments/har_diagnosis.py causes CACHE ENV FIRST-LAST [overrides ...]
        the labeler's labeled rows by cause of error (no person near the radar track, another person's or
        nobody's camera track, right association), the teacher's labels shifted in time against the truth,
        and why rows with a true person stay unlabeled;
    python experiments/har_diagnosis.py relabel CACHE ENV FIRST-LAST [overrides ...]
        the labeler's metrics with other label settings (e.g. label.still=gate_both), re-run on the cached
        radar and camera tracks (DSP and teacher do not depend on label settings).

CACHE is the job's cache_dir, ENV a scene, overrides those of the job (e.g. teacher=all_scenes).
"""

from __future__ import annotations

import argparse
import glob
import json
from collections import Counter
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from radteach.camera.types import CameraTracks
from radteach.config import compose, to_settings
from radteach.eval.camera_truth import camera_truth, interpolate_joints
from radteach.eval.label_truth import PELVIS, camera_rows_person, summarise_label_counts
from radteach.io.session import load_ground_truth, load_session
from radteach.label.labeler import LabelSettings
from radteach.radar.track_frames import TrackFrames
from radteach.tasks.prepare_sessions import label_track_frames, measure_labels, prepared_folder


def prepared_sessions(cache: str, env: str, seeds: range, cfg) -> list[tuple[Path, Path]]:
    """(session, prepared folder) of each seed, as `har_indoor` with the job config ``cfg`` finds them."""
    job = OmegaConf.to_container(cfg, resolve=True)
    prep_cfg = {k: job[k] for k in ("radar", "teacher", "label")}
    out = []
    for s in seeds:
        found = glob.glob(f"{cache}/{env}_seed{s}_????????????")
        if not found:
            raise SystemExit(f"{cache}: no cached session {env}_seed{s}_*, expected the job's cache_dir")
        session = Path(found[0])
        prepared = prepared_folder(session.parent / "prepared", session, prep_cfg)
        if not prepared.is_dir():
            raise SystemExit(f"{prepared}: not prepared, expected a finished har_indoor run with these overrides")
        out.append((session, prepared))
    return out


def seed_range(text: str) -> range:
    lo, _, hi = text.partition("-")
    return range(int(lo), int(hi or lo) + 1)


def errors(run: Path, which: str) -> None:
    import torch
    from hydra.utils import instantiate

    from radteach.tasks import har_indoor as H

    cfg = OmegaConf.load(run / "config.yaml")
    s = cfg.sessions
    train_i, val_i, test_i = H.split_sessions(int(s.count), list(s.split), int(cfg.seed))
    seeds = range(int(s.first_seed), int(s.first_seed) + int(s.count))
    pairs = prepared_sessions(str(cfg.cache_dir), cfg.env.name, seeds, cfg)
    truth_labels = which == "radar_gt"
    load = lambda idx, truth: [H.load_prepared(pairs[i][1], truth) for i in idx]  # noqa: E731
    classes = CameraTracks.load(pairs[0][1] / "camera_tracks.npz").classes
    dm = H._datamodule(cfg, load(train_i, truth_labels), load(val_i, truth_labels), load(test_i, True), classes)
    dm.setup("fit")
    dm.setup("test")
    state = torch.load(run / which / "checkpoints" / "best.ckpt", weights_only=False, map_location="cpu")["state_dict"]
    model = instantiate(cfg.student, num_classes=dm.num_classes, in_features=dm.num_features)
    model.load_state_dict({k[len("ema.module.") :]: v for k, v in state.items() if k.startswith("ema.module.")})
    model.eval()
    with torch.no_grad():
        pred = torch.cat([model(b).argmax(-1) for b in dm.test_dataloader()]).numpy()
    ds = dm.test_set
    bands = [0.25, 0.5, 1.0, 1.5, np.inf]
    count, wrong = np.zeros(len(bands), int), np.zeros(len(bands), int)
    truth = [(load_ground_truth(pairs[i][0]), np.load(pairs[i][1] / "truth.npz")["person"]) for i in test_i]
    for i in range(len(ds)):
        s_i = int(ds.index[i][0])
        centre = ds.rows(i)[ds.window // 2]
        gt, row_person = truth[s_i]
        person = row_person[centre]
        tc = float(ds.sessions[s_i].frames.t[centre])
        ts = tc + np.arange(-1.5, 1.5001, 0.05)
        act = interpolate_joints(gt, ts)[1][:, int(np.flatnonzero(gt.person_id == person)[0])]
        change = ts[act != act[len(ts) // 2]]
        band = int(np.searchsorted(bands, np.min(np.abs(change - tc)) if change.size else np.inf, side="right"))
        band = min(band, len(bands) - 1)
        count[band] += 1
        wrong[band] += int(pred[i] != ds.labels[i])
    print(f"{run} {which}: test accuracy {np.mean(pred == ds.labels):.4f} on {len(ds)} windows")
    low = 0.0
    for b, n, e in zip(bands, count, wrong, strict=True):
        acc = 1 - e / max(n, 1)
        print(f"  centre {low:.2f}..{b:.2f} s from a change: {n:5d} windows, {e:4d} errors, accuracy {acc:.3f}")
        low = b


def causes(pairs: list[tuple[Path, Path]]) -> None:
    c: Counter = Counter()
    classes = None
    # truth x label of the labeled rows with a true person, of those of them with another person's camera track,
    # and truth x prediction of the teacher on its matched person-frames (eval.json)
    confusions = {k: np.zeros((4, 4), int) for k in ("labels", "labels, another person's camera track", "camera")}
    shifts = range(-6, 7)
    hit = {k: [0, 0] for k in shifts}
    for session_dir, prepared in pairs:
        session, gt = load_session(session_dir), load_ground_truth(session_dir)
        tracks = CameraTracks.load(prepared / "camera_tracks.npz")
        truth_cam = camera_truth(session, gt)
        cam_person = camera_rows_person(tracks, truth_cam)
        tf = TrackFrames.load(prepared / "track_frames.npz")
        lab, tr = np.load(prepared / "labels.npz"), np.load(prepared / "truth.npz")
        classes = tracks.classes
        teacher = json.loads((prepared / "eval.json").read_text())["teacher"]
        np.add.at(confusions["camera"], (np.array(teacher["act_true"]), np.array(teacher["act_pred"])), 1)
        joints, activity = interpolate_joints(gt, tf.t)
        d = np.linalg.norm(joints[:, :, PELVIS, :2] - np.column_stack([tf.x, tf.y])[:, None], axis=-1)
        d = np.where(np.isfinite(d), d, np.inf)
        dt = np.median(np.diff(session.camera_times))
        for i in range(len(tf)):
            person, act, label = tr["person"][i], tr["activity"][i], lab["label"][i]
            near = np.abs(tracks.t - tf.t[i]) <= dt
            if label < 0:  # unlabeled: is the person in a camera track, and paired with this radar track elsewhere?
                if act >= 0:
                    ids = set(tracks.track_id[near][cam_person[near] == person].tolist())
                    same_track = (tf.track_id == tf.track_id[i]) & (lab["label"] >= 0)
                    paired = same_track & np.isin(lab["camera_track"], list(ids))
                    c["unlabeled, true person: " + ("no camera track of them" if not ids else
                      "their camera track is paired with this radar track elsewhere" if paired.any() else
                      "their camera track is never paired with it")] += 1  # fmt: skip
                    if not ids:  # why the camera has no track of them: out of view, hidden, or missed
                        seen = (truth_cam.person_id == person) & (np.abs(truth_cam.t - tf.t[i]) <= dt)
                        c["  no camera track: outside the camera's view" if not seen.any() else
                          "  no camera track: hidden, or cut by the image edge" if truth_cam.ignore[seen].all() else
                          "  no camera track: in view, not tracked by the camera"] += 1  # fmt: skip
                continue
            c["labeled"] += 1
            if act >= 0:
                confusions["labels"][act, label] += 1
            rows = np.flatnonzero(tracks.track_id == lab["camera_track"][i])
            shown = cam_person[rows[np.argmin(np.abs(tracks.t[rows] - tf.t[i]))]]
            if person < 0:
                nearest = int(np.argmin(d[i])) if d.shape[1] else -1
                c["no person within 0.6 m"] += 1
                c["  ...with the nearest person's activity"] += int(nearest >= 0 and label == activity[i, nearest])
            elif shown != person:
                c["another person's camera track" if shown >= 0 else "a camera track on nobody"] += 1
                c["  ...labeled right anyway"] += int(label == act)
                if shown >= 0 and act >= 0:
                    confusions["labels, another person's camera track"][act, label] += 1
            else:
                c["right association"] += 1
                c["  ...labeled right"] += int(label == act)
        for tid in np.unique(tf.track_id):  # the labels shifted by k radar frames along each track
            rows = np.flatnonzero(tf.track_id == tid)
            rows = rows[np.argsort(tf.frame[rows])]
            f = tf.frame[rows] - tf.frame[rows].min()
            label_seq, truth_seq = np.full(f.max() + 1, -1), np.full(f.max() + 1, -1)
            label_seq[f], truth_seq[f] = lab["label"][rows], tr["activity"][rows]
            for k in shifts:
                a = np.arange(max(0, -k), len(truth_seq) - max(0, k))  # a + k stays inside the track
                ok = (truth_seq[a] >= 0) & (label_seq[a + k] >= 0)
                hit[k][0] += int((label_seq[a + k][ok] == truth_seq[a][ok]).sum())
                hit[k][1] += int(ok.sum())
    for k, v in c.items():
        print(f"{k:70s} {v:7d}  {v / max(c['labeled'], 1):.3f} of labeled rows")
    for name, m in confusions.items():
        print(f"{name}: rows true {list(classes)}, columns given; row shares")
        for i, row in enumerate(m):
            shares = " ".join(f"{v:.3f}" for v in row / max(row.sum(), 1))
            print(f"  {classes[i]:8s}", " ".join(f"{v:6d}" for v in row), " ", shares)
    print("label accuracy with the labels shifted by k radar frames:",
          " ".join(f"{k:+d}: {h / max(n, 1):.3f}" for k, (h, n) in hit.items()))  # fmt: skip


def relabel(pairs: list[tuple[Path, Path]], overrides: list[str], env: str) -> None:
    cfg = compose("train", ["+exp=har_indoor", f"env={env}", *overrides])
    settings = to_settings(LabelSettings, cfg.label, "label")
    counts, walking_as_unknown = [], 0
    for session_dir, prepared in pairs:
        session, gt = load_session(session_dir), load_ground_truth(session_dir)
        tf = TrackFrames.load(prepared / "track_frames.npz")
        tracks = CameraTracks.load(prepared / "camera_tracks.npz")
        rows, _ = label_track_frames(tf, tracks, settings, session.name)
        counts.append(measure_labels(session, gt, camera_truth(session, gt), tf, rows, tracks))
        act = np.load(prepared / "truth.npz")["activity"]
        walking, unknown = tracks.classes.index("walking"), tracks.classes.index("unknown")
        walking_as_unknown += int(np.sum((act == walking) & (rows["label"] == unknown)))
    summary = {"overrides": overrides, **summarise_label_counts(counts)}
    summary["walking rows labeled unknown"] = walking_as_unknown
    print(json.dumps(summary, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", choices=["errors", "causes", "relabel"])
    parser.add_argument("args", nargs="+")
    a = parser.parse_args()
    if a.command == "errors":
        errors(Path(a.args[0]), a.args[1] if len(a.args) > 1 else "radar")
        return
    cache, env, seeds, *overrides = a.args
    base = [o for o in overrides if not o.startswith("label.")]  # the folders were prepared with the default labeler
    cfg = compose("train", ["+exp=har_indoor", f"env={env}", *base])
    pairs = prepared_sessions(cache, env, seed_range(seeds), cfg)
    causes(pairs) if a.command == "causes" else relabel(pairs, overrides, env)


if __name__ == "__main__":
    main()
