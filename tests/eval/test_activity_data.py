"""Activity sequences from the simulator's truth (radteach.eval.activity_data): the kinematics-only truth is
the written session's truth, people are split into runs of frames, visibility becomes a score, and the
per-frame accuracy counts what it should."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.camera.types import CameraTracks
from radteach.config import compose, to_settings
from radteach.eval.activity_data import (
    VISIBILITY_SCORE,
    evaluate_activity,
    kinematic_truth,
    sequences_from_sessions,
    sequences_from_tracks,
    sequences_from_truth,
)
from radteach.eval.camera_truth import CameraTruth
from radteach.sim.settings import EnvSettings, SimSettings
from radteach.tasks.simulate import simulate


@pytest.mark.slow  # simulates (and writes) a short session: radar clutter and the rendered background cost seconds
def test_kinematic_truth_is_the_written_sessions_truth(tmp_path):
    overrides = ["sim.seed=31", "sim.duration_s=0.6", "sim.num_people=2"]
    cfg = compose("simulate", [f"out={tmp_path / 's'}", *overrides])
    path = simulate(cfg, progress=False)
    written = sequences_from_sessions([path], min_frames=1, drop_ignored=False)
    truth, calib = kinematic_truth(to_settings(SimSettings, cfg.sim, "sim"), to_settings(EnvSettings, cfg.env, "env"))
    planned = sequences_from_truth(truth, calib, min_frames=1, drop_ignored=False)
    assert len(written) == len(planned) >= 1
    for a, b in zip(written, planned, strict=True):
        np.testing.assert_array_equal(a.keypoints, b.keypoints)
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_allclose(a.times, b.times)
        np.testing.assert_allclose(a.ground, b.ground)


def _truth(frames: list[int], pids: list[int], ignore: list[bool] | None = None) -> CameraTruth:
    n = len(frames)
    kp = np.zeros((n, 17, 3), np.float32)
    kp[..., 0], kp[..., 1] = 50.0, 80.0
    kp[:, :, 2] = np.tile(np.array([0, 1, 2] * 5 + [2, 2]), (n, 1))
    return CameraTruth(
        frame=np.array(frames),
        t=np.array(frames) / 15.0,
        person_id=np.array(pids),
        box=np.tile(np.array([40, 20, 60, 140], np.float32), (n, 1)),
        keypoints=kp,
        activity=np.array([i % 4 for i in range(n)]),
        ground=np.zeros((n, 2)),
        visible_px=np.full(n, 500),
        ignore=np.array(ignore if ignore is not None else [False] * n),
        activities=("walking", "running", "falling", "unknown"),
    )


def test_people_are_split_into_runs_of_frames_and_visibility_becomes_a_score():
    frames = [0, 1, 2, 3, 4, 5, 20, 21, 22, 23, 24, 0, 1, 2, 3, 5, 6]
    pids = [1] * 11 + [2] * 6
    ignore = [False] * 17
    ignore[2] = True  # a gap of one frame for person 1: still one run (max_gap 3)
    seqs = sequences_from_truth(_truth(frames, pids, ignore), None, "s", max_gap=3, min_frames=4)
    lengths = sorted(len(s) for s in seqs)
    assert lengths == [5, 5, 6]  # person 1: frames 0-5 minus the ignored one, then 20-24; person 2: one run
    assert all(s.ground is None for s in seqs)
    np.testing.assert_allclose(seqs[0].keypoints[0, :3, 2], VISIBILITY_SCORE)
    short = sequences_from_truth(_truth(frames, pids, ignore), None, "s", max_gap=3, min_frames=6)
    assert [len(s) for s in short] == [6]


class _Oracle:
    """Predicts the right class except on every fifth frame, where it says class 0."""

    classes = ("walking", "running", "falling", "unknown")

    def __init__(self, labels):
        self.labels = labels

    def classify(self, keypoints, boxes, ground, times):
        y = self.labels[: len(keypoints)].copy()
        y[::5] = 0
        return np.eye(4, dtype=np.float32)[y]


def test_teacher_tracks_are_labelled_frame_by_frame_from_the_person_their_box_matches():
    # Two people side by side for 8 frames: person 1 walks (box at x 40..60), person 2 falls (x 200..220).
    frames = list(range(8)) * 2
    truth = _truth(frames, [1] * 8 + [2] * 8)
    truth.activity = np.array([0] * 8 + [2] * 8)
    truth.box[8:] += np.array([160, 0, 160, 0], np.float32)
    # Track 1 follows person 1, then switches to person 2 at frame 5, and its frame 3 box hits nobody;
    # track 2 has only 2 frames on a person (dropped with min_labelled=3).
    box1 = np.tile(np.array([40, 20, 60, 140], np.float32), (8, 1))
    box1[5:] += np.array([160, 0, 160, 0], np.float32)
    box1[3] = [400, 20, 420, 140]
    box2 = np.tile(np.array([200, 20, 220, 140], np.float32), (2, 1))
    n = 10
    tracks = CameraTracks(
        t=np.r_[np.arange(8), [0, 1]] / 15.0, frame=np.r_[np.arange(8), [0, 1]], track_id=np.r_[[1] * 8, [2, 2]],
        box=np.vstack([box1, box2]), score=np.ones(n, np.float32), keypoints=np.full((n, 17, 3), 0.5, np.float32),
        ground=np.zeros((n, 2)), activity_prob=np.full((n, 4), 0.25, np.float32),
    )  # fmt: skip
    seqs = sequences_from_tracks(tracks, truth, "s", min_labelled=3)
    assert [s.name for s in seqs] == ["s:track1"]
    np.testing.assert_array_equal(seqs[0].labels, [0, 0, 0, -1, 0, 2, 2, 2])
    np.testing.assert_array_equal(seqs[0].boxes, box1)  # the teacher's own inputs, not the truth's


def test_accuracy_and_confusion_count_person_frames():
    frames = list(range(20))
    seqs = sequences_from_truth(_truth(frames, [1] * 20), None, "s")
    labels = seqs[0].labels
    scores = evaluate_activity(_Oracle(labels), seqs)
    wrong = sum(1 for i in range(0, 20, 5) if labels[i] != 0)
    assert scores.frames == 20
    assert scores.accuracy == (20 - wrong) / 20
    said_walking = {0, 5, 10, 15} | {i for i in range(20) if labels[i] == 0}
    assert scores.confusion.sum() == 20 and scores.confusion[:, 0].sum() == len(said_walking)
    assert scores.per_class["running"] == 0.8  # running frames 1, 5, 9, 13, 17; frame 5 is said walking
