"""LabeledWindows / LabeledDataModule on hand-built track frames: windows stay inside one track's run of
consecutive frames, the centre-label rule, points padding and masks, dB-map layout and normalisation,
augmentation, the by-session split check, and batches that fit every student's input spec."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hydra.utils import instantiate
from labeled_frames import S, make_frames
from omegaconf import OmegaConf
from student_configs import classifier_configs

from radteach.data.labeled import (
    LabeledDataModule,
    LabeledSession,
    LabeledWindows,
    collate_labeled,
    needed_inputs,
)
from radteach.errors import ConfigError, DataFormatError

# Track 1: frames 0-5, a missing frame 6, frames 7-11; track 2: frames 2-9.
TRACKS = {1: [0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11], 2: list(range(2, 10))}


def _session(labels_of=lambda track, frame: 0, name="s0", **kw) -> LabeledSession:
    frames = make_frames(TRACKS, **kw)
    labels = np.array([labels_of(int(t), int(f)) for t, f in zip(frames.track_id, frames.frame, strict=True)])
    return LabeledSession(frames, labels, session=name)


def _window_codes(ds: LabeledWindows) -> list[tuple[int, int]]:
    """(track, first frame) of every window, read back from the rd values (norm none)."""
    out = []
    for i in range(len(ds)):
        rd = ds[i]["rd"]
        codes = rd[:, 0, 0].numpy().astype(int)
        assert (np.diff(codes) == 1).all(), codes  # consecutive frames of one track
        out.append((int(codes[0]) // 100, int(codes[0]) % 100))
    return out


def test_windows_never_cross_a_track_or_a_frame_gap():
    ds = LabeledWindows([_session()], window=3, stride=1, norm="none")
    expected = [(1, f) for f in (0, 1, 2, 3, 7, 8, 9)] + [(2, f) for f in range(2, 8)]
    assert sorted(_window_codes(ds)) == sorted(expected)
    metas = sorted((ds[i]["meta"]["track_id"], ds[i]["meta"]["start_frame"]) for i in range(len(ds)))
    assert metas == sorted(expected)


def test_stride_counts_from_the_start_of_each_run():
    ds = LabeledWindows([_session()], window=3, stride=2, norm="none")
    expected = [(1, 0), (1, 2), (1, 7), (1, 9), (2, 2), (2, 4), (2, 6)]
    assert sorted(_window_codes(ds)) == expected


def test_a_run_shorter_than_the_window_gives_nothing():
    ds = LabeledWindows([_session()], window=7, stride=1, norm="none")
    assert sorted(_window_codes(ds)) == [(2, 2), (2, 3)]  # track 1's runs have 6 and 5 frames


def test_context_adds_rows_each_side_and_keeps_the_windows_and_labels():
    def labels_of(track, frame):
        return frame % 3

    plain = LabeledWindows([_session(labels_of)], window=3, stride=1, norm="none")
    ds = LabeledWindows([_session(labels_of)], window=3, stride=1, norm="none", context=2)
    np.testing.assert_array_equal(ds.index, plain.index)  # the same windows: the same test population
    np.testing.assert_array_equal(ds.labels, plain.labels)
    by_start = {(ds[i]["meta"]["track_id"], ds[i]["meta"]["start_frame"]): ds[i] for i in range(len(ds))}
    # Track 2 runs over frames 2-9; its window at frames 5-7 sees frames 3-9, all inside the run.
    item = by_start[(2, 5)]
    np.testing.assert_array_equal(item["rd"][:, 0, 0].numpy(), [203, 204, 205, 206, 207, 208, 209])
    assert item["mask"].all(axis=1).all() and int(item["label"]) == 6 % 3
    # Its window at frames 2-4 starts the run: two frames before it repeat frame 2, with no points.
    item = by_start[(2, 2)]
    np.testing.assert_array_equal(item["rd"][:, 0, 0].numpy(), [202, 202, 202, 203, 204, 205, 206])
    np.testing.assert_array_equal(item["mask"].any(axis=1).numpy(), [False, False, True, True, True, True, True])
    assert (item["points"][:2] == 0).all() and int(item["label"]) == 3 % 3
    with pytest.raises(ConfigError, match="context"):
        LabeledWindows([_session()], window=3, context=-1)


def test_frame_labels_are_each_rows_own_and_minus_one_past_the_run():
    def labels_of(track, frame):
        return -1 if frame == 6 else frame % 3

    frames = make_frames(TRACKS)
    labels = np.array([labels_of(int(t), int(f)) for t, f in zip(frames.track_id, frames.frame, strict=True)])
    weights = frames.frame.astype(np.float32) / 10
    ds = LabeledWindows([LabeledSession(frames, labels, weights=weights, session="a")], window=3, stride=1,
                        norm="none", context=2)
    by_start = {(ds[i]["meta"]["track_id"], ds[i]["meta"]["start_frame"]): ds[i] for i in range(len(ds))}
    # Track 2 (frames 2-9), window at 2-4: two rows before the run, then frames 2..6 (6 unlabeled).
    item = by_start[(2, 2)]
    np.testing.assert_array_equal(item["frame_label"].numpy(), [-1, -1, 2, 0, 1, 2, -1])
    np.testing.assert_allclose(item["frame_weight"].numpy(), [0.2, 0.2, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert int(item["label"]) == 3 % 3  # the window's own label is still its centre row's
    unweighted = LabeledWindows([_session()], window=3, stride=1, norm="none", context=2)[0]
    np.testing.assert_array_equal(unweighted["frame_weight"].numpy(), np.ones(7))


def test_label_is_the_centre_rows_and_unlabeled_centres_are_skipped():
    # Track 1 labelled frame % 3, except frame 4 (unlabeled); track 2 all class 2.
    def labels_of(track, frame):
        return 2 if track == 2 else (-1 if frame == 4 else frame % 3)

    ds = LabeledWindows([_session(labels_of)], window=3, stride=1, norm="none")
    got = {(ds[i]["meta"]["track_id"], ds[i]["meta"]["start_frame"]): int(ds[i]["label"]) for i in range(len(ds))}
    # Track 1 window starting at f has its centre at f + 1; the window at 3 (centre 4) is skipped.
    expected = {(1, 0): 1, (1, 1): 2, (1, 2): 0, (1, 7): 2, (1, 8): 0, (1, 9): 1}
    expected.update({(2, f): 2 for f in range(2, 8)})
    assert got == expected
    np.testing.assert_array_equal(np.sort(ds.labels), np.sort(list(expected.values())))
    # Even window: the later of the two middle rows (start + 2).
    ds4 = LabeledWindows([_session(labels_of)], window=4, stride=1, norm="none")
    got4 = {(ds4[i]["meta"]["track_id"], ds4[i]["meta"]["start_frame"]): int(ds4[i]["label"]) for i in range(len(ds4))}
    assert got4[(1, 0)] == 2 and (1, 2) not in got4 and got4[(1, 7)] == 0


def test_majority_rule():
    # Track 1: frames 0,1 class 0, frames 2.. class 1 -> windows (0,1,2): centre 0 holds 2 of 3 -> kept;
    # (1,2,3): centre 1 holds 2 of 3 -> kept. Track 2: labels cycle 0,1,2 -> no window has a majority.
    def labels_of(track, frame):
        return (0 if frame < 2 else 1) if track == 1 else frame % 3

    plain = LabeledWindows([_session(labels_of)], window=3, stride=1, norm="none")
    major = LabeledWindows([_session(labels_of)], window=3, stride=1, norm="none", require_majority=True)
    assert len(plain) == 13
    starts = sorted((major[i]["meta"]["track_id"], major[i]["meta"]["start_frame"]) for i in range(len(major)))
    assert starts == [(1, f) for f in (0, 1, 2, 3, 7, 8, 9)]


def test_points_padding_mask_and_subsampling():
    counts = {0: 0, 1: 1, 2: 5, 3: 2}  # by frame % 4; frame 0 and 4: a coasted track (no points)

    def ppr(track, frame):
        return counts[frame % 4]

    sess = _session(points_per_row=ppr)
    ds = LabeledWindows([sess], window=3, stride=1, max_points=3, norm="none", seed=7)
    for i in range(len(ds)):
        item = ds[i]
        pts, mask = item["points"], item["mask"]
        track, start = item["meta"]["track_id"], item["meta"]["start_frame"]
        want = [min(counts[(start + t) % 4], 3) for t in range(3)]
        assert pts.shape == (3, max(max(want), 1), 5) and mask.dtype == torch.bool
        assert mask.sum(dim=1).tolist() == want
        assert (pts[~mask] == 0).all()
        for t in range(3):
            real = pts[t][mask[t]]
            assert (real[:, 0] == 100 * track + start + t).all()  # the points of this track and frame
            k = real[:, 1].numpy()
            assert (np.diff(k) > 0).all() and set(k) <= set(range(counts[(start + t) % 4]))  # subset, in order
    # Deterministic for a seed: the same frame keeps the same points in every window and a new dataset.
    again = LabeledWindows([sess], window=3, stride=1, max_points=3, norm="none", seed=7)
    for i in range(len(ds)):
        torch.testing.assert_close(ds[i]["points"], again[i]["points"])
    picks = {s: LabeledWindows([sess], window=3, stride=1, max_points=3, norm="none", seed=s)[0] for s in range(8)}
    frame2 = {
        tuple(it["points"][2 - it["meta"]["start_frame"], :, 1].tolist())
        for it in picks.values()
        if it["meta"]["start_frame"] == 0 and it["meta"]["track_id"] == 1
    }
    assert len(frame2) > 1  # seeds choose different subsets of the 5 points


def test_collate_pads_points_across_the_batch():
    def ppr(track, frame):
        return 1 if track == 1 else 4

    ds = LabeledWindows([_session(points_per_row=ppr)], window=3, stride=1, norm="none")
    one = next(i for i in range(len(ds)) if ds[i]["meta"]["track_id"] == 1)
    four = next(i for i in range(len(ds)) if ds[i]["meta"]["track_id"] == 2)
    assert ds[one]["points"].shape[1] == 1 and ds[four]["points"].shape[1] == 4
    batch = collate_labeled([ds[one], ds[four]])
    assert batch["points"].shape == (2, 3, 4, 5) and batch["mask"].shape == (2, 3, 4)
    assert batch["mask"][0].sum(dim=1).tolist() == [1, 1, 1] and batch["mask"][0, :, 0].all()
    assert (batch["points"][0, :, 1:] == 0).all()
    assert batch["mask"][1].all()
    assert batch["label"].dtype == torch.int64 and batch["weight"].shape == (2,)
    assert [m["track_id"] for m in batch["meta"]] == [1, 2]


def test_speed_is_the_tracks_ground_speed_per_frame():
    session = _session()
    frames = session.frames
    frames.vx = 0.1 * frames.frame.astype(np.float64)  # speed of row = hypot(0.1 f, 0.2) by hand
    frames.vy = np.full(len(frames.frame), 0.2)
    ds = LabeledWindows([session], window=3, stride=1, norm="none")
    for i in range(len(ds)):
        first = ds[i]["meta"]["start_frame"]
        expected = [np.hypot(0.1 * f, 0.2) for f in range(first, first + 3)]
        np.testing.assert_allclose(ds[i]["speed"].numpy(), expected, rtol=1e-6)
    assert "speed" not in LabeledWindows([session], window=3, inputs=("spec",), norm="none")[0]


def test_rd_and_spec_layout():
    ds = LabeledWindows([_session()], window=4, stride=1, norm="none")
    item = ds[0]
    track, start = item["meta"]["track_id"], item["meta"]["start_frame"]
    assert item["rd"].shape == (4, 64, 16) and item["rd"].dtype == torch.float32
    assert item["spec"].shape == (4 * S, 64) and item["spec"].dtype == torch.float32
    for t in range(4):
        for s in range(S):  # column s of frame t at row t * S + s
            assert (item["spec"][t * S + s] == 100 * track + start + t + s / 4).all()
    assert item["meta"]["start_time"] == pytest.approx(0.05 * start)
    assert item["meta"]["centre_time"] == pytest.approx(0.05 * (start + 2))


def test_normalisation():
    sess = _session()
    codes = (100 * sess.frames.track_id + sess.frames.frame).astype(np.float64)
    spec_values = (codes[:, None] + np.arange(S)[None, :] / 4).ravel()
    ds = LabeledWindows([sess], window=3, stride=1)  # standard, constants measured on the rows
    assert ds.stats["rd_mean"] == pytest.approx(codes.mean()) and ds.stats["rd_std"] == pytest.approx(codes.std())
    assert ds.stats["spec_mean"] == pytest.approx(spec_values.mean())
    assert ds.stats["spec_std"] == pytest.approx(spec_values.std())
    fixed = {"rd_mean": 100.0, "rd_std": 2.0, "spec_mean": 50.0, "spec_std": 4.0}
    ds = LabeledWindows([sess], window=3, stride=1, stats=fixed)
    raw = LabeledWindows([sess], window=3, stride=1, norm="none")
    torch.testing.assert_close(ds[0]["rd"], (raw[0]["rd"] - 100) / 2)
    torch.testing.assert_close(ds[0]["spec"], (raw[0]["spec"] - 50) / 4)
    per = LabeledWindows([sess], window=3, stride=1, norm="sample")[0]["spec"]
    assert float(per.mean()) == pytest.approx(0.0, abs=1e-5) and float(per.std(unbiased=False)) == pytest.approx(1.0)


def test_augmentation_rotates_jitters_and_shifts_within_the_run():
    def ppr(track, frame):
        return 3

    sess = _session(points_per_row=ppr)
    torch.manual_seed(0)
    plain = LabeledWindows([sess], window=3, stride=1, norm="none")
    aug = LabeledWindows([sess], window=3, stride=1, norm="none", augment=True, jitter_m=0.0, time_shift=1)
    shifts = set()
    for i in range(len(plain)):
        for _ in range(4):
            a, p = aug[i], plain[i]
            assert a["label"] == p["label"] and a["mask"].all()
            code = int(a["rd"][0, 0, 0])
            shift = code - int(p["rd"][0, 0, 0])
            shifts.add(shift)
            assert abs(shift) <= 1 and (np.diff(a["rd"][:, 0, 0].numpy()) == 1).all()  # still one run
            # Rotation about the vertical keeps each point's horizontal radius and its z, velocity, SNR.
            if shift == 0:
                torch.testing.assert_close(a["points"][..., :2].norm(dim=-1), p["points"][..., :2].norm(dim=-1))
                torch.testing.assert_close(a["points"][..., 2:], p["points"][..., 2:])
                assert not torch.allclose(a["points"][..., :2], p["points"][..., :2])  # but turned
    assert shifts == {-1, 0, 1}
    jit = LabeledWindows(
        [sess], window=3, stride=1, norm="none", augment=True, rotate_rad=0.0, time_shift=0, jitter_m=0.01
    )
    d = jit[0]["points"][..., :3] - plain[0]["points"][..., :3]
    assert 0.003 < float(d.std()) < 0.03 and (jit[0]["points"][..., 3:] == plain[0]["points"][..., 3:]).all()


def test_probs_and_weights_come_from_the_centre_row():
    frames = make_frames(TRACKS)
    n = len(frames)
    probs = np.tile(np.array([[1.0, 1.0, 2.0]], np.float32), (n, 1))  # not normalised: 0.25, 0.25, 0.5
    weights = frames.frame.astype(np.float32) / 10
    sess = LabeledSession(frames, np.zeros(n, np.int64), probs=probs, weights=weights, session="a")
    ds = LabeledWindows([sess], window=3, stride=1, norm="none")
    for i in range(len(ds)):
        item = ds[i]
        torch.testing.assert_close(item["prob"], torch.tensor([0.25, 0.25, 0.5]))
        assert float(item["weight"]) == pytest.approx((item["meta"]["start_frame"] + 1) / 10)
    no_extra = LabeledWindows([_session()], window=3, stride=1, norm="none")[0]
    assert "prob" not in no_extra and float(no_extra["weight"]) == 1.0


def test_bad_input_names_the_field():
    frames = make_frames(TRACKS)
    with pytest.raises(DataFormatError, match="labels"):
        LabeledSession(frames, np.zeros(3, np.int64), session="x")
    with pytest.raises(DataFormatError, match="probs"):
        LabeledSession(frames, np.zeros(len(frames), np.int64), probs=np.zeros((2, 3)), session="x")
    with pytest.raises(ConfigError, match="window"):
        LabeledWindows([_session()], window=0)
    with pytest.raises(ConfigError, match="norm"):
        LabeledWindows([_session()], norm="minmax")


def _module(**kw) -> LabeledDataModule:
    return LabeledDataModule(
        train=[_session(name="a"), _session(lambda t, f: f % 3, name="b")],
        val=[_session(name="c")],
        test=[_session(name="d")],
        class_names=["x", "y", "z"],
        window=4,
        stride=1,
        batch_size=4,
        **kw,
    )


def test_datamodule_splits_by_session_and_shares_the_training_constants():
    with pytest.raises(ConfigError, match="session a"):
        LabeledDataModule(train=[_session(name="a")], val=[_session(name="a")], class_names=["x"])
    with pytest.raises(DataFormatError, match="label 2"):
        LabeledDataModule(train=[_session(lambda t, f: 2, name="a")], val=[], class_names=["x", "y"])
    unlabeled = LabeledDataModule(
        train=[_session(name="a")], val=[_session(lambda t, f: -1, name="dark")], class_names=["x"], window=4
    )
    with pytest.raises(ConfigError, match=r"validation sessions \(dark\) give no labeled windows"):
        unlabeled.setup("fit")
    dm = _module()
    dm.setup("fit")
    dm.setup("test")
    assert dm.num_classes == 3 and dm.class_names == ["x", "y", "z"] and dm.num_features == 5
    assert dm.test_root == ["d"]
    assert dm.val_set.stats == dm.train_set.stats == dm.test_set.stats
    assert dm.train_set.augment and not dm.val_set.augment
    batches = list(dm.train_dataloader())
    assert all(len(b["label"]) == 4 for b in batches)  # the last partial batch is dropped
    val = list(dm.val_dataloader())
    assert sum(len(b["label"]) for b in val) == len(dm.val_set)
    assert {m["session"] for b in dm.test_dataloader() for m in b["meta"]} == {"d"}


STUDENTS = classifier_configs()  # the detectors read camera images (tests/models/test_yolox.py)


@pytest.mark.parametrize("path", STUDENTS, ids=lambda p: p.stem)
def test_batches_fit_every_students_input_spec(path):
    torch.manual_seed(0)
    model = instantiate(OmegaConf.load(path), num_classes=3, in_features=5).eval()
    dm = _module(max_points=4, inputs=needed_inputs(model.input_spec))
    dm.check_inputs(model.input_spec)
    dm.setup("fit")
    batch = next(iter(dm.val_dataloader()))
    for key, shape in model.input_spec.shapes.items():
        have = tuple(batch[key].shape[1:])
        assert len(have) == len(shape) and all(s in (-1, h) for s, h in zip(shape, have, strict=True)), key
    assert set(batch) - {"label", "weight", "frame_label", "frame_weight", "meta"} == set(model.input_spec.shapes) | (
        {"points", "mask"} if "points" in model.input_spec.shapes else set()
    )
    with torch.no_grad():
        logits = model(batch)
    assert logits.shape == (len(batch["label"]), 3) and torch.isfinite(logits).all()


def test_check_inputs_refuses_a_missing_key_or_size():
    from radteach.models.base import InputSpec

    dm = _module(inputs=("points",))
    with pytest.raises(ConfigError, match="rd"):
        dm.check_inputs(InputSpec({"rd": (-1, 64, 16)}))
    dm = _module()
    with pytest.raises(ConfigError, match="spec"):
        dm.check_inputs(InputSpec({"spec": (-1, 128)}))
