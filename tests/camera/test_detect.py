"""Every detector option builds and runs on a frame; missing weights files and bad images are refused
with clear errors. Faster R-CNN runs with random weights saved to a temporary file by the test
itself (no download): only the plumbing is checked here, not its accuracy."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from radteach.camera.detect import Detector, FasterRcnnDetector, HogDetector, SyntheticDetector
from radteach.camera.types import Detections
from radteach.errors import DataFormatError, MissingWeightsError
from radteach.models.teacher_nets import TinyCenterNet
from radteach.models.weights import save_weights


def frame(width: int = 320, height: int = 240, seed: int = 0) -> np.ndarray:
    img = np.full((height, width, 3), 180, np.uint8)
    block = img[height // 4 : height * 5 // 6, width * 7 // 16 : width * 9 // 16]
    block[...] = np.random.default_rng(seed).integers(0, 255, block.shape, dtype=np.uint8)
    return img


@pytest.fixture(scope="module")
def random_synthetic(tmp_path_factory) -> str:
    """A TinyCenterNet with random weights (plumbing only)."""
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("det") / "random_detector.pt"
    kwargs = {"width": 8, "head_width": 16, "input_scale": 0.5}
    return str(save_weights(TinyCenterNet(**kwargs), path, kwargs))


def check_output(dets: list[Detections], n: int, width: int = 320, height: int = 240) -> None:
    assert len(dets) == n
    for d in dets:
        assert isinstance(d, Detections)
        assert d.boxes.dtype == np.float32 and d.boxes.shape[1] == 4
        if len(d):
            assert (d.boxes[:, 0] >= 0).all() and (d.boxes[:, 2] <= width).all() and (d.boxes[:, 3] <= height).all()
            assert (d.boxes[:, 2] > d.boxes[:, 0]).all() and (np.diff(d.scores) <= 0).all()  # best first


def test_synthetic_with_random_weights_runs_on_a_batch(random_synthetic):
    det = SyntheticDetector(weights=random_synthetic, score_threshold=0.0, max_people=5)
    assert isinstance(det, Detector)
    out = det.detect([frame(seed=0), frame(seed=1)])
    check_output(out, 2)
    assert all(len(d) >= 1 for d in out)  # threshold 0: the strongest peaks come back
    assert det.detect([]) == []


def test_hog_runs_on_a_frame():
    det = HogDetector(upscale=1.0)
    assert isinstance(det, Detector)
    check_output(det.detect([frame()]), 1)


def test_fasterrcnn_mobilenet_with_random_weights(tmp_path):
    from torchvision.models.detection import fasterrcnn_mobilenet_v3_large_fpn

    torch.manual_seed(0)
    path = tmp_path / "random_fasterrcnn_mobilenet.pth"  # random weights, saved like torchvision's .pth
    torch.save(fasterrcnn_mobilenet_v3_large_fpn(weights=None, weights_backbone=None).state_dict(), path)
    det = FasterRcnnDetector(
        weights=str(path), backbone="mobilenet_v3", score_threshold=0.0, min_size=240, max_size=320
    )
    check_output(det.detect([frame()]), 1)


def test_missing_weights_say_what_to_get_and_where(tmp_path):
    with pytest.raises(MissingWeightsError, match=r"train \+exp=teacher_synth"):
        SyntheticDetector(weights=str(tmp_path / "nope.pt"))
    with pytest.raises(MissingWeightsError, match=r"fasterrcnn_resnet50_fpn_coco-258fb6c6\.pth") as e:
        FasterRcnnDetector(weights=str(tmp_path / "missing.pth"))
    assert "download.pytorch.org/models/" in str(e.value)
    with pytest.raises(MissingWeightsError, match=r"fasterrcnn_mobilenet_v3_large_fpn-fb6a3cc7\.pth"):
        FasterRcnnDetector(weights=None, backbone="mobilenet_v3")


def test_wrong_weights_file_is_a_format_error(tmp_path, random_synthetic):
    bad = tmp_path / "other.pth"
    torch.save({"conv.weight": torch.zeros(3)}, bad)
    with pytest.raises(DataFormatError, match="does not fit"):
        FasterRcnnDetector(weights=str(bad), backbone="mobilenet_v3")


def test_bad_images_are_refused(random_synthetic):
    det = SyntheticDetector(weights=random_synthetic, image_size=(320, 240))
    with pytest.raises(DataFormatError, match=r"200×100 px, expected 320×240 px"):
        det.detect([frame(200, 100)])
    with pytest.raises(DataFormatError, match=r"float32 \[240, 320, 3\], expected uint8 \[H, W, 3\]"):
        det.detect([frame().astype(np.float32)])
    with pytest.raises(DataFormatError, match=r"uint8 \[240, 320\]"):
        det.detect([frame()[:, :, 0]])
    # without image_size the first frame sets it
    hog = HogDetector()
    hog.detect([frame(160, 120)])
    with pytest.raises(DataFormatError, match=r"320×240 px, expected 160×120 px"):
        hog.detect([frame()])
