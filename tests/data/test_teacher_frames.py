"""Teacher training datasets: CenterNet targets where the boxes are, pose heatmaps that decode back
to the keypoints through `SyntheticPose`'s own crop geometry, flips that swap left and right."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from radteach.camera.pose import crop_affine
from radteach.coco import COCO17_FLIP
from radteach.data.teacher_frames import (
    DetectionFrames,
    EpochSampler,
    FrameTargets,
    PeoplePaster,
    PoseCrops,
    has_bent_arm,
    stack_sessions,
)
from radteach.errors import DataFormatError
from radteach.models.teacher_nets import decode_heatmaps


def scene(n_frames: int = 2):
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 255, size=(n_frames, 240, 320, 3), dtype=np.uint8)
    box = np.array([[100, 40, 140, 200], [200, 100, 230, 160]], np.float32)
    kp = np.zeros((2, 17, 3), np.float32)
    kp[0, :, 0] = np.linspace(105, 135, 17)
    kp[0, :, 1] = np.linspace(45, 195, 17)
    kp[1, :, 0] = np.linspace(205, 225, 17)
    kp[1, :, 1] = np.linspace(105, 155, 17)
    kp[:, :, 2] = 2
    kp[0, 3, 2] = 0  # out of the image
    kp[0, 4, 2] = 1  # hidden
    return frames, FrameTargets(np.array([0, 0]), box, kp, np.array([False, True]))


def test_detection_targets_without_augmentation():
    frames, t = scene()
    item = DetectionFrames(frames, t, input_scale=0.5)[0]
    assert item["image"].shape == (3, 128, 160) and item["heatmap"].shape == (1, 32, 40)
    # person 0: box (50, 20, 70, 100) input px, centre (60, 60) -> cell (15, 15)
    assert item["heatmap"][0, 15, 15] == 1.0 and item["heatmap"].max() == 1.0
    np.testing.assert_allclose(item["box"][:, 15, 15].numpy(), [50, 20, 70, 100])
    # the regression cells lie inside the box, weigh log(area) in all, most at the centre
    w = item["box_weight"][0]
    ys, xs = np.nonzero(w.numpy())
    assert ((xs + 0.5) * 4 > 50).all() and ((xs + 0.5) * 4 < 70).all() and ((ys + 0.5) * 4 < 100).all()
    assert float(w.sum()) == pytest.approx(np.log(20 * 80), rel=1e-5) and w.argmax() == 15 * 40 + 15
    # ignored person 1 (input px 100..115 × 50..80 -> cells 25..28 × 12..20): weight 0 there, 1 elsewhere;
    # it is no target
    assert item["weight"][0, 15, 26] == 0.0 and item["weight"][0, 15, 15] == 1.0
    assert item["heatmap"][0, 16, 26] == 0.0 and item["box_weight"][0, 12:20, 25:29].sum() == 0
    assert (item["image"][:, 120:, :] == 0).all()  # rows below the scaled 120-row frame are padding


def test_detection_augmentation_keeps_a_peak_at_the_moved_centre():
    frames, t = scene()
    data = DetectionFrames(frames, t, input_scale=0.5, augment=True, seed=3)
    for epoch in range(3):
        item = data[epoch * len(data)]  # key = epoch · len + item
        peak = int(item["heatmap"].view(-1).argmax())
        assert item["heatmap"].view(-1)[peak] == 1.0 and item["box_weight"].view(-1)[peak] > 0
        x0, y0, x1, y1 = item["box"].view(4, -1)[:, peak].tolist()
        assert 0 <= x0 < x1 <= 160 and 0 <= y0 < y1 <= 120
        assert torch.isfinite(item["image"]).all() and item["image"].min() >= 0 and item["image"].max() <= 1


@pytest.mark.parametrize("lying, stride", [(False, 2), (True, 2), (False, 4), (True, 4)])
def test_pose_heatmaps_decode_back_to_the_keypoints(lying, stride):
    frames, t = scene()
    if lying:  # the same person turned on its side: the crop turns it back upright
        b = t.box[0].copy()
        t.box[0] = [60, 100, 220, 140]
        kp = t.keypoints[0].copy()
        t.keypoints[0, :, 0] = 60 + (kp[:, 1] - b[1])
        t.keypoints[0, :, 1] = 140 - (kp[:, 0] - b[0])
    data = PoseCrops(frames, t, 64, 48, margin=1.2, sigma=1.0, output_stride=stride)
    assert len(data) == 1  # the ignored person is skipped
    item = data[0]
    assert item["heatmap"].shape == (17, 64 // stride, 48 // stride)
    np.testing.assert_allclose(item["weight"][[0, 3, 4]].numpy(), [1.0, 0.0, 0.5])
    uv, _ = decode_heatmaps(torch.log(item["heatmap"][None].clamp_min(1e-6)))
    crop_uv = uv[0].double().numpy() * stride + (stride - 1) / 2  # cell j's centre on the crop
    m = crop_affine(t.box[0], 48, 64, 1.2)
    assert (m[0, 0] == 0) == lying  # turned a quarter for the lying person
    frame_uv = (crop_uv - m[:, 2]) @ np.linalg.inv(m[:, :2]).T
    ok = item["weight"].numpy() > 0
    np.testing.assert_allclose(frame_uv[ok], t.keypoints[0, ok, :2], atol=0.5)


def test_pose_flip_swaps_left_and_right():
    frames, t = scene()
    data = PoseCrops(frames, t, 64, 64, augment=True, box_jitter=0.0, seed=0, output_stride=2)
    for epoch in range(8):  # some epochs flip, some do not
        item = data[epoch * len(data)]
        uv, _ = decode_heatmaps(torch.log(item["heatmap"][None].clamp_min(1e-6)))
        x = uv[0, :, 0].numpy() * 2 + 0.5
        # keypoint x grows with the index in the scene; mirrored, the swapped order runs the other way
        order = np.array(COCO17_FLIP)
        ok = item["weight"].numpy() > 0
        straight = np.all(np.diff(x[ok]) > 0)
        mirrored = np.all(np.diff(x[order][ok[order]]) < 0)
        assert straight or mirrored


def test_crop_affine_keeps_the_aspect_and_fits_the_box():
    lying = np.array([10, 20, 110, 60])  # 100 × 40
    m = crop_affine(lying, 48, 64, margin=1.0, upright=False)
    assert m[0, 0] == m[1, 1] == pytest.approx(48 / 100)
    corners = np.array([[10, 20], [110, 60]]) @ m[:, :2].T + m[:, 2]
    assert corners[:, 0].min() == pytest.approx(-0.5) and corners[:, 0].max() == pytest.approx(47.5)
    assert 0 < corners[:, 1].min() < corners[:, 1].max() < 63
    # upright (default): the lying box is turned, its 100 px length along the crop's 64 px height
    m = crop_affine(lying, 48, 64, margin=1.0)
    np.testing.assert_allclose(m[:, :2], [[0, -0.64], [0.64, 0]])
    corners = np.array([[10, 20], [110, 60]]) @ m[:, :2].T + m[:, 2]
    np.testing.assert_allclose(sorted(corners[:, 1]), [-0.5, 63.5])
    assert 0 < corners[:, 0].min() < corners[:, 0].max() < 47
    # a standing box is never turned
    assert crop_affine(np.array([0, 0, 40, 100]), 48, 64)[0, 1] == 0


def test_stack_sessions_shifts_frame_indices_and_checks_sizes():
    frames, t = scene(2)
    stacked, targets, session = stack_sessions([(frames, t), (frames, t)])
    assert stacked.shape[0] == 4 and targets.frame.tolist() == [0, 0, 2, 2]
    assert session.tolist() == [0, 0, 1, 1]
    with pytest.raises(DataFormatError, match="different sizes"):
        stack_sessions([(frames, t), (frames[:, :100], t)])
    with pytest.raises(DataFormatError, match="uint8"):
        DetectionFrames(frames.astype(np.float32), t)


def test_epoch_sampler_draws_new_items_each_epoch():
    sampler = EpochSampler(10, num_samples=4, seed=0)
    first, second = list(sampler), list(sampler)
    assert len(first) == len(second) == 4 == len(sampler)
    assert all(0 <= k < 10 for k in first) and all(10 <= k < 20 for k in second)
    assert len(set(first)) == 4


def test_bent_arms_are_found_and_weighted_in_pose_sampling():
    kp = np.zeros((4, 17, 3), np.float32)
    kp[:, :, 2] = 2
    for k in range(4):  # shoulders at y 50, both arms hanging straight down: elbow y 80, wrist y 110
        kp[k, 5], kp[k, 7], kp[k, 9] = (90, 50, 2), (90, 80, 2), (90, 110, 2)
        kp[k, 6], kp[k, 8], kp[k, 10] = (110, 50, 2), (110, 80, 2), (110, 110, 2)
    kp[1, 9, :2] = (110, 80)  # left forearm forwards at a right angle: reach 42.4 of length 60 (0.71)
    kp[2, 10, :2] = (116, 110)  # right arm slightly bent: reach 60.3 of 60.6 (> 0.8)
    kp[3, 9, :2] = (110, 80)
    kp[3, 9, 2] = 0  # the same bent arm with its wrist outside the image does not count
    assert has_bent_arm(kp).tolist() == [False, True, False, False]
    frames = np.zeros((1, 240, 320, 3), np.uint8)
    box = np.tile(np.array([[80, 40, 130, 200]], np.float32), (4, 1))
    crops = PoseCrops(frames, FrameTargets(np.zeros(4), box, kp, np.zeros(4, bool)))
    assert crops.sample_weights(lying_boost=2.0, bent_arm_boost=3.0).tolist() == [1.0, 4.0, 1.0, 1.0]


def test_pasted_people_bring_their_box_and_hide_what_they_cover():
    # a still grey background; person A at frame 0 (far: box bottom at 150), B at frame 1 (near: bottom 200)
    frames = np.full((4, 240, 320, 3), 120, np.uint8)
    a = np.array([140, 90, 170, 150], np.float32)
    b = np.array([130, 80, 180, 200], np.float32)
    frames[0, 90:150, 140:170] = 20
    frames[1, 80:200, 130:180] = 230
    kp_a = np.zeros((17, 3), np.float32)
    kp_a[:, :2], kp_a[:, 2] = (155, 120), 2  # inside B's box
    kp_b = np.zeros((17, 3), np.float32)
    kp_b[:, :2], kp_b[:, 2] = (155, 140), 2
    t = FrameTargets([0, 1], [a, b], [kp_a, kp_b], [False, False])
    paster = PeoplePaster(frames, t, np.zeros(4, np.int64), background_frames=4)
    img, boxes, kps, ignore = paster(0, np.random.default_rng(0), max_people=1)
    assert boxes.shape == (2, 4)
    np.testing.assert_allclose(boxes[1], b)
    assert (img[100:140, 140:170] == 230).all()  # B is nearer: painted over A
    assert (kps[0, :, 2] == 1).all() and (kps[1, :, 2] == 2).all()  # A's keypoints hidden behind B
    assert ignore.tolist() == [True, False]  # A is entirely covered
