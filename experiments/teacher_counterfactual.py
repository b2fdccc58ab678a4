"""Which of the teacher's inputs costs its activity accuracy? (experiments/teacher.md)

Runs the default teacher on simulated evaluation sessions, then re-classifies its own camera tracks with
parts of their rows (keypoints, arms, legs, boxes, floor positions) replaced by the truth of the person
each row matches (`radteach.eval.teacher_eval.match_tracks`, as `evaluate-teacher` matches). Ground
truth is read only here, to measure; the teacher never sees it.

    python experiments/teacher_counterfactual.py cache_dir=DIR 'seeds=[9000,9001]' [teacher.pose.weights=...]
"""

from __future__ import annotations

import sys

import numpy as np

from radteach.config import compose
from radteach.eval.activity_data import scored_keypoints
from radteach.eval.camera_truth import camera_truth
from radteach.eval.teacher_eval import match_tracks
from radteach.io.session import load_ground_truth, load_session
from radteach.tasks.common import build_teacher, simulated_sessions

PARTS = {"arms": [5, 6, 7, 8, 9, 10], "legs": [11, 12, 13, 14, 15, 16], "keypoints": list(range(17))}


def variants(tracks, truth, pairs) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(keypoints, boxes, ground) of every track row, with the named part replaced by the truth."""
    true_kp = scored_keypoints(truth.keypoints[pairs[:, 0]])
    out = {"as is": (tracks.keypoints, tracks.box, tracks.ground)}
    for name, cols in PARTS.items():
        kp = tracks.keypoints.copy()
        sub = kp[pairs[:, 1]]
        sub[:, cols] = true_kp[:, cols]
        kp[pairs[:, 1]] = sub
        out[f"true {name}"] = (kp, tracks.box, tracks.ground)
    box, ground = tracks.box.copy(), tracks.ground.copy()
    box[pairs[:, 1]] = truth.box[pairs[:, 0]]
    ground[pairs[:, 1]] = truth.ground[pairs[:, 0]]
    out["true boxes"] = (tracks.keypoints, box, tracks.ground)
    out["true floor positions"] = (tracks.keypoints, tracks.box, ground)
    out["all true"] = (out["true keypoints"][0], box, ground)
    return out


def main(overrides: list[str]) -> None:
    cfg = compose("evaluate_teacher", overrides)
    teacher = build_teacher(cfg.teacher)
    confusion: dict[str, np.ndarray] = {}
    for path in simulated_sessions(cfg, list(cfg.seeds), progress=False):
        session = load_session(path)
        truth = camera_truth(session, load_ground_truth(session))
        tracks = teacher.run(session)
        pairs = match_tracks(tracks, truth)
        for name, (kp, box, ground) in variants(tracks, truth, pairs).items():
            pred = np.zeros(len(tracks.t), dtype=np.int64)
            for track in np.unique(tracks.track_id):
                r = np.flatnonzero(tracks.track_id == track)
                r = r[np.argsort(tracks.t[r], kind="stable")]
                pred[r] = teacher.activity.classify(kp[r], box[r], ground[r], tracks.t[r]).argmax(axis=1)
            c = confusion.setdefault(name, np.zeros((len(tracks.classes),) * 2, dtype=np.int64))
            np.add.at(c, (truth.activity[pairs[:, 0]], pred[pairs[:, 1]]), 1)
    classes = teacher.activity.classes
    print(f"{'input':22s} {'activity':>8s} " + " ".join(f"{c:>8s}" for c in classes))
    for name, c in confusion.items():
        recall = np.diag(c) / np.maximum(c.sum(axis=1), 1)
        print(f"{name:22s} {np.trace(c) / c.sum():8.3f} " + " ".join(f"{x:8.3f}" for x in recall))


if __name__ == "__main__":
    main(sys.argv[1:])
