"""Which of the teacher's inputs spoils its activity? A diagnosis on prepared sessions (ground truth only measures).

    python experiments/teacher_input_swap.py /tmp/lead/c4 outdoor_far 0-19 [--weights teacher_all_activity.pt]

For each simulated session ``<cache>/<env>_seed<k>_*`` with a prepared folder (``<cache>/prepared``, whose
``camera_tracks.npz`` the teacher wrote), the teacher's camera tracks are matched to the truth frame by frame
(IoU ≥ 0.5) and every track is classified by ``--weights`` as the teacher does. Two figures:
- accuracy per true box height (px) on all matched frames;
- on the tracks matched on at least 80 % of their frames (those frames only, re-classified), the accuracy
  with the teacher's inputs, with the true keypoints in place of the pose network's, and with the true
  floor positions in place of the tracker's.

`teacher_counterfactual.py` asks the same question by running the teacher anew on evaluation sessions and
swapping inputs inside whole tracks; this one reads the tracks a run already prepared (any cached scene,
no teacher run) and adds the breakdown by box height.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from radteach.camera.activity import ActivityClassifier
from radteach.camera.calib import person_ground_positions
from radteach.camera.types import CameraTracks
from radteach.eval.activity_data import scored_keypoints
from radteach.eval.camera_truth import camera_truth
from radteach.eval.teacher_eval import match_tracks
from radteach.io.session import load_ground_truth, load_session

HEIGHTS = (0, 30, 40, 50, 70, 100, 200, 10_000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cache", type=Path)
    parser.add_argument("env")
    parser.add_argument("seeds", help="e.g. 0-19")
    parser.add_argument("--weights", default="teacher_all_activity.pt", help="the activity network to re-classify with")
    args = parser.parse_args()
    lo, _, hi = args.seeds.partition("-")
    clf = ActivityClassifier(args.weights)
    by_height: list[tuple[float, int, int]] = []
    swapped: dict[str, list[np.ndarray]] = {"teacher inputs": [], "true keypoints": [], "true floor": []}
    truths: list[np.ndarray] = []
    for seed in range(int(lo), int(hi or lo) + 1):
        sessions = [d for d in args.cache.glob(f"{args.env}_seed{seed}_*") if (d / "session.json").exists()]
        prepared = sorted((args.cache / "prepared").glob(f"{args.env}_seed{seed}_*"))
        if not sessions or not prepared:
            continue
        session = load_session(sessions[0])
        truth = camera_truth(session, load_ground_truth(session))
        tracks = CameraTracks.load(prepared[0] / "camera_tracks.npz")
        own = np.zeros(len(tracks), np.int64)
        for tid in tracks.track_ids():
            r = np.flatnonzero(tracks.track_id == tid)
            own[r] = clf.classify(tracks.keypoints[r], tracks.box[r], tracks.ground[r], tracks.t[r]).argmax(1)
        pairs = match_tracks(tracks, truth)
        by_height += [(truth.box[r, 3] - truth.box[r, 1], truth.activity[r], own[c]) for r, c in pairs]
        matched = dict((int(c), int(r)) for r, c in pairs)
        for tid in tracks.track_ids():
            rows = np.flatnonzero(tracks.track_id == tid)
            keep = np.array([r in matched for r in rows])
            if keep.sum() < max(8, 0.8 * len(rows)):
                continue
            rows = rows[keep]
            true_rows = np.array([matched[r] for r in rows])
            kp = scored_keypoints(truth.keypoints[true_rows])
            floor = person_ground_positions(session.calibration, truth.box[true_rows], kp)
            t, box, own_kp, own_floor = tracks.t[rows], tracks.box[rows], tracks.keypoints[rows], tracks.ground[rows]
            truths.append(truth.activity[true_rows])
            swapped["teacher inputs"].append(clf.classify(own_kp, box, own_floor, t).argmax(1))
            swapped["true keypoints"].append(clf.classify(kp, box, own_floor, t).argmax(1))
            swapped["true floor"].append(clf.classify(own_kp, box, floor, t).argmax(1))
    h, y, p = (np.array(v) for v in zip(*by_height, strict=True))
    print(f"{args.env}: activity {np.mean(y == p):.3f} on {len(y)} matched person-frames")
    for a, b in zip(HEIGHTS[:-1], HEIGHTS[1:], strict=True):
        m = (h >= a) & (h < b)
        if m.any():
            walking = m & (y == 0)
            as_falling = np.mean(p[walking] == 2) if walking.any() else float("nan")
            print(f"  box {a}-{b} px: {m.sum():5d} frames, accuracy {np.mean(y[m] == p[m]):.3f}, "
                  f"walking read as falling {as_falling:.3f}")  # fmt: skip
    y = np.concatenate(truths)
    for name, preds in swapped.items():
        pred = np.concatenate(preds)
        recall = [np.mean(pred[y == k] == k) if (y == k).any() else float("nan") for k in range(len(clf.classes))]
        print(f"  well-matched tracks, {name:14s}: accuracy {np.mean(pred == y):.3f}, recall "
              + " ".join(f"{c} {r:.2f}" for c, r in zip(clf.classes, recall, strict=True)))  # fmt: skip


if __name__ == "__main__":
    main()
