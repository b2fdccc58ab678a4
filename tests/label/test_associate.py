"""Displacements and Pearson r (Eqs. 7–9), the two assignment rules, window votes, the clock offset."""

from __future__ import annotations

import math

import numpy as np
import pytest
from label_scenes import CAMERA_FPS, offset_scene
from scipy.stats import pearsonr

from radteach.label.align import CameraGrid
from radteach.label.associate import (
    MISMATCH_FACTOR,
    FrameDecisions,
    PairWindows,
    WindowAssignments,
    assign_windows,
    decide_frames,
    displacement_correlation,
    displacements,
    estimate_offset,
    extend_decisions,
    pair_windows,
    refine_peak,
    window_motion,
)
from radteach.label.labeler import LabelSettings


def eq9(c: np.ndarray, r: np.ndarray) -> float:
    """The paper's Equation 9, written out with its sums."""
    n = c.size
    num = n * np.sum(c * r) - np.sum(c) * np.sum(r)
    den = math.sqrt((n * np.sum(c**2) - np.sum(c) ** 2) * (n * np.sum(r**2) - np.sum(r) ** 2))
    return num / den


def test_displacements_are_the_steps_between_positions():
    p = np.array([[0.0, 0.0], [1.0, 0.5], [3.0, 0.0]])
    np.testing.assert_array_equal(displacements(p), [[1.0, 0.5], [2.0, -0.5]])


def test_motion_along_one_axis_gives_eq9_on_that_axis():
    rng = np.random.default_rng(0)
    c = rng.normal(0, 0.1, 14)
    q = 0.7 * c + rng.normal(0, 0.05, 14)
    cam = np.stack([c, np.zeros(14)], axis=1)
    rad = np.stack([q, np.zeros(14)], axis=1)
    out = displacement_correlation(cam, rad, 1e-9)
    assert out.defined
    assert float(out.r) == pytest.approx(eq9(c, q), abs=1e-12)
    assert float(out.r) == pytest.approx(pearsonr(c, q).statistic, abs=1e-12)


