"""The labeler end to end on hand-made tracks with known partners: crossing, one-sensor objects,
standing still, a mirror ghost (paper rule vs hungarian), label smoothing, streaming, bad input."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from label_scenes import (
    CAMERA_FPS,
    CLASSES,
    RADAR_FPS,
    CamTrack,
    camera_tracks,
    offset_scene,
    one_hot,
    radar_tracks,
    velocity,
    wandering_path,
)
from omegaconf import OmegaConf

from radteach.camera.types import CameraTracks
from radteach.config import config_dir, to_settings
from radteach.errors import ConfigError, DataFormatError
from radteach.label.align import RadarTracks
from radteach.label.labeler import LabeledSet, Labeler, LabelSettings

TC = np.arange(0.0, 6.0, 1 / CAMERA_FPS)
TR = np.arange(0.0, 6.0, 1 / RADAR_FPS)


def scene(paths, *, camera_only=(), radar_only=(), cam_noise=0.01, radar_noise=0.02, seed=0, probs=None,
          radar_bias=None, tc=TC, tr=TR):  # fmt: skip
    """Camera tracks 1, 2, ... and radar tracks 21, 22, ... of the same people (person i ↔ 1 + i ↔ 21 + i);
    camera-only people get camera ids 101, ...; radar-only objects radar ids 201, ..."""
    rng = np.random.default_rng(seed)
    cams, rads = [], []
    for i, path in enumerate(paths):
        prob = one_hot(i % len(CLASSES)) if probs is None else probs[i]
        cams.append(CamTrack(1 + i, tc, path(tc) + rng.normal(0, cam_noise, (tc.size, 2)), prob))
        bias = 0.0 if radar_bias is None else np.asarray(radar_bias[i])
        rads.append((21 + i, tr, path(tr) + bias + rng.normal(0, radar_noise, (tr.size, 2)), velocity(path, tr)))
    for i, path in enumerate(camera_only):
        cams.append(CamTrack(101 + i, tc, path(tc) + rng.normal(0, cam_noise, (tc.size, 2)), one_hot(3)))
    for i, path in enumerate(radar_only):
        rads.append((201 + i, tr, path(tr) + rng.normal(0, radar_noise, (tr.size, 2)), velocity(path, tr)))
    return radar_tracks(rads), camera_tracks(cams)


def line(p0, v, sway=0.0, period=2.0, phase=0.0):
    """Walk from p0 with velocity v (m/s), swaying ``sway`` m sideways with ``period`` s."""
    p0, v = np.asarray(p0, float), np.asarray(v, float)
    normal = np.array([-v[1], v[0]]) / np.linalg.norm(v)

    def path(t):
        t = np.asarray(t, float)
        return p0 + np.outer(t, v) + np.outer(sway * np.sin(2 * np.pi * t / period + phase), normal)

    return path


def circle(centre, radius=1.0, period=6.0, phase=0.0, wobble=0.2):
    c = np.asarray(centre, float)

    def path(t):
        a = 2 * np.pi * np.asarray(t, float) / period + phase
        rr = radius + wobble * np.sin(3.1 * a)
        return c + np.stack([rr * np.cos(a), rr * np.sin(a)], axis=1)

    return path


def partners(out: LabeledSet) -> dict[int, set[int]]:
    res: dict[int, set[int]] = {}
    for m, c in zip(out.track_id.tolist(), out.camera_track_id.tolist(), strict=True):
        res.setdefault(m, set()).add(c)
    return res


CROSSING = [line((-3.0, 0.0), (1.0, 0.0), sway=0.3, period=2.0), line((0.0, -3.0), (0.0, 1.0), sway=0.3, period=1.6)]


@pytest.mark.parametrize("assign", ["hungarian", "paper"])
def test_two_people_crossing_are_associated_correctly(assign):
    radar, camera = scene(CROSSING)  # they meet at the origin at t = 3 s
    out = Labeler(LabelSettings(assign=assign)).run(radar, camera, "crossing")
    assert partners(out) == {21: {1}, 22: {2}}
    # Camera track 1 is "walking", 2 "running" (one-hot): the labels follow the person.
    np.testing.assert_array_equal(out.label, np.where(out.track_id == 21, 0, 1))
    # The crossing itself is labeled: radar samples within 0.5 s of the meeting got their labels.
    near = np.abs(radar.t - 3.0) < 0.5
    labeled = set(zip(out.t.tolist(), out.track_id.tolist(), strict=True))
    assert sum((t, m) in labeled for t, m in zip(radar.t[near], radar.track_id[near], strict=True)) >= 0.9 * near.sum()
    assert len(out) >= 0.9 * len(radar)
    # Correlated, not gated. Expected r of a true pair: sway steps std s ≈ 0.04 m against step noise
    # (both axes) c² ≈ 2 · 2 · 0.01², q² ≈ 2 · 2 · 0.016²: s² / sqrt((s² + c²)(s² + q²)) ≈ 0.7.
    assert not out.gated.any() and 0.5 < np.median(out.r) < 0.9
    table = out.associations
    assert set(zip(table.radar_track_id.tolist(), table.camera_track_id.tolist(), strict=True)) == {(21, 1), (22, 2)}
    assert table.t_start.min() >= 0.0 and table.t_end.max() <= TC[-1]


def test_people_walking_side_by_side_whom_the_radar_places_alike_are_told_apart_by_their_sway():
    # Two people 0.5 m apart walk together; the radar puts both tracks on the line between them, so
    # every camera/radar distance is about 0.25 m: by position alone the choice is a coin flip
    # (distance-only gating, forced by an unreachable motion threshold, gets about half right). Their
    # sways (periods 2.0 and 1.3 s) differ, and r tells them apart.
    walkers = [line((-3.0, 0.0), (1.0, 0.0), sway=0.2, period=2.0),
               line((-3.0, 0.5), (1.0, 0.0), sway=0.2, period=1.3, phase=1.0)]  # fmt: skip
    radar, camera = scene(walkers, radar_bias=[(0.0, 0.25), (0.0, -0.25)])
    correct = lambda out: np.mean(out.camera_track_id == out.track_id - 20)  # noqa: E731
    default = Labeler(LabelSettings()).run(radar, camera, "side-by-side")
    assert partners(default) == {21: {1}, 22: {2}} and len(default) >= 0.9 * len(radar)
    by_position = Labeler(LabelSettings(min_motion_mps=100.0)).run(radar, camera, "side-by-side")
    assert by_position.gated.all() and correct(by_position) < 0.75
    # The paper's rule (max |r| per radar track, not one-to-one) is fooled in some windows.
    paper = Labeler(LabelSettings(assign="paper")).run(radar, camera, "side-by-side")
    assert correct(paper) < 0.9


def test_objects_seen_by_one_sensor_only_are_dropped():
    both = [circle((0.0, 0.0), period=6.0)]
    radar, camera = scene(
        both, camera_only=[circle((6.0, 0.0), period=5.0)], radar_only=[circle((0.0, 6.0), period=4.0)]
    )
    out = Labeler(LabelSettings()).run(radar, camera, "one-sensor")
    assert partners(out) == {21: {1}}
    assert 101 not in out.camera_track_id and 201 not in out.track_id
    assert (out.track_id == 21).sum() >= 0.9 * (radar.track_id == 21).sum()
    assert set(out.associations.camera_track_id.tolist()) == {1}


def test_a_mirror_ghost_is_labeled_by_the_paper_rule_but_not_by_the_signed_hungarian():
    # Radar track 22 is a point-mirror ghost of the person (multipath): it moves exactly the other way
    # around the same centre, so r = −1, |r| = 1, and it stays within 0.8 m of the person.
    c = np.array([2.0, 3.0])

    def person(t):
        t = np.asarray(t, float)
        return c + np.stack([0.4 * np.sin(2 * np.pi * t / 2.0), 0.3 * np.sin(2 * np.pi * t / 1.3 + 0.5)], axis=1)

    radar, camera = scene([person], radar_only=[lambda t: 2 * c - person(t)])
    paper = Labeler(LabelSettings(assign="paper")).run(radar, camera, "ghost")
    assert partners(paper) == {21: {1}, 201: {1}}
    default = Labeler(LabelSettings()).run(radar, camera, "ghost")
    assert partners(default) == {21: {1}}
    # With |r| the hungarian sees the ghost as a rival; one-to-one and closer, the true track still wins.
    abs_r = Labeler(LabelSettings(abs_r=True)).run(radar, camera, "ghost")
    assert partners(abs_r) == {21: {1}}


@pytest.mark.parametrize("still", ["gate", "unlabeled"])
def test_a_person_standing_still_is_gated_by_position_or_left_unlabeled(still):
    def stand(t):
        return np.tile([2.0, 2.0], (np.size(t), 1))

    # The standing person is "unknown" (index 3); the radar sees the torso 0.3 m off the foot point.
    probs = [one_hot(3), one_hot(0)]
    radar, camera = scene([stand, circle((-2.0, -2.0))], probs=probs, cam_noise=0.003, radar_noise=0.005,
                          radar_bias=[(0.3, 0.0), (0.0, 0.0)])  # fmt: skip
    out = Labeler(LabelSettings(still=still, max_distance_m=1.0)).run(radar, camera, "still")
    walker = out.track_id == 22
    assert walker.sum() >= 0.9 * (radar.track_id == 22).sum() and not out.gated[walker].any()
    assert (out.camera_track_id[walker] == 2).all() and (out.label[walker] == 0).all()
    standing = out.track_id == 21
    if still == "unlabeled":
        assert not standing.any()
        return
    assert standing.sum() >= 0.9 * (radar.track_id == 21).sum()
    assert (out.camera_track_id[standing] == 1).all() and (out.label[standing] == 3).all()
    assert out.gated[standing].all() and (out.r[standing] == 0).all()
    # Confidence = max prob (1) × (1 − distance / max_distance) × agreement (1) ≈ 1 − 0.3 / 1.
    np.testing.assert_allclose(out.confidence[standing], 0.7, atol=0.02)
    np.testing.assert_allclose(out.distance_m[standing], 0.3, atol=0.02)


def test_extension_carries_an_association_about_extend_s_into_a_stretch_the_windows_leave_unlabeled():
    def walk_then_stand(t):
        t = np.asarray(t, float)
        return np.column_stack([np.minimum(t, 3.0), np.full(t.size, 2.0)])  # walks 1 m/s for 3 s, then stands

    radar, camera = scene([walk_then_stand], cam_noise=0.003, radar_noise=0.005)
    plain = Labeler(LabelSettings(still="unlabeled")).run(radar, camera, "walk, stand")
    extended = Labeler(LabelSettings(still="unlabeled", extend_s=1.0)).run(radar, camera, "walk, stand")
    last = plain.t.max()
    assert 2.5 < last < 4.0  # the correlation windows end about where the person stops
    pairs = lambda out: set(zip(out.t.tolist(), out.label.tolist(), strict=True))  # noqa: E731
    assert pairs(plain) <= pairs(extended)
    added = np.setdiff1d(extended.t, plain.t)
    reach = 1.0 + 1.5 / CAMERA_FPS  # extend_s, plus the camera frame that decides a radar sample
    assert (added > last).any() and added.max() <= last + reach
    assert (np.abs(added[:, None] - plain.t[None]).min(axis=1) <= reach).all()  # also fills gaps while walking
    assert (extended.camera_track_id == 1).all() and extended.gated[np.isin(extended.t, added)].all()


@pytest.mark.parametrize("still", ["gate", "gate_both"])
def test_a_walker_passing_a_person_only_the_camera_sees_is_not_gated_to_them_with_gate_both(still):
    def stand(t):
        return np.tile([2.0, 2.0], (np.size(t), 1))

    # A person standing still is seen by the camera only (static: the radar's clutter removal takes them
    # out); a walker seen by the radar only passes 0.3 m from them around t = 2.5 s.
    walker = line((-0.5, 2.3), (1.0, 0.0))
    radar, camera = scene([], camera_only=[stand], radar_only=[walker], cam_noise=0.003, radar_noise=0.005)
    out = Labeler(LabelSettings(still=still, max_distance_m=1.0)).run(radar, camera, "passer-by")
    if still == "gate":  # close enough for long enough: gated by position to the standing person
        assert len(out) > 10 and out.gated.all() and (out.camera_track_id == 101).all()
    else:  # it moves at 1 m/s while the camera track stands: no candidate
        assert len(out) == 0


def test_label_smoothing_averages_the_probabilities_along_the_track():
    walking, flicker = np.array([0.7, 0.3, 0.0, 0.0]), np.array([0.1, 0.9, 0.0, 0.0])
    probs = np.tile(walking, (TC.size, 1)).astype(np.float32)
    probs[::6] = flicker  # every 0.4 s one camera frame says "running"
    radar, camera = scene([circle((0.0, 0.0))], probs=[probs])
    raw = Labeler(LabelSettings()).run(radar, camera, "smooth")
    assert (raw.label == 1).any()  # the flickers show in the unsmoothed labels
    width = 1.0
    smooth = Labeler(LabelSettings(label_smoothing_s=width)).run(radar, camera, "smooth")
    assert (smooth.label == 0).all()
    # Independent expectation: the camera probabilities interpolated at every labeled radar time
    # (np.interp), then averaged over the labeled samples within ±0.5 s.
    interp = np.stack([np.interp(smooth.t, TC, probs[:, k]) for k in range(4)], axis=1)
    expected = np.stack([interp[np.abs(smooth.t - t) <= width / 2 + 1e-9].mean(axis=0) for t in smooth.t])
    np.testing.assert_allclose(smooth.prob, expected, atol=1e-6)
    raw_interp = np.stack([np.interp(raw.t, TC, probs[:, k]) for k in range(4)], axis=1)
    np.testing.assert_allclose(raw.prob, raw_interp, atol=1e-6)


def test_streaming_labels_do_not_depend_on_later_data():
    rng = np.random.default_rng(5)
    paths = [wandering_path(rng, centre=(0.0, 0.0)), wandering_path(rng, centre=(2.0, 1.0))]
    tc, tr = np.arange(0, 20, 1 / CAMERA_FPS), np.arange(0, 20, 1 / RADAR_FPS)
    radar, camera = scene(paths, tc=tc, tr=tr, cam_noise=0.02, radar_noise=0.03)
    settings = LabelSettings(streaming=True, label_smoothing_s=0.5)
    full = Labeler(settings).run(radar, camera, "stream")
    cut = 12.0
    early_radar = radar.select(np.flatnonzero(radar.t <= cut))
    early_camera = camera.select(np.flatnonzero(camera.t <= cut))
    early = Labeler(settings).run(early_radar, early_camera, "stream")
    keep = full.t <= cut
    assert keep.sum() == len(early) > 0.5 * (radar.t <= cut).sum()
    for name in ("frame", "t", "track_id", "camera_track_id", "label", "prob", "confidence", "r", "gated"):
        np.testing.assert_array_equal(getattr(full, name)[keep], getattr(early, name), err_msg=name)
    # Offline, the decisions near the cut use later frames, so the two runs are allowed to differ.
    assert partners(full) == {21: {1}, 22: {2}}


def test_a_known_clock_offset_is_estimated_removed_and_reported():
    radar, camera = offset_scene(0.2, seed=1)
    out = Labeler(LabelSettings(estimate_offset=True)).run(radar, camera, "offset")
    assert abs(out.offset_s - 0.2) < 1 / CAMERA_FPS and out.offset is not None
    assert out.offset.offset_s == out.offset_s and out.offset.scores.shape == out.offset.offsets_s.shape
    assert np.mean(out.camera_track_id == out.track_id - 9) > 0.99
    plain = Labeler(LabelSettings()).run(radar, camera, "offset")
    assert plain.offset_s == 0.0 and plain.offset is None


def test_labeled_set_rows_fields_and_tables():
    radar, camera = scene(CROSSING)
    out = Labeler().run(radar, camera, "fields")
    n, c = len(out), len(CLASSES)
    assert out.where == "fields" and out.classes == CLASSES
    for name, dtype, shape in (
        ("frame", np.int64, (n,)), ("t", np.float64, (n,)), ("track_id", np.int64, (n,)),
        ("camera_track_id", np.int64, (n,)), ("label", np.int64, (n,)), ("prob", np.float32, (n, c)),
        ("confidence", np.float32, (n,)), ("r", np.float32, (n,)), ("gated", np.bool_, (n,)),
        ("distance_m", np.float32, (n,)),
    ):  # fmt: skip
        value = getattr(out, name)
        assert value.dtype == dtype and value.shape == shape, name
    # Rows are radar samples: their (frame, t, track) triples exist in the radar table.
    radar_rows = set(zip(radar.frame.tolist(), radar.t.tolist(), radar.track_id.tolist(), strict=True))
    assert set(zip(out.frame.tolist(), out.t.tolist(), out.track_id.tolist(), strict=True)) <= radar_rows
    np.testing.assert_allclose(out.prob.sum(axis=1), 1.0, atol=1e-6)
    assert ((out.confidence >= 0) & (out.confidence <= 1)).all()
    np.testing.assert_array_equal(out.label, np.argmax(out.prob, axis=1))
    cols = out.to_columns()
    assert set(cols) == {"frame", "t", "track_id", "camera_track_id", "label", "prob", "confidence", "r", "gated",
                         "distance_m", "classes"}  # fmt: skip
    # The association table's spans cover the labeled samples' times (within a camera frame).
    table = out.associations
    for m in (21, 22):
        rows = table.radar_track_id == m
        times = out.t[out.track_id == m]
        assert times.min() >= table.t_start[rows].min() - 1 / CAMERA_FPS
        assert times.max() <= table.t_end[rows].max() + 1 / CAMERA_FPS
    assert (table.num_frames > 0).all() and len(out.windows) > 0
    assert set(table.to_columns()) == {f.name for f in dataclasses.fields(table)}
    assert all(len(v) == len(table) for v in table.to_columns().values())
    assert all(len(v) == len(out.windows) for v in out.windows.to_columns().values())
    np.testing.assert_allclose(out.windows.t_end - out.windows.t_start, (out.settings.window - 1) / CAMERA_FPS)


def test_labels_for_a_radar_table_are_dense_with_minus_one_where_unlabeled():
    radar, camera = scene(CROSSING)
    late = camera.select(np.flatnonzero(camera.t >= 2.0))
    out = Labeler().run(radar, late, "dense")
    label, prob, confidence = out.labels_for(radar.frame, radar.track_id)
    assert label.shape == (len(radar),) and prob.shape == (len(radar), len(CLASSES))
    # By hand: a radar row is labeled iff (frame, track) is a row of the set, with that row's values.
    index = {(f, m): i for i, (f, m) in enumerate(zip(out.frame.tolist(), out.track_id.tolist(), strict=True))}
    for q, (f, m) in enumerate(zip(radar.frame.tolist(), radar.track_id.tolist(), strict=True)):
        i = index.get((f, m))
        if i is None:
            assert label[q] == -1 and confidence[q] == 0 and not prob[q].any()
        else:
            assert label[q] == out.label[i] and confidence[q] == out.confidence[i]
            np.testing.assert_array_equal(prob[q], out.prob[i])
    assert (label == -1).any() and (label >= 0).any()
    # A radar table object (such as TrackFrames) converts directly.
    same = RadarTracks.from_table(radar, where="dense")
    np.testing.assert_array_equal(same.frame, radar.frame)


def test_radar_samples_beyond_the_camera_coverage_are_left_out():
    radar, camera = scene(CROSSING)
    late = camera.select(np.flatnonzero(camera.t >= 2.0))  # the camera starts 2 s late
    out = Labeler().run(radar, late, "coverage")
    assert out.t.min() >= 2.0 and len(out) > 0


def where_error(fn) -> str:
    with pytest.raises(DataFormatError) as info:
        fn()
    message = str(info.value)
    assert "\n" not in message
    return message


def test_bad_inputs_raise_one_line_errors_naming_the_session():
    radar, camera = scene(CROSSING)
    run = Labeler().run
    assert where_error(lambda: run(RadarTracks.empty(), camera, "s07")).startswith("s07: radar tracks are empty")
    assert where_error(lambda: run(radar, CameraTracks.empty(CLASSES), "s07")).startswith(
        "s07: camera tracks are empty"
    )

    def mutated(name, index, value, source):
        copy = source.select(np.arange(len(source)))  # a validated copy, then changed behind its back
        arr = getattr(copy, name).copy()
        arr[index] = value
        object.__setattr__(copy, name, arr)
        return copy

    bad_t = mutated("t", 5, radar.t[2], radar)  # a track's time goes backwards (set after construction)
    assert re.match(r"s07: radar track \d+ has t=.*strictly increasing", where_error(lambda: run(bad_t, camera, "s07")))
    nan_x = mutated("x", 3, np.nan, radar)
    assert "s07: radar tracks column 'x'" in where_error(lambda: run(nan_x, camera, "s07"))
    nan_ground = mutated("ground", (4, 0), np.nan, camera)
    assert "s07: camera tracks 'ground' is not finite at row 4" in where_error(lambda: run(radar, nan_ground, "s07"))
    back = camera.t.copy()
    back[[0, 2]] = back[[2, 0]]  # track 1's first two rows swapped in time
    swapped = dataclasses.replace(camera, t=back)
    assert "strictly increasing" in where_error(lambda: run(radar, swapped, "s07"))
    shifted = dataclasses.replace(camera, t=camera.t + 1000.0)
    message = where_error(lambda: run(radar, shifted, "s07"))
    assert message.startswith("s07: ") and "do not overlap" in message


def test_a_session_shorter_than_one_window_gives_an_empty_labeled_set():
    radar, camera = scene(CROSSING)
    short = camera.select(np.flatnonzero(camera.t < 0.5))  # 8 camera frames < window 15
    out = Labeler().run(radar, short, "short")
    assert len(out) == 0 and out.prob.shape == (0, len(CLASSES)) and len(out.associations) == 0


def test_default_yaml_lists_every_setting_with_a_comment_and_builds_the_defaults():
    path = config_dir() / "label" / "default.yaml"
    node = OmegaConf.load(path)
    settings = to_settings(LabelSettings, node, "label")
    assert dataclasses.asdict(settings) == dataclasses.asdict(LabelSettings())
    fields = [f.name for f in dataclasses.fields(LabelSettings)]
    assert list(node.keys()) == fields
    for line_ in path.read_text().splitlines():
        if line_ and not line_.startswith("#"):
            assert "#" in line_, f"no comment: {line_}"


@pytest.mark.parametrize(
    "override, key",
    [
        ({"window": 2}, "label.window"),
        ({"assign": "greedy"}, "label.assign"),
        ({"still": "maybe"}, "label.still"),
        ({"min_abs_r": 1.5}, "label.min_abs_r"),
        ({"max_distance_m": 0.0}, "label.max_distance_m"),
        ({"min_motion_mps": 0.0}, "label.min_motion_mps"),
        ({"distance_weight": -1.0}, "label.distance_weight"),
        ({"offset_step_s": 0.0}, "label.offset_step_s"),
        ({"offset_step_s": 0.8}, "label.offset_step_s"),
        ({"label_smoothing_s": -0.1}, "label.label_smoothing_s"),
        ({"extend_s": -1.0}, "label.extend_s"),
        ({"windw": 15}, "label.windw"),
        ({"window": "many"}, "label.window"),
    ],
)
def test_bad_settings_raise_config_errors_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=re.escape(key)):
        to_settings(LabelSettings, override, "label")
