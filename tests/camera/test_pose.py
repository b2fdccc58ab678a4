"""Every pose option builds and runs; keypoints come back in full-frame pixels as [n, 17, 3]; a
model giving another keypoint count, missing weights and bad images are refused. Keypoint R-CNN
runs once with random weights saved to a temporary file by the test itself (plumbing only)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from radteach.camera.pose import KeypointRcnnPose, PoseEstimator, SyntheticPose, crop_affine
from radteach.camera.types import Detections
from radteach.errors import DataFormatError, MissingWeightsError
from radteach.models.teacher_nets import TinyPoseNet
from radteach.models.weights import save_weights


def frame(width: int = 320, height: int = 240) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 255, (height, width, 3), dtype=np.uint8)


@pytest.fixture(scope="module")
def random_pose(tmp_path_factory) -> str:
    """A TinyPoseNet with random weights (plumbing only)."""
    torch.manual_seed(0)
    kwargs = {"width": 8, "input_height": 64, "input_width": 48}
    return str(
        save_weights(TinyPoseNet(**kwargs), tmp_path_factory.mktemp("pose") / "pose.pt", kwargs, {"margin": 1.2})
    )


BOXES = Detections(np.array([[100, 40, 140, 200], [10, 150, 120, 200]], np.float32), np.array([0.9, 0.8]))


def test_synthetic_pose_shapes_and_frame_coordinates(random_pose):
    pose = SyntheticPose(weights=random_pose)
    assert isinstance(pose, PoseEstimator)
    out = pose.estimate([frame(), frame()], [BOXES, Detections.empty()])
    assert [o.shape for o in out] == [(2, 17, 3), (0, 17, 3)]
    assert out[0].dtype == np.float32
    for box, kp in zip(BOXES.boxes, out[0], strict=True):
        # every keypoint lies inside the crop window: the box enlarged by the margin and padded to 64 × 48
        m = crop_affine(box, 48, 64, 1.2)
        crop = kp[:, :2] @ m[:, :2].T + m[:, 2]
        assert (crop >= -0.5).all() and (crop[:, 0] <= 47.5).all() and (crop[:, 1] <= 63.5).all()
        assert ((kp[:, 2] >= 0) & (kp[:, 2] <= 1)).all()
    flip = SyntheticPose(weights=random_pose, flip_test=True).estimate([frame()], [BOXES])
    assert flip[0].shape == (2, 17, 3)


def test_a_model_with_another_keypoint_count_is_refused(random_pose):
    pose = SyntheticPose(weights=random_pose)
    pose.model.head = torch.nn.Conv2d(pose.model.head.in_channels, 5, 1)  # a 5-keypoint model
    with pytest.raises(DataFormatError, match=r"COCO-17 keypoints \[n, 17, 3\].*\(2, 5, 3\)"):
        pose.estimate([frame()], [BOXES])


def test_missing_weights_and_bad_input(tmp_path, random_pose):
    with pytest.raises(MissingWeightsError, match=r"train \+exp=teacher_synth"):
        SyntheticPose(weights=str(tmp_path / "nope.pt"))
    with pytest.raises(MissingWeightsError, match=r"keypointrcnn_resnet50_fpn_coco-fc266e95\.pth"):
        KeypointRcnnPose(weights=str(tmp_path / "nope.pth"))
    pose = SyntheticPose(weights=random_pose, image_size=(320, 240))
    with pytest.raises(DataFormatError, match=r"640×480 px, expected 320×240"):
        pose.estimate([frame(640, 480)], [BOXES])
    with pytest.raises(DataFormatError, match="2 images but 1 detections"):
        pose.estimate([frame(), frame()], [BOXES])


def test_keypoint_rcnn_with_random_weights(tmp_path):
    from torchvision.models.detection import keypointrcnn_resnet50_fpn

    torch.manual_seed(0)
    path = tmp_path / "random_keypointrcnn.pth"  # random weights, saved like torchvision's .pth
    torch.save(keypointrcnn_resnet50_fpn(weights=None, weights_backbone=None).state_dict(), path)
    pose = KeypointRcnnPose(weights=str(path), score_threshold=0.0, min_size=240, max_size=320)
    out = pose.estimate([frame()], [BOXES])
    assert out[0].shape == (2, 17, 3) and out[0].dtype == np.float32
    # matching by IoU: the instance over box 1 gives its keypoints to box 1, box 0 stays unmatched
    found = torch.tensor([[12.0, 150, 118, 200], [250, 10, 300, 60]])
    kp = torch.rand(2, 17, 3) * 50
    matched = pose._match(BOXES.boxes, found, kp, torch.zeros(2, 17))
    np.testing.assert_allclose(matched[1, :, :2], kp[0, :, :2].numpy())
    assert (matched[1, :, 2] == 0.5).all() and (matched[0, :, 2] == 0).all()
    np.testing.assert_allclose(matched[0, :, :2], np.tile([120.0, 120.0], (17, 1)))
