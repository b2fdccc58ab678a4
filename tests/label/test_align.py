"""Time alignment (the seed paper's Eq. 1): exact on linear motion, streaming never looks ahead, validation."""

from __future__ import annotations

import numpy as np
import pytest
from label_scenes import CLASSES, CamTrack, camera_tracks, one_hot, radar_tracks

from radteach.errors import DataFormatError
from radteach.label.align import RadarTracks, align_radar, align_track, camera_grid, interpolate_rows

P0, V = np.array([1.0, 2.0]), np.array([0.8, -0.3])


def linear_track(t_end: float = 2.0, fps: float = 20.0, track_id: int = 4) -> RadarTracks:
    t = np.arange(0.0, t_end + 1e-9, 1.0 / fps)
    return radar_tracks([(track_id, t, P0 + np.outer(t, V), np.tile(V, (t.size, 1)))])


@pytest.mark.parametrize("streaming", [False, True])
def test_linear_motion_is_aligned_exactly_inside_and_past_the_track(streaming):
    track = linear_track()  # samples at 0, 0.05, ..., 2.0 s
    tau = np.arange(0.0, 2.3, 1.0 / 15.0)  # camera at 15 fps, past the last radar sample
    out = align_track(track, tau, streaming=streaming, max_extrapolation_s=0.21)
    inside = tau <= 2.21
    np.testing.assert_allclose(out[inside], P0 + np.outer(tau[inside], V), atol=1e-12)
    assert np.isnan(out[~inside]).all() and (~inside).any()


def test_before_the_first_sample_is_nan_and_exact_sample_times_give_the_sample():
    track = linear_track()
    out = align_track(track, np.array([-0.01, 0.0, 1.0, 2.0]))
    assert np.isnan(out[0]).all()
    np.testing.assert_allclose(out[1:], P0 + np.outer([0.0, 1.0, 2.0], V), atol=1e-12)


def test_offline_interpolates_positions_and_streaming_extrapolates_with_the_velocity():
    # Positions on a curve, velocities deliberately not their derivative: the two rules differ.
    t = np.array([0.0, 0.1, 0.2])
    pos = np.array([[0.0, 0.0], [1.0, 0.5], [1.5, 2.0]])
    vel = np.array([[2.0, 0.0], [0.0, -1.0], [0.0, 0.0]])
    track = radar_tracks([(1, t, pos, vel)])
    tau = np.array([0.025, 0.15, 0.26])
    offline = align_track(track, tau, streaming=False, max_extrapolation_s=0.1)
    streaming = align_track(track, tau, streaming=True, max_extrapolation_s=0.1)
    # Offline: a quarter of the way 0 → 1, half way 1 → 2, then past the end p2 + v2 · 0.06.
    np.testing.assert_allclose(offline, [[0.25, 0.125], [1.25, 1.25], [1.5, 2.0]], atol=1e-12)
    # Streaming (Eq. 1): newest sample at or before τ plus its velocity times the age.
    np.testing.assert_allclose(streaming, [[0.05, 0.0], [1.0, 0.45], [1.5, 2.0]], atol=1e-12)


def test_streaming_never_looks_ahead():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 3.0, 0.05)
    pos = np.cumsum(rng.normal(0, 0.05, (t.size, 2)), axis=0)
    vel = rng.normal(0, 1.0, (t.size, 2))
    tau = np.arange(0.0, 3.2, 1 / 15)
    cut = 1.48  # every radar sample after this time (1.5 s on) is changed; camera frame 22 is at 1.467 s
    later = t > cut
    pos2, vel2 = pos.copy(), vel.copy()
    pos2[later] += rng.normal(0, 1.0, (later.sum(), 2))
    vel2[later] = rng.normal(0, 1.0, (later.sum(), 2))
    a = align_track(radar_tracks([(1, t, pos, vel)]), tau, streaming=True)
    b = align_track(radar_tracks([(1, t, pos2, vel2)]), tau, streaming=True)
    early = tau <= cut
    np.testing.assert_array_equal(a[early], b[early])
    # Offline interpolation does use the next sample, so the change shows just before the cut.
    c = align_track(radar_tracks([(1, t, pos, vel)]), tau, streaming=False)
    d = align_track(radar_tracks([(1, t, pos2, vel2)]), tau, streaming=False)
    assert not np.allclose(c[early], d[early])


def test_a_gap_longer_than_max_gap_is_not_interpolated_across():
    t = np.array([0.0, 0.1, 1.1, 1.2])
    pos = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.1, 5.0]])
    vel = np.tile([1.0, 0.0], (4, 1))
    track = radar_tracks([(1, t, pos, vel)])
    tau = np.array([0.2, 0.6, 1.15])
    out = align_track(track, tau, max_extrapolation_s=0.2, max_gap_s=0.5)
    np.testing.assert_allclose(out[0], [0.2, 0.0], atol=1e-12)  # extrapolated 0.1 s from t = 0.1
    assert np.isnan(out[1]).all()  # 0.5 s past the sample before the gap: beyond the extrapolation limit
    np.testing.assert_allclose(out[2], [5.05, 5.0], atol=1e-12)
    # With no gap limit the same times are interpolated straight across.
    across = align_track(track, tau, max_extrapolation_s=0.2)
    np.testing.assert_allclose(across[1], [0.1 + 0.5 * 4.9, 0.5 * 5.0], atol=1e-12)