def test_combined_r_is_pearson_of_the_per_axis_centred_stacked_displacements_and_rotation_invariant():
    rng = np.random.default_rng(1)
    cam = rng.normal(0, 0.1, (14, 2)) + [0.05, -0.02]
    rad = 0.5 * cam + rng.normal(0, 0.05, (14, 2)) + [0.3, 0.1]
    centred = lambda d: (d - d.mean(axis=0)).T.reshape(-1)  # noqa: E731
    expected = np.sum(centred(cam) * centred(rad)) / math.sqrt(np.sum(centred(cam) ** 2) * np.sum(centred(rad) ** 2))
    out = displacement_correlation(cam, rad, 1e-9)
    assert float(out.r) == pytest.approx(expected, abs=1e-12)
    a = np.deg2rad(37.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    assert float(displacement_correlation(cam @ rot.T, rad @ rot.T, 1e-9).r) == pytest.approx(expected, abs=1e-12)
    # Batched over leading axes, with the spreads in m per step.
    batch = displacement_correlation(np.stack([cam, rad]), np.stack([rad, cam]), 1e-9)
    np.testing.assert_allclose(batch.r, [expected, expected], atol=1e-12)
    np.testing.assert_allclose(batch.camera_std_m[0], math.sqrt(np.sum(np.var(cam, axis=0))))


def test_constant_displacements_give_an_undefined_r_of_zero_without_dividing_by_zero():
    steady = np.tile([0.05, 0.02], (14, 1))
    moving = np.random.default_rng(2).normal(0, 0.1, (14, 2))
    with np.errstate(all="raise"):
        out = displacement_correlation(np.stack([steady, moving]), np.stack([moving, moving]), 1e-6)
    assert out.defined.tolist() == [False, True]
    assert out.r[0] == 0.0 and out.r[1] == pytest.approx(1.0)


def test_window_motion_is_the_speed_of_a_straight_walk_and_small_for_a_standing_person():
    n, dt = 15, 1 / 15
    t = np.arange(n) * dt
    walk = np.outer(t, [0.6, -0.8])  # 1 m/s
    assert float(window_motion(walk, t[-1])) == pytest.approx(1.0, rel=1e-12)
    stand = np.random.default_rng(4).normal(0, 0.01, (n, 2)) + [2.0, 3.0]
    assert float(window_motion(stand, t[-1])) < 0.1


def table(rows, window=3, times=None):
    """PairWindows from rows (start, camera, radar, r, moving, distance)."""
    a = np.array(rows, dtype=np.float64).reshape(-1, 6)
    return PairWindows(
        times=np.arange(10.0) if times is None else times,
        window=window,
        camera_ids=np.array([101, 102, 103]),
        radar_ids=np.array([7, 8, 9]),
        start=a[:, 0].astype(np.int64),
        camera=a[:, 1].astype(np.int64),
        radar=a[:, 2].astype(np.int64),
        r=a[:, 3],
        moving=a[:, 4].astype(bool),
        distance_m=a[:, 5],
        one_moving=np.zeros(len(a), bool),
    )


def pairs_of(chosen: WindowAssignments) -> set[tuple[int, int, int]]:
    return {(int(s), int(c), int(m)) for s, c, m in zip(chosen.start, chosen.camera, chosen.radar, strict=True)}


def test_paper_takes_the_max_abs_r_per_radar_track_and_hungarian_the_best_one_to_one_matching():
    # One window; r[camera, radar] = [[0.9, 0.8], [0.85, 0.1]], all at the same distance.
    pairs = table([(0, 0, 0, 0.9, 1, 0.2), (0, 0, 1, 0.8, 1, 0.2), (0, 1, 0, 0.85, 1, 0.2), (0, 1, 1, 0.1, 1, 0.2)])
    paper = assign_windows(pairs, LabelSettings(assign="paper", min_abs_r=0.2))
    # By hand: radar 0 takes camera 0 (0.9 > 0.85), radar 1 takes camera 0 (0.8 > 0.1; not one-to-one).
    assert pairs_of(paper) == {(0, 0, 0), (0, 0, 1)}
    hung = assign_windows(pairs, LabelSettings(min_abs_r=0.05, use_distance=False))
    # By hand: costs 1 − r; {0-0, 1-1} = 0.1 + 0.9 = 1.0, {0-1, 1-0} = 0.2 + 0.15 = 0.35.
    assert pairs_of(hung) == {(0, 0, 1), (0, 1, 0)}
    np.testing.assert_allclose(sorted(hung.quality), [0.8, 0.85])
    # The threshold removes the weak pair; the matching is then over what is left.
    strict = assign_windows(pairs, LabelSettings(min_abs_r=0.86, use_distance=False))
    assert pairs_of(strict) == {(0, 0, 0)}


def test_hungarian_uses_the_distance_and_drops_pairs_beyond_the_gate():
    # Equal r; camera 0 is 0.1 m from radar 1 and 0.9 m from radar 0; radar 2 is beyond the gate.
    pairs = table([(0, 0, 0, 0.8, 1, 0.9), (0, 0, 1, 0.8, 1, 0.1), (0, 1, 2, 0.9, 1, 1.5)])
    chosen = assign_windows(pairs, LabelSettings(max_distance_m=1.0, distance_weight=0.5))
    assert pairs_of(chosen) == {(0, 0, 1)}
    # Without the distance, the same r is a tie broken arbitrarily, and the far pair is taken.
    loose = assign_windows(pairs, LabelSettings(use_distance=False))
    assert (0, 1, 2) in pairs_of(loose) and len(loose) == 2


def test_signed_r_rejects_an_anticorrelated_pair_that_abs_r_and_the_paper_accept():
    pairs = table([(0, 0, 0, -0.95, 1, 0.3)])
    assert len(assign_windows(pairs, LabelSettings())) == 0
    assert len(assign_windows(pairs, LabelSettings(abs_r=True))) == 1
    paper = assign_windows(pairs, LabelSettings(assign="paper"))
    assert len(paper) == 1 and paper.quality[0] == pytest.approx(0.95)


def test_still_pairs_are_gated_by_distance_or_left_unlabeled():
    # Window 0: a still pair at 0.3 m and one at 1.2 m (beyond the 1 m gate); window 1: a moving pair.
    pairs = table([(0, 0, 0, 0.0, 0, 0.3), (0, 1, 1, 0.0, 0, 1.2), (1, 2, 2, 0.7, 1, 0.1)])
    gate = assign_windows(pairs, LabelSettings(still="gate", max_distance_m=1.0))
    assert pairs_of(gate) == {(0, 0, 0), (1, 2, 2)}
    still = gate.start == 0
    assert gate.quality[still][0] == pytest.approx(1 - 0.3 / 1.0) and not gate.moving[still][0]
    assert pairs_of(assign_windows(pairs, LabelSettings(still="unlabeled"))) == {(1, 2, 2)}
    # A correlated pair beats a gated one competing for the same camera track.
    compete = table([(0, 0, 0, 0.0, 0, 0.1), (0, 0, 1, 0.5, 1, 0.4)])
    assert pairs_of(assign_windows(compete, LabelSettings())) == {(0, 0, 1)}


def assignments(rows):
    """WindowAssignments from (start, camera, radar, r, quality)."""
    a = np.array(rows, dtype=np.float64).reshape(-1, 5)
    return WindowAssignments(
        start=a[:, 0].astype(np.int64), camera=a[:, 1].astype(np.int64), radar=a[:, 2].astype(np.int64),
        r=a[:, 3], moving=np.ones(len(a), bool), distance_m=np.full(len(a), 0.2), quality=a[:, 4],
    )  # fmt: skip


# n = 3, 7 frames → windows 0..4; radar 0 with camera 0 in windows 0, 1, 2 and camera 1 in 3, 4.
SWITCH = assignments([(0, 0, 0, 0.5, 0.5), (1, 0, 0, 0.5, 0.5), (2, 0, 0, 0.5, 0.5), (3, 1, 0, 0.8, 0.8),
                      (4, 1, 0, 0.8, 0.8)])  # fmt: skip


def decided(dec, frames=7):
    out = [None] * frames
    for f, c, a in zip(dec.frame, dec.camera, dec.agreement, strict=True):
        out[f] = (int(c), round(float(a), 3))
    return out


def test_offline_vote_over_the_windows_containing_each_frame():
    dec = decide_frames(SWITCH, 7, 3, streaming=False, smooth=True)
    # Frame k is in windows k−2 … k; e.g. frame 3 in 1, 2 (camera 0) and 3 (camera 1).
    assert decided(dec) == [(0, 1.0), (0, 1.0), (0, 1.0), (0, 0.667), (1, 0.667), (1, 1.0), (1, 1.0)]
    assert (dec.radar == 0).all() and not dec.gated.any()
    np.testing.assert_allclose(dec.r[dec.frame == 3], 0.5)


def test_streaming_vote_uses_only_windows_that_have_ended():
    dec = decide_frames(SWITCH, 7, 3, streaming=True, smooth=True)
    # Windows ending at k−2 … k, i.e. starting at k−4 … k−2.
    assert decided(dec) == [None, None, (0, 1.0), (0, 1.0), (0, 1.0), (0, 0.667), (1, 0.667)]


def test_without_smoothing_one_window_decides():
    offline = decide_frames(SWITCH, 7, 3, streaming=False, smooth=False)
    # The window centred on frame k starts at k − 1; at the ends the nearest-centred one that exists.
    assert [c for c, _ in decided(offline)] == [0, 0, 0, 0, 1, 1, 1]
    streaming = decide_frames(SWITCH, 7, 3, streaming=True, smooth=False)
    assert decided(streaming) == [None, None, (0, 1.0), (0, 1.0), (0, 1.0), (1, 1.0), (1, 1.0)]


def test_refine_peak_finds_the_vertex_of_a_parabola():
    x = np.arange(-7, 8) * 0.1
    y = 1.0 - 3.0 * (x - 0.137) ** 2
    assert refine_peak(x, y, int(np.argmax(y))) == pytest.approx(0.137, abs=1e-9)


@pytest.mark.parametrize("true_offset", [0.2, -0.13])
def test_a_known_clock_offset_is_recovered_within_one_camera_frame(true_offset):
    radar, camera = offset_scene(true_offset)
    est = estimate_offset(radar, camera, LabelSettings())
    assert abs(est.offset_s - true_offset) < 1 / CAMERA_FPS
    # The default search is ±0.5 s in camera-frame steps, and the curve peaks at the trial nearest the truth.
    assert est.offsets_s[0] == pytest.approx(-7 / 15) and est.offsets_s[-1] == pytest.approx(7 / 15)
    assert abs(est.offsets_s[np.nanargmax(est.scores)] - true_offset) <= 1.5 / CAMERA_FPS


def test_one_to_one_keeps_the_stronger_of_two_radar_tracks_voting_for_one_camera_track():
    # n = 3, 5 frames → windows 0..2. Radar 0: camera 0 in windows 0, 1 and camera 1 in window 2
    # (quality 0.9); radar 1: camera 0 in window 2 (quality 0.6).
    rows = assignments([(0, 0, 0, 0.9, 0.9), (1, 0, 0, 0.9, 0.9), (2, 1, 0, 0.9, 0.9), (2, 0, 1, 0.6, 0.6)])
    free = decide_frames(rows, 5, 3, streaming=False, smooth=True)
    strict = decide_frames(rows, 5, 3, streaming=False, smooth=True, one_to_one=True)

    def at(dec, frame):
        return sorted((int(m), int(c)) for m, c, f in zip(dec.radar, dec.camera, dec.frame, strict=True) if f == frame)

    # Frame 3 is in windows 1 and 2: radar 0's vote ties 1:1, the tie goes to camera 0 (equal quality,
    # lower index), strength agreement · quality = 1/2 · 0.9 = 0.45; radar 1 → camera 0 with 1 · 0.6.
    assert at(free, 3) == [(0, 0), (1, 0)]
    assert at(strict, 3) == [(1, 0)]
    # Frame 4 is in window 2 only, which was one-to-one already.
    assert at(free, 4) == at(strict, 4) == [(0, 1), (1, 0)]


def test_pair_windows_equals_the_direct_formulas_on_every_window():

    rng = np.random.default_rng(7)
    K, n = 60, 7
    times = np.arange(K) / CAMERA_FPS
    cam = np.cumsum(rng.normal(0, 0.05, (2, K, 2)), axis=1) + [3.0, -2.0]
    rad = cam[::-1] + rng.normal(0, 0.03, (2, K, 2))
    cam[0, :10] = np.nan  # camera track 0 appears late, radar track 1 leaves early
    rad[1, 45:] = np.nan
    rad[0, 20:30] = [1.0, 1.0]  # radar track 0 stands still for a while
    settings = LabelSettings(window=n, min_motion_mps=0.3)
    pairs = pair_windows(CameraGrid(times, np.array([5, 6]), cam, 1 / CAMERA_FPS), np.array([8, 9]), rad, settings)
    assert len(pairs) > 0
    for s, li, mi, r, moving, dist, one in zip(pairs.start, pairs.camera, pairs.radar, pairs.r, pairs.moving,
                                               pairs.distance_m, pairs.one_moving, strict=True):  # fmt: skip
        cw, rw = cam[li, s : s + n], rad[mi, s : s + n]
        assert np.isfinite(cw).all() and np.isfinite(rw).all()
        corr = displacement_correlation(displacements(cw), displacements(rw), 1e-6)
        duration = times[s + n - 1] - times[s]
        expect_moving = bool(corr.defined) and min(window_motion(cw, duration), window_motion(rw, duration)) >= 0.3
        assert moving == expect_moving
        assert r == pytest.approx(float(corr.r) if expect_moving else 0.0, abs=1e-9)
        assert dist == pytest.approx(np.linalg.norm(cw - rw, axis=1).mean(), abs=1e-9)
        speeds = sorted([window_motion(cw, duration), window_motion(rw, duration)])
        assert one == (speeds[1] >= MISMATCH_FACTOR * 0.3 and speeds[0] < 0.3)
    # Every window where both tracks are present is listed once per pair.
    for li in range(2):
        for mi in range(2):
            ok = np.isfinite(cam[li]).all(-1) & np.isfinite(rad[mi]).all(-1)
            expected = [s for s in range(K - n + 1) if ok[s : s + n].all()]
            got = pairs.start[(pairs.camera == li) & (pairs.radar == mi)].tolist()
            assert got == expected
    assert (~pairs.moving[pairs.radar == 0]).any()  # the still stretch is not "moving"


def decisions_at(frames: range, radar: int, camera: int, quality: float = 0.8) -> FrameDecisions:
    k = np.array(list(frames), np.int64)
    one = np.ones(k.size)
    return FrameDecisions(k, np.full(k.size, radar), np.full(k.size, camera), 0.5 * one, quality * one, one,
                          np.zeros(k.size, bool), 0.1 * one)  # fmt: skip


def test_extension_carries_a_pair_to_nearby_undecided_frames_within_the_distance_gate():
    K = 20
    times = np.arange(K) / 10.0
    walk = np.column_stack([0.1 * np.arange(K), np.full(K, 3.0)])  # camera track 0 walks along x
    grid = CameraGrid(times, np.array([7]), walk[None].copy(), 0.1)
    radar = np.stack([walk + [0.0, 0.2], np.full((K, 2), np.nan)])  # radar 0 follows 0.2 m aside; radar 1 absent
    radar[0, 11] = walk[11] + [0.0, 1.5]  # one frame beyond the 1 m gate
    radar[0, :1] = np.nan  # the radar track starts at frame 1
    base = decisions_at(range(5, 10), radar=0, camera=0)
    out = extend_decisions(base, grid, radar, max_frames=4, max_distance_m=1.0, streaming=False)
    added = out.frame[len(base) :]
    assert sorted(added.tolist()) == [1, 2, 3, 4, 10, 12, 13]  # frame 0: no radar; 11: too far; 14: > 4 frames
    assert (out.camera[len(base) :] == 0).all() and out.gated[len(base) :].all() and (out.r[len(base) :] == 0).all()
    np.testing.assert_allclose(out.quality[len(base) :], 0.8)
    np.testing.assert_allclose(out.distance_m[len(base) :], 0.2, atol=1e-12)
    # streaming never looks ahead: only the frames after the decisions
    causal = extend_decisions(base, grid, radar, max_frames=4, max_distance_m=1.0, streaming=True)
    assert sorted(causal.frame[len(base) :].tolist()) == [10, 12, 13]
    # off: the decisions stay as they are
    assert len(extend_decisions(base, grid, radar, 0, 1.0, False)) == len(base)


def test_extension_leaves_a_camera_track_held_by_another_radar_track_and_gives_a_contested_frame_to_the_nearer():
    K = 12
    grid = CameraGrid(np.arange(K) / 10.0, np.array([0]), np.zeros((1, K, 2)), 0.1)
    radar = np.zeros((2, K, 2))  # both radar tracks sit on the camera track
    base = decisions_at(range(0, 3), radar=0, camera=0)
    other = decisions_at(range(9, 11), radar=1, camera=0)
    both = FrameDecisions(
        *(np.concatenate([getattr(base, f), getattr(other, f)]) for f in FrameDecisions.__dataclass_fields__)
    )
    out = extend_decisions(both, grid, radar, max_frames=4, max_distance_m=1.0, streaming=False)
    owner = {int(f): int(m) for f, m in zip(out.frame, out.radar, strict=True)}
    # each camera frame has one radar track; frames 3..8 go to the radar track whose decision is nearer
    assert len(owner) == len(out.frame) == K
    assert [owner[k] for k in range(K)] == [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1]
