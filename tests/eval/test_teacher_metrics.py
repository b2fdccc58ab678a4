"""det_ap50 and pose_pck against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from radteach.camera.types import Detections
from radteach.errors import DataFormatError
from radteach.eval.teacher_metrics import box_iou, det_ap50, match_frame, pose_pck, torso_diameter


def dets(*rows) -> Detections:
    return Detections(np.array([r[:4] for r in rows], np.float32).reshape(-1, 4), np.array([r[4] for r in rows]))


A = [0, 0, 10, 20]
B = [50, 50, 60, 70]


def test_box_iou_by_hand():
    # [0,0,10,10] vs [5,0,15,10]: intersection 50, union 150
    assert box_iou(np.array([[0, 0, 10, 10]]), np.array([[5, 0, 15, 10]]))[0, 0] == pytest.approx(1 / 3)


def test_ap_of_tp_fp_tp():
    # ranks: TP (r 0.5, p 1), FP (r 0.5, p 0.5), TP (r 1, p 2/3); envelope 1 up to r = 0.5, 2/3 above:
    # 51 recall levels at 1 and 50 at 2/3 -> (51 + 100/3) / 101
    pred = [dets([*A, 0.9], [100, 100, 110, 120, 0.8]), dets([*B, 0.7])]
    ap = det_ap50(pred, [np.array([A]), np.array([B])], [np.array([False]), np.array([False])])
    assert ap == pytest.approx((51 + 100 / 3) / 101)


def test_perfect_missing_and_empty():
    truth, ign = [np.array([A, B])], [np.array([False, False])]
    assert det_ap50([dets([*A, 0.9], [*B, 0.8])], truth, ign) == pytest.approx(1.0)
    # one of two found, no false positive: precision 1 up to recall 0.5 -> 51 / 101
    assert det_ap50([dets([*A, 0.9])], truth, ign) == pytest.approx(51 / 101)
    assert det_ap50([Detections.empty()], truth, ign) == 0.0
    assert math.isnan(det_ap50([dets([*A, 0.9])], [np.zeros((0, 4))], [np.zeros(0, bool)]))


def test_duplicate_is_a_false_positive_and_iou_below_half_misses():
    truth, ign = [np.array([A])], [np.array([False])]
    # duplicate ranked below the match: precision stays 1 at recall 1 -> AP 1; ranked above -> 0.5 envelope
    assert det_ap50([dets([*A, 0.9], [*A, 0.5])], truth, ign) == pytest.approx(1.0)
    assert det_ap50([dets([0, 0, 10, 9, 0.9], [*A, 0.5])], truth, ign) == pytest.approx(0.5)  # IoU 0.45: FP first


def test_ignored_truths_are_neither_tp_nor_fp():
    truth = [np.array([A, B])]
    # the detection on the ignored B does not count against precision and B is not a person to find
    assert det_ap50([dets([*B, 0.95], [*A, 0.9])], truth, [np.array([False, True])]) == pytest.approx(1.0)
    # not ignored: both found
    assert det_ap50([dets([*B, 0.95], [*A, 0.9])], truth, [np.array([False, False])]) == pytest.approx(1.0)
    # a detection prefers the unmatched real truth over an ignored one it overlaps more
    m = match_frame(np.array([A], np.float32), np.array([0.9]), np.array([A, [0, 0, 10, 19]]), np.array([True, False]))
    assert m.tolist() == [1]


def test_ap_rejects_mismatched_lengths():
    with pytest.raises(DataFormatError, match="one of each per frame"):
        det_ap50([Detections.empty()], [], [])


def person(offset=(0.0, 0.0)) -> np.ndarray:
    kp = np.zeros((17, 3))
    kp[:, 2] = 2
    kp[5, :2] = (0, 0)  # left shoulder
    kp[12, :2] = (30, 40)  # right hip: 50 px from it
    kp[6, :2] = (10, 0)  # right shoulder
    kp[11, :2] = (10, 30)  # left hip: 30 px from it
    kp[:, :2] += offset
    return kp


def test_torso_diameter_is_the_longer_diagonal():
    assert torso_diameter(person()[None])[0] == pytest.approx(50.0)


def test_pck_by_hand():
    truth = person()[None]
    pred = truth.copy()
    pred[0, :, 0] += 5.0  # 5 px < 0.2 * 50 = 10 px: all correct
    assert pose_pck(pred, truth) == 1.0
    pred[0, :4, 0] += 10.0  # 4 keypoints now 15 px off
    assert pose_pck(pred, truth) == pytest.approx(13 / 17)
    truth[0, :2, 2] = 0  # two of the wrong ones out of the image: not counted
    assert pose_pck(pred, truth) == pytest.approx(13 / 15)
    truth[0, 2, 2] = 1  # hidden but in the image: still counted
    assert pose_pck(pred, truth) == pytest.approx(13 / 15)
    assert pose_pck(pred, truth, alpha=0.4) == 1.0  # 15 px < 20 px


def test_pck_scale_is_per_person_and_shapes_are_checked():
    big = person()
    small = person()
    small[:, :2] *= 0.5  # torso 25 px: 5 px threshold
    truth = np.stack([big, small])
    pred = truth.copy()
    pred[:, :, 1] += 7.0  # within 10 px for the big one, not 5 px for the small one
    assert pose_pck(pred, truth) == pytest.approx(0.5)
    with pytest.raises(DataFormatError, match=r"\[n, 17, 3\]"):
        pose_pck(pred[:, :5], truth)
    assert math.isnan(pose_pck(pred, np.concatenate([truth[..., :2], np.zeros((2, 17, 1))], axis=2)))
