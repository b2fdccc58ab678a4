"""GroundTracker: stable ids for people on the floor, distance-dependent camera noise, NaN rows."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.camera.track import GroundTracker, GroundTrackerSettings
from radteach.errors import ConfigError

FPS = 15.0
CAMERA_XY = (1.5, -1.0)  # off the X's axis of symmetry: one person is nearer


def crossing_paths(frames: int = 75) -> np.ndarray:
    """Two people walking an X at about 1.4 m/s for 5 s, crossing at (0, 4): [frames, 2 people, 2]."""
    s = np.linspace(0.0, 1.0, frames)[:, None]
    a = np.array([-3.0, 2.0]) + s * np.array([6.0, 4.0])
    b = np.array([3.0, 2.0]) + s * np.array([-6.0, 4.0])
    return np.stack([a, b], axis=1)


def run(tracker, frames, rng, noise=0.08, occluded=None) -> np.ndarray:
    """Feed the frames (detections shuffled); ids per frame and person [frames, people] (−1 unseen)."""
    out = np.full(frames.shape[:2], -1, np.int64)
    for k, people in enumerate(frames):
        seen = [p for p in range(people.shape[0]) if not (occluded is not None and occluded[k, p])]
        order = rng.permutation(np.array(seen, np.int64))
        xy = people[order] + rng.normal(0.0, noise, (len(order), 2))
        ids = tracker.update(k / FPS, xy)
        assert ids.dtype == np.int64 and ids.shape == (len(order),)
        out[k, order] = ids
    return out


@pytest.mark.parametrize("seed", range(6))
def test_two_people_crossing_keep_their_ids(seed):
    rng = np.random.default_rng(seed)
    frames = crossing_paths()
    ids = run(GroundTracker(camera_xy=CAMERA_XY), frames, rng)
    # Tentative for two frames (3 of 5), then one id per person throughout. Only while the two are
    # closer than the noise of their difference (0.08 m · √2 per axis, here within 0.4 m: about
    # three frames) may the detections' ids swap: their positions cannot tell who is who.
    assert (ids[:2] == 0).all()
    first = ids[2]
    assert first[0] != first[1] and min(first) >= 1
    apart = np.linalg.norm(frames[:, 0] - frames[:, 1], axis=-1) > 0.4
    assert (ids[2:][apart[2:]] == first).all()
    assert (~apart).sum() <= 5


@pytest.mark.parametrize("seed", range(4))
def test_crossing_with_the_farther_person_hidden_keeps_the_ids(seed):
    # Seen from the camera, the farther person disappears behind the nearer one while they pass.
    frames = crossing_paths()
    dist = np.linalg.norm(frames - np.array(CAMERA_XY), axis=-1)
    close = np.linalg.norm(frames[:, 0] - frames[:, 1], axis=-1) < 0.6
    occluded = close[:, None] & (dist == dist.max(axis=1, keepdims=True))
    assert 2 <= occluded.sum() <= 10
    ids = run(GroundTracker(camera_xy=CAMERA_XY), frames, np.random.default_rng(seed), occluded=occluded)
    first = ids[2]
    assert first[0] != first[1] and min(first) >= 1
    # While one is hidden, the lone detection may go to either of the two nearby tracks; before and
    # after, both tracks have survived and each person has kept its id.
    seen = ~close[2:, None] & (ids[2:] >= 0)
    assert (ids[2:] == first)[seen].all()


def walk(frames: int) -> np.ndarray:
    s = np.arange(frames)[:, None] / FPS
    return (np.array([-2.0, 3.0]) + s * np.array([1.0, 0.3]))[:, None, :]


def test_a_gap_shorter_than_max_misses_keeps_the_id_a_longer_one_does_not():
    rng = np.random.default_rng(5)
    frames = walk(60)
    for gap, same in ((10, True), (14, True), (16, False)):
        occluded = np.zeros((60, 1), bool)
        occluded[20 : 20 + gap] = True
        ids = run(GroundTracker(camera_xy=CAMERA_XY), frames, rng, noise=0.05, occluded=occluded)[:, 0]
        after = ids[20 + gap :]
        assert set(ids[2:20]) == {1}
        if same:
            assert set(after) == {1}, gap
        else:  # deleted at the 15th miss; the person comes back as a new track, tentative for two frames
            assert list(after[:2]) == [0, 0] and set(after[2:]) == {2}, gap


def test_nan_rows_get_id_zero_and_do_not_disturb_the_track():
    rng = np.random.default_rng(6)
    tracker = GroundTracker(camera_xy=CAMERA_XY)
    frames = walk(30)[:, 0]
    for k, p in enumerate(frames):
        xy = np.array([[np.nan, np.nan], p + rng.normal(0, 0.05, 2), [np.nan, 1.0]])
        ids = tracker.update(k / FPS, xy)
        assert ids[0] == 0 and ids[2] == 0
        assert ids[1] == (1 if k >= 2 else 0)
        if k >= 2:
            assert np.isnan(tracker.filtered_xy[[0, 2]]).all()
            assert np.linalg.norm(tracker.filtered_xy[1] - p) < 0.15
    assert tracker.update(30 / FPS, np.full((2, 2), np.nan)).tolist() == [0, 0]  # a frame of NaN only: a miss
    assert tracker.update(31 / FPS, np.zeros((0, 2))).shape == (0,)
    assert [track.misses for track in tracker.tracker.tracks] == [2]
    tracker.reset()
    assert tracker.tracker.tracks == [] and tracker.update(0.0, [[1.0, 1.0]]).tolist() == [0]


def test_noise_grows_with_distance_along_the_line_of_sight():
    s = GroundTrackerSettings(measurement_noise=0.1, range_noise_per_m=0.03, lateral_noise_per_m=0.01)
    tracker = GroundTracker(s, camera_xy=(1.0, 1.0))
    R = tracker.measurement_cov(np.array([[4.0, 5.0], [1.0, 1.0]]))  # 5 m away along (0.6, 0.8); at the camera
    e, n = np.array([0.6, 0.8]), np.array([-0.8, 0.6])
    np.testing.assert_allclose(R[0] @ e, (0.1 + 0.03 * 5) ** 2 * e, atol=1e-12)
    np.testing.assert_allclose(R[0] @ n, (0.1 + 0.01 * 5) ** 2 * n, atol=1e-12)
    np.testing.assert_allclose(R[1], 0.01 * np.eye(2), atol=1e-12)
    np.testing.assert_allclose(GroundTracker(s).measurement_cov(np.array([[4.0, 5.0]]))[0], 0.01 * np.eye(2))


def test_kalman_update_with_the_distance_dependent_covariance_matches_a_hand_computation():
    q, v0, dt = 0.7, 1.2, 1.0 / FPS
    s = GroundTrackerSettings(process_noise=q, initial_velocity_std=v0)
    tracker = GroundTracker(s, camera_xy=(0.0, 0.0))
    z0, z1 = np.array([3.0, 4.0]), np.array([3.1, 4.3])
    tracker.update(0.0, [z0])
    tracker.update(dt, [z1])

    # By hand: birth x = [z0, 0], P = diag(R(z0), v0² I); predict; update with R(z1).
    def R(z):
        r = np.linalg.norm(z)
        e = z / r
        return (0.1 + 0.03 * r) ** 2 * np.outer(e, e) + (0.1 + 0.01 * r) ** 2 * (np.eye(2) - np.outer(e, e))

    P = np.zeros((4, 4))
    P[:2, :2], P[2:, 2:] = R(z0), v0**2 * np.eye(2)
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    Q = q * np.kron([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]], np.eye(2))
    x = F @ np.r_[z0, 0.0, 0.0]
    P = F @ P @ F.T + Q
    H = np.eye(2, 4)
    S = H @ P @ H.T + R(z1)
    K = P @ H.T @ np.linalg.inv(S)
    x = x + K @ (z1 - H @ x)
    P = (np.eye(4) - K @ H) @ P
    (track,) = tracker.tracker.tracks
    np.testing.assert_allclose(track.state, x, atol=1e-12)
    np.testing.assert_allclose(track.covariance, P, atol=1e-12)


@pytest.mark.parametrize(
    "field, value",
    [
        ("process_noise", -1.0),
        ("measurement_noise", 0.0),
        ("range_noise_per_m", float("nan")),
        ("lateral_noise_per_m", "0.1"),
        ("initial_velocity_std", 0),
        ("gate_chi2", -2.0),
        ("birth_hits", 0),
        ("birth_window", 2),
        ("max_misses", 1.5),
    ],
)
def test_settings_errors_name_the_field(field, value):
    with pytest.raises(ConfigError, match=rf"^teacher\.tracker\.{field} is "):
        GroundTrackerSettings(**{field: value})
