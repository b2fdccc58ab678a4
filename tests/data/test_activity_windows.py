"""Activity training windows (radteach.data.activity_windows): the flip exchanges left and right, the pose
noise grows with the person, clean windows are exactly what the classifier sees at inference, and
`train_activity` writes weights the classifier loads."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from radteach.camera.activity import ActivityClassifier, WindowSettings, sample_windows, window_inputs
from radteach.camera.train_activity import ActivityTrainSettings, class_weights, train_activity
from radteach.coco import COCO17_NAMES
from radteach.data.activity_windows import (
    ActivitySequence,
    ActivityWindows,
    AugmentSettings,
    corrupt_pose,
    flip_pose,
)
from radteach.errors import ConfigError, DataFormatError

K = {name: i for i, name in enumerate(COCO17_NAMES)}


def _sequence(n: int, label: int, rng: np.random.Generator, speed: float = 1.0, name: str = "") -> ActivitySequence:
    """A crude person: keypoints spread over a box that drifts; label-dependent swing so classes differ."""
    t = np.arange(n) / 15.0
    cx = 100 + 20 * speed * t
    base = rng.uniform(-0.3, 0.3, (17, 2))
    swing = np.sin(2 * np.pi * (1 + label) * t)[:, None, None] * 0.1
    kp = np.zeros((n, 17, 3), np.float32)
    kp[..., 0] = cx[:, None] + 100 * (base[:, 0] + swing[..., 0])
    kp[..., 1] = 120 + 100 * base[:, 1]
    kp[..., 2] = 0.9
    box = np.column_stack([cx - 40, np.full(n, 60.0), cx + 40, np.full(n, 180.0)])
    ground = np.column_stack([speed * t, np.full(n, 3.0)])
    return ActivitySequence(kp, box, t, np.full(n, label), ground, name)


def test_flip_exchanges_left_and_right_and_mirrors_u():
    kp = np.zeros((1, 17, 3), np.float32)
    kp[0, :, 0] = np.arange(17) * 3.0
    kp[0, :, 1] = np.arange(17) * 5.0
    kp[0, :, 2] = np.linspace(0.1, 0.9, 17)
    box = np.array([[10.0, 0.0, 40.0, 90.0]], np.float32)
    fk, fb = flip_pose(kp, box, 30.0)
    for a, b in (("left_wrist", "right_wrist"), ("left_ankle", "right_ankle"), ("left_eye", "right_eye")):
        i, j = K[a], K[b]
        assert fk[0, i, 0] == pytest.approx(60.0 - kp[0, j, 0])  # u mirrored about 30
        assert fk[0, i, 1] == kp[0, j, 1] and fk[0, i, 2] == kp[0, j, 2]  # v and score travel with it
    assert fk[0, K["nose"], 0] == pytest.approx(60.0 - kp[0, K["nose"], 0])
    np.testing.assert_allclose(fb, [[20.0, 0.0, 50.0, 90.0]])
    again = flip_pose(fk, fb, 30.0)
    np.testing.assert_allclose(again[0], kp)
    np.testing.assert_allclose(again[1], box)


def test_pose_noise_is_proportional_to_the_person_size():
    rng = np.random.default_rng(0)
    kp = np.zeros((4, 8, 17, 3), np.float32)
    kp[..., :2] = rng.uniform(0, 50, (4, 8, 17, 2))
    kp[..., 2] = 0.9
    box = np.tile(np.array([0, 0, 30, 40], np.float32), (4, 8, 1))
    aug = AugmentSettings(jitter=0.05, outlier=0.0, swap=0.0, drop=0.0, drop_frame=0.0, box_jitter=0.02)
    small = corrupt_pose(kp, box, None, aug, np.random.default_rng(7), 0.2)
    big = corrupt_pose(kp * [4, 4, 1], box * 4, None, aug, np.random.default_rng(7), 0.2)
    d_small = small[0][..., :2] - kp[..., :2]
    d_big = big[0][..., :2] - 4 * kp[..., :2]
    np.testing.assert_allclose(d_big, 4 * d_small, rtol=1e-3, atol=1e-3)
    assert np.abs(d_small).mean() > 0.1  # it does move the keypoints
    np.testing.assert_allclose(big[1] - 4 * box, 4 * (small[1] - box), rtol=1e-3, atol=1e-3)


def test_clean_windows_are_the_classifiers_inputs():
    rng = np.random.default_rng(1)
    seq = _sequence(25, 2, rng)
    s = WindowSettings(window=12, image_channels=4, image_size=32)
    for inputs in ("image", "sequence"):
        ds = ActivityWindows([seq], s, inputs, augment=None)
        batch = ds.__getitems__(list(range(len(ds))))
        want = window_inputs(*sample_windows(seq.keypoints, seq.boxes, seq.ground, seq.times, s), s, inputs)
        for key, value in want.items():
            torch.testing.assert_close(batch[key], value)
        assert (batch["label"] == 2).all()


def test_augmented_batches_are_reproducible_and_labelled_frames_only():
    rng = np.random.default_rng(2)
    seq = _sequence(30, 1, rng)
    seq.labels[:5] = -1  # unlabelled frames get no window
    s = WindowSettings()
    a = ActivityWindows([seq], s, "image", AugmentSettings(), seed=3)
    b = ActivityWindows([seq], s, "image", AugmentSettings(), seed=3)
    assert len(a) == 25
    ba, bb = a.__getitems__([0, 5, 9]), b.__getitems__([0, 5, 9])
    torch.testing.assert_close(ba["image"], bb["image"])
    torch.testing.assert_close(ba["motion"], bb["motion"])
    assert ba["image"].shape == (3, s.image_channels, s.image_size, s.image_size)
    assert a[4]["motion"].shape == (s.window, 9)


def test_bad_sequences_and_settings_are_refused():
    rng = np.random.default_rng(3)
    seq = _sequence(10, 0, rng)
    with pytest.raises(DataFormatError, match="labels"):
        ActivitySequence(seq.keypoints, seq.boxes, seq.times, seq.labels[:5])
    with pytest.raises(ConfigError, match="flip"):
        AugmentSettings(flip=1.5)
    with pytest.raises(ConfigError, match="model"):
        ActivityTrainSettings(model="lstm")


def test_class_weights_balance_the_classes():
    w = class_weights(np.array([100, 10, 0, 50]), balance=1.0)
    assert w[2] == 0.0
    assert w[0] * 100 == pytest.approx(w[1] * 10) == pytest.approx(w[3] * 50)
    assert (w * [100, 10, 0, 50]).sum() == pytest.approx(160)


@pytest.mark.parametrize("model", ["skeleton_cnn", "temporal"])
def test_train_activity_writes_weights_the_classifier_loads(tmp_path, model):
    rng = np.random.default_rng(4)
    train = [_sequence(40, c, rng, speed=1.0 + c) for c in range(4) for _ in range(2)]
    val = [_sequence(30, c, rng, speed=1.0 + c) for c in range(4)]
    settings = ActivityTrainSettings(model=model, epochs=2, epoch_windows=64, batch_size=32,
                                     window={"window": 8, "image_channels": 4, "image_size": 32},
                                     net={"width": 8} if model == "skeleton_cnn" else {"hidden": 16})  # fmt: skip
    out = tmp_path / "act.pt"
    metrics = train_activity(train, val, out, settings)
    assert 0.0 <= metrics["activity/val_acc"] <= 1.0
    assert np.array(metrics["activity/val_confusion"]).sum() == 120
    clf = ActivityClassifier(weights=out)
    assert clf.classes == ("walking", "running", "falling", "unknown")
    assert clf.settings.window == 8
    p = clf.classify(val[0].keypoints, val[0].boxes, val[0].ground, val[0].times)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=1e-5)
    with pytest.raises(FileExistsError):
        train_activity(train, None, out, settings)
