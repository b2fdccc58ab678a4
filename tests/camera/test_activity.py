"""Activity features, skeleton images and the classifier (radteach.camera.activity).

The renderer is checked on pixels against the mapping typed out here; the features against scaling and
shifting the image; the shipped weights on the ground-truth keypoints of freshly planned sessions whose
only activity is known (walking, or running), far better than chance (0.25).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from radteach.camera.activity import (
    CLASSES,
    SEQUENCE_FEATURES,
    ActivityClassifier,
    WindowSettings,
    check_track,
    render_skeletons,
    sample_windows,
    sequence_features,
)
from radteach.coco import COCO17_NAMES
from radteach.errors import ConfigError, DataFormatError, MissingWeightsError
from radteach.models.activity_nets import KeypointTemporalNet, SkeletonImageCnn
from radteach.models.weights import PACKAGE_WEIGHTS, save_weights

K = {name: i for i, name in enumerate(COCO17_NAMES)}


def standing_pose(cx: float, top: float, height: float) -> np.ndarray:
    """COCO-17 keypoints [17, 3] of a rough standing person (u, v px, score 0.9)."""
    rel = {  # (u, v) in body heights from the top centre
        "nose": (0.0, 0.06), "left_eye": (0.02, 0.04), "right_eye": (-0.02, 0.04), "left_ear": (0.04, 0.05),
        "right_ear": (-0.04, 0.05), "left_shoulder": (0.11, 0.18), "right_shoulder": (-0.11, 0.18),
        "left_elbow": (0.14, 0.35), "right_elbow": (-0.14, 0.35), "left_wrist": (0.15, 0.5),
        "right_wrist": (-0.15, 0.5), "left_hip": (0.08, 0.52), "right_hip": (-0.08, 0.52),
        "left_knee": (0.08, 0.75), "right_knee": (-0.08, 0.75), "left_ankle": (0.08, 0.97),
        "right_ankle": (-0.08, 0.97),
    }  # fmt: skip
    kp = np.zeros((17, 3), np.float32)
    for name, (du, dv) in rel.items():
        kp[K[name]] = (cx + du * height, top + dv * height, 0.9)
    return kp


def walking_track(n: int = 30, rng: np.random.Generator | None = None):
    """A person drifting right with jittered keypoints; keypoints [n, 17, 3], boxes [n, 4], ground, times."""
    rng = rng or np.random.default_rng(0)
    kp = np.stack([standing_pose(100 + 3 * i, 40, 120) for i in range(n)])
    kp[..., :2] += rng.normal(0, 2, (n, 17, 2))
    kp[..., 2] = rng.uniform(0.3, 1.0, (n, 17))
    box = np.concatenate([kp[..., :2].min(axis=1) - 5, kp[..., :2].max(axis=1) + 5], axis=1)
    t = np.arange(n) / 15.0 + rng.normal(0, 0.003, n)
    ground = np.column_stack([0.08 * np.arange(n), np.full(n, 4.0)])
    return kp, box, ground, t


def test_renderer_draws_the_limb_where_the_keypoints_are():
    s = WindowSettings(window=16, image_channels=8, image_size=64, image_extent=1.3)
    kp = np.zeros((1, 16, 17, 3), np.float32)
    box = np.tile(np.array([0.0, 0.0, 30.0, 40.0], np.float32), (1, 16, 1))  # diagonal 50 px = person scale
    kp[0, :, :, :2] = (15.0, 20.0)
    kp[0, 8, K["left_shoulder"]] = (15.0, 5.0, 1.0)  # only the left shoulder-hip limb of the centre sample
    kp[0, 8, K["left_hip"]] = (15.0, 35.0, 1.0)
    img = render_skeletons(kp, box, s)
    assert img.shape == (1, 8, 64, 64)
    # Typed out: pixel = ((p − box centre) / 50 / 1.3 + 0.5) · 64 → u = 32, v from 17.2 to 46.8.
    lit = img[0, 4] > 0.5
    assert img[0, [0, 1, 2, 3, 5, 6, 7]].max() == 0.0  # the centre sample is channel C // 2
    rows, cols = np.nonzero(lit)
    assert set(cols) <= {31, 32}
    assert rows.min() in (17, 18) and rows.max() in (46, 47)
    assert lit[18:46, 31:33].any(axis=1).all()  # the whole limb, no gap
    assert img[0, 4, :, :30].max() == 0.0 and img[0, 4, :, 34:].max() == 0.0


def test_renderer_intensity_is_the_weaker_score_and_low_scores_are_not_drawn():
    s = WindowSettings()
    kp = np.zeros((2, s.window, 17, 3), np.float32)
    box = np.tile(np.array([0.0, 0.0, 30.0, 40.0], np.float32), (2, s.window, 1))
    kp[:, :, K["left_shoulder"]] = (15.0, 5.0, 0.9)
    kp[:, :, K["left_hip"]] = (15.0, 35.0, 0.5)
    kp[1, :, K["left_hip"], 2] = s.score_min / 2  # below score_min: the limb is missing
    img = render_skeletons(kp, box, s)
    assert 0.35 < img[0].max() <= 0.5 + 1e-6
    assert img[1].max() == 0.0


def test_features_do_not_change_when_the_image_is_scaled_and_shifted():
    kp, box, ground, t = walking_track()
    s = WindowSettings()
    f1 = sequence_features(*sample_windows(kp, box, ground, t, s), s)
    kp2 = kp.copy()
    kp2[..., :2] = kp[..., :2] * 2.5 + np.array([37.0, -20.0])
    box2 = box * 2.5 + np.array([37.0, -20.0, 37.0, -20.0])
    f2 = sequence_features(*sample_windows(kp2, box2, ground, t, s), s)
    assert f1.shape == (len(t), s.window, SEQUENCE_FEATURES)
    np.testing.assert_allclose(f1, f2, atol=1e-4)
    i1 = render_skeletons(*sample_windows(kp, box, None, t, s)[:2], s)
    i2 = render_skeletons(*sample_windows(kp2, box2, None, t, s)[:2], s)
    assert np.abs(i1 - i2).mean() < 0.01 * max(i1.mean(), 1e-6) + 1e-3


def test_floor_speed_is_measured_in_metres_per_second():
    kp, box, _, t = walking_track()
    t = np.arange(len(t)) / 15.0
    ground = np.column_stack([np.full(len(t), 1.0), 2.0 + 1.3 * t])  # 1.3 m/s away from the camera
    s = WindowSettings()
    f = sequence_features(*sample_windows(kp, box, ground, t, s), s)
    inner = slice(s.window, len(t) - s.window)  # windows away from the track's ends
    np.testing.assert_allclose(f[inner, :, -3], 1.3, rtol=1e-6)  # speed
    np.testing.assert_allclose(f[inner, :, -4], 1.0)  # ground known
    np.testing.assert_allclose(f[inner, :, -1], 0.0, atol=1e-9)  # nothing across the direction of travel
    f_none = sequence_features(*sample_windows(kp, box, None, t, s), s)
    assert (f_none[..., -4:] == 0).all()


def test_low_score_keypoints_read_as_missing():
    kp, box, ground, t = walking_track()
    kp[:, K["left_wrist"], 2] = 0.05
    s = WindowSettings(score_min=0.2)
    f = sequence_features(*sample_windows(kp, box, ground, t, s), s)
    j = K["left_wrist"]
    assert (f[..., 2 * j : 2 * j + 2] == 0).all() and (f[..., 34 + j] == 0).all()
    kp[:, K["left_wrist"], :2] = np.nan  # non-finite: the same
    f2 = sequence_features(*sample_windows(*check_track(kp, box, ground, t), s), s)
    np.testing.assert_allclose(f2, f, atol=1e-6)


@pytest.mark.parametrize(
    ("kp_shape", "box_shape", "message"),
    [((10, 17, 2), (10, 4), r"\[n, 17, 3\]"), ((10, 18, 3), (10, 4), r"\[n, 17, 3\]"), ((10, 51), (10, 4), "17"),
     ((10, 17, 3), (9, 4), r"\[10, 4\]")],
)  # fmt: skip
def test_bad_track_shapes_are_clear_errors(kp_shape, box_shape, message):
    with pytest.raises(DataFormatError, match=message):
        check_track(np.zeros(kp_shape), np.ones(box_shape))


def test_times_must_increase():
    kp, box, ground, t = walking_track(5)
    with pytest.raises(DataFormatError, match="do not increase"):
        check_track(kp, box, ground, t[::-1])


def test_missing_weights_say_how_to_make_them(tmp_path):
    with pytest.raises(MissingWeightsError, match=r"python -m radteach train \+exp=teacher_synth"):
        ActivityClassifier(weights=tmp_path / "nope.pt")


def _random_classifier(tmp_path, model: str) -> ActivityClassifier:
    torch.manual_seed(0)
    s = WindowSettings(window=12, image_channels=4, image_size=32)
    if model == "image":
        kwargs = {"num_classes": 4, "in_channels": 4, "image_size": 32, "motion_features": 9, "width": 8}
        net = SkeletonImageCnn(**kwargs)
    else:
        kwargs = {"num_classes": 4, "in_features": SEQUENCE_FEATURES, "hidden": 16}
        net = KeypointTemporalNet(**kwargs)
    meta = {"classes": list(CLASSES), "window": dataclasses.asdict(s), "inputs": model}
    path = save_weights(net.eval(), tmp_path / f"{model}.pt", kwargs, meta)
    return ActivityClassifier(weights=path, batch_size=7)


@pytest.mark.parametrize("model", ["image", "sequence"])
def test_classify_gives_probabilities_for_every_frame(tmp_path, model):
    clf = _random_classifier(tmp_path, model)
    kp, box, ground, t = walking_track(20)
    p = clf.classify(kp, box, ground, t)
    assert p.shape == (20, 4) and p.dtype == np.float32
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=1e-5)
    # Batching does not change the answer; one-frame tracks, no ground and no times are fine.
    clf.batch_size = 256
    np.testing.assert_allclose(clf.classify(kp, box, ground, t), p, atol=1e-5)
    assert clf.classify(kp[:1], box[:1]).shape == (1, 4)
    assert clf.classify(kp[:0], box[:0]).shape == (0, 4)


def test_a_window_other_than_the_trained_one_is_refused(tmp_path):
    path = _random_classifier(tmp_path, "sequence").meta  # noqa: F841 (writes the file)
    with pytest.raises(ConfigError, match="trained with window=12"):
        ActivityClassifier(weights=tmp_path / "sequence.pt", window=16)


# ---------------------------------------------------------------- the shipped weights

SHIPPED = [
    name for name in ("teacher_activity.pt", "teacher_activity_skeleton.pt") if (PACKAGE_WEIGHTS / name).is_file()
]


def _planned_sequences(activity: str, seed: int):
    from radteach.config import compose, to_settings
    from radteach.eval.activity_data import kinematic_truth, sequences_from_truth
    from radteach.sim.settings import EnvSettings, SimSettings

    mix = {a: float(a == activity) for a in CLASSES}
    cfg = compose("simulate", ["env=indoor_normal", "out=unused", f"sim.seed={seed}", "sim.duration_s=8",
                               "sim.num_people=1", *(f"sim.activity_mix.{a}={w}" for a, w in mix.items())])  # fmt: skip
    sim = to_settings(SimSettings, cfg.sim, "sim")
    env = to_settings(EnvSettings, cfg.env, "env")
    truth, calib = kinematic_truth(sim, env)
    return sequences_from_truth(truth, calib, f"{activity}{seed}")


@pytest.mark.skipif(not SHIPPED, reason="no shipped activity weights in radteach/weights/: train +exp=teacher_synth")
@pytest.mark.parametrize("weights", SHIPPED)
@pytest.mark.parametrize(("activity", "seed"), [("walking", 4711), ("running", 4712)])
def test_shipped_weights_recognise_a_freshly_simulated_person(weights, activity, seed):
    clf = ActivityClassifier(weights=weights)
    seqs = _planned_sequences(activity, seed)
    want = CLASSES.index(activity)
    labels = np.concatenate([s.labels for s in seqs])
    assert (labels == want).mean() > 0.5  # the plan really is mostly this activity
    pred = np.concatenate([clf.classify(s.keypoints, s.boxes, s.ground, s.times).argmax(axis=1) for s in seqs])
    assert len(pred) >= 30
    assert (pred == labels).mean() > 0.75
