"""Camera ground truth of a simulated session: boxes hold the projected joints, keypoints follow the
ground truth projected with OpenCV, interpolation is exact at the ground-truth samples."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from radteach.config import compose
from radteach.eval.camera_truth import camera_truth, interpolate_joints
from radteach.io.session import load_ground_truth, load_session
from radteach.tasks.simulate import simulate


@pytest.fixture(scope="module")
def session_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("truth") / "s"
    return simulate(
        compose("simulate", [f"out={out}", "sim.seed=11", "sim.duration_s=2", "sim.num_people=2"]), progress=False
    )


def test_interpolation_is_exact_at_ground_truth_samples(session_path):
    gt = load_ground_truth(session_path)
    joints, activity = interpolate_joints(gt, gt.t[5:9])
    np.testing.assert_allclose(joints, gt.joints[5:9], atol=1e-5, equal_nan=True)
    np.testing.assert_array_equal(activity, gt.activity[5:9])


def test_keypoints_are_the_ground_truth_projected_by_opencv_and_lie_in_their_box(session_path):
    session = load_session(session_path)
    gt = load_ground_truth(session)
    truth = camera_truth(session, gt)
    assert len(truth) > 0
    calib = session.calibration
    # Independent projection: the world joints moved into the camera frame and cv2.projectPoints.
    joints, _ = interpolate_joints(gt, truth.t)
    for row in range(0, len(truth), 7):
        p = int(np.flatnonzero(gt.person_id == truth.person_id[row])[0])
        cam = calib.world_to_camera(joints[row, p, :17])
        uv, _ = cv2.projectPoints(cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), calib.K, np.asarray(calib.dist))
        np.testing.assert_allclose(truth.keypoints[row, :, :2], uv.reshape(-1, 2), atol=1e-3)
        inside = truth.keypoints[row, :, 2] > 0
        x0, y0, x1, y1 = truth.box[row]
        u, v = truth.keypoints[row, inside, 0], truth.keypoints[row, inside, 1]
        assert np.all((u >= x0) & (u <= x1) & (v >= y0) & (v <= y1))
    width, height = session.camera_size
    assert np.all(truth.box[:, 0] >= 0) and np.all(truth.box[:, 2] <= width) and np.all(truth.box[:, 3] <= height)
    assert set(np.unique(truth.activity)) <= set(range(len(gt.activities)))