def test_align_radar_returns_every_track_on_the_times():
    a, b = linear_track(track_id=3), linear_track(t_end=1.0, track_id=9)
    columns = ("t", "track_id", "x", "y", "vx", "vy")
    both = RadarTracks(*(np.concatenate([getattr(a, k), getattr(b, k)]) for k in columns))
    ids, pos = align_radar(both, np.array([0.5, 1.5]), max_extrapolation_s=0.2)
    assert ids.tolist() == [3, 9]
    np.testing.assert_allclose(pos[0], P0 + np.outer([0.5, 1.5], V), atol=1e-12)
    np.testing.assert_allclose(pos[1, 0], P0 + 0.5 * V, atol=1e-12)
    assert np.isnan(pos[1, 1]).all()


def test_camera_grid_holds_each_track_at_the_frame_times_with_short_gaps_filled():
    t = np.arange(10) / 15.0
    g = np.stack([t, 2 * t], axis=1)
    keep = np.ones(10, bool)
    keep[[4, 5]] = False  # a two-frame gap in track 1
    cam = camera_tracks(
        [
            CamTrack(1, t[keep], g[keep], one_hot(0)),
            CamTrack(2, t[:6], g[:6] + 1.0, one_hot(1)),
        ]
    )
    grid = camera_grid(cam, offset_s=0.1, max_gap_s=0.5)
    np.testing.assert_allclose(grid.times, t - 0.1)
    assert grid.track_ids.tolist() == [1, 2]
    np.testing.assert_allclose(grid.positions[0], g, atol=1e-12)  # the gap is interpolated: linear motion
    np.testing.assert_allclose(grid.positions[1, :6], g[:6] + 1.0)
    assert np.isnan(grid.positions[1, 6:]).all()
    assert grid.frame_period_s == pytest.approx(1 / 15)
    short = camera_grid(cam, max_gap_s=0.1)  # the gap (0.2 s) is now too long
    assert np.isnan(short.positions[0, [4, 5]]).all()


def test_interpolate_rows_is_numpy_interp_inside_and_nan_outside():
    t = np.array([0.0, 1.0, 3.0])
    v = np.array([[0.0, 1.0], [2.0, 0.0], [3.0, 5.0]])
    times = np.array([-0.5, 0.5, 2.0, 3.0, 3.5])
    out = interpolate_rows(t, v, times)
    for k in range(2):
        np.testing.assert_allclose(out[1:4, k], np.interp(times[1:4], t, v[:, k]))
    assert np.isnan(out[[0, 4]]).all()


def test_from_columns_reads_a_tracks_npz_with_extra_columns(tmp_path):
    path = tmp_path / "tracks.npz"
    cols = {
        "frame": np.array([0, 1, 1, 2]),
        "t": np.array([0.0, 0.05, 0.05, 0.1]),
        "track_id": np.array([1, 1, 2, 1]),
        "x": np.array([0.0, 0.1, 3.0, 0.2]),
        "y": np.zeros(4),
        "z": np.ones(4),
        "vx": np.full(4, 2.0),
        "vy": np.zeros(4),
        "vz": np.zeros(4),
    }
    np.savez_compressed(path, **cols)
    tracks = RadarTracks.load(path)
    assert tracks.where == str(path)
    assert tracks.track_ids().tolist() == [1, 2] and len(tracks) == 4
    np.testing.assert_array_equal(tracks.frame, cols["frame"])
    np.testing.assert_allclose(tracks.track(1).x, [0.0, 0.1, 0.2])
    # Without a frame column, frames are the ranks of the distinct times.
    no_frame = RadarTracks.from_columns({k: v for k, v in cols.items() if k != "frame"}, where="s")
    np.testing.assert_array_equal(no_frame.frame, [0, 1, 1, 2])


def test_bad_radar_tracks_raise_one_line_errors_naming_the_source():
    good = dict(t=np.array([0.0, 0.05, 0.1]), track_id=np.array([1, 1, 1]), x=np.zeros(3), y=np.zeros(3),
                vx=np.zeros(3), vy=np.zeros(3))  # fmt: skip
    cases = [
        ({k: v for k, v in good.items() if k != "vy"}, "vy"),
        ({**good, "x": np.array([0.0, np.nan, 0.0])}, "'x'"),
        ({**good, "t": np.array([0.0, 0.1, 0.1])}, "strictly increasing"),
        ({**good, "t": np.array([0.0, 0.1, 0.05])}, "strictly increasing"),
        ({**good, "y": np.zeros(2)}, "length"),
    ]
    for cols, what in cases:
        with pytest.raises(DataFormatError) as info:
            RadarTracks.from_columns(cols, where="sessions/s07/tracks.npz")
        message = str(info.value)
        assert message.startswith("sessions/s07/tracks.npz: ") and what in message and "\n" not in message
    # Two tracks interleaved in time are fine: the order is per track.
    RadarTracks.from_columns({**good, "track_id": np.array([1, 2, 1]), "t": np.array([0.0, 0.0, 0.05])}, where="s")


def test_camera_tracks_helper_is_consistent():
    cam = camera_tracks([CamTrack(5, np.arange(3) / 15.0, np.zeros((3, 2)), one_hot(2))])
    assert cam.classes == CLASSES and cam.activity.tolist() == [2, 2, 2]
