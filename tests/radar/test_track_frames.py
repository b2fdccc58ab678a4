"""Track frames of a simulated walker: world positions near the true pelvis, points around the track,
the range-Doppler crop centred on the person's range, micro-Doppler columns of the frame."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.config import compose
from radteach.io.session import load_ground_truth, load_session
from radteach.radar.track_frames import TrackFrames, track_frames
from radteach.sim.skeleton import JOINT
from radteach.tasks.simulate import simulate

ONLY_WALKING = ["sim.activity_mix.running=0", "sim.activity_mix.falling=0", "sim.activity_mix.unknown=0"]


@pytest.fixture(scope="module")
def walker(tmp_path_factory):
    out = tmp_path_factory.mktemp("tf") / "walker"
    return simulate(
        compose("simulate", [f"out={out}", "sim.seed=4", "sim.duration_s=4", "sim.num_people=1", *ONLY_WALKING]),
        progress=False,
    )


@pytest.fixture(scope="module")
def frames(walker):
    s = load_session(walker)
    return s, track_frames(s.radar_cfg, s.radar_frames(), s.radar_times, s.calibration)


def test_tracks_follow_the_true_pelvis_in_world_coordinates(walker, frames):
    session, tf = frames
    gt = load_ground_truth(walker)
    assert len(tf) > 40
    idx = np.searchsorted(gt.t, tf.t).clip(0, len(gt.t) - 1)
    pelvis = gt.joints[idx, 0, JOINT["pelvis"], :2]
    assert np.median(np.hypot(tf.x - pelvis[:, 0], tf.y - pelvis[:, 1])) < 0.35


def test_points_rd_and_spec_are_consistent_with_the_track(frames):
    session, tf = frames
    cfg = session.radar_cfg
    with_points = np.flatnonzero(tf.num_points > 0)
    assert with_points.size > 20
    for row in with_points[::5]:
        p = tf.points_of(row)
        assert len(p) == tf.num_points[row]
        assert np.median(np.hypot(p[:, 0], p[:, 1])) < 0.6  # points around the track, relative coordinates
        assert np.all((p[:, 2] > -0.5) & (p[:, 2] < 2.5))  # heights above the floor
    assert tf.rd.shape[1:] == (cfg.num_loops, 16)
    # The person is the strongest moving return: the crop's strongest range bin is near its centre.
    rd = tf.rd[with_points].astype(np.float32)
    rd[:, cfg.num_loops // 2] = -np.inf  # ignore zero Doppler (clutter removed anyway)
    peak_range = np.argmax(rd.max(axis=1), axis=1)
    assert np.median(np.abs(peak_range - 8)) <= 3
    n = cfg.num_loops
    assert tf.spec.shape[1:] == ((n - 32) // 8 + 1, 64) and tf.spec_velocity.shape == (64,)


def test_save_and_load_round_trip(frames, tmp_path):
    _, tf = frames
    back = TrackFrames.load(tf.save(tmp_path / "tf.npz"))
    np.testing.assert_array_equal(back.points, tf.points)
    np.testing.assert_array_equal(back.track_id, tf.track_id)
    with pytest.raises(FileExistsError):
        tf.save(tmp_path / "tf.npz")
