"""The synthetic teacher's networks: forward / backward with finite gradients, decoders against
hand-made outputs, and a weights-file round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from radteach.coco import COCO17_FLIP
from radteach.models.teacher_nets import (
    TinyCenterNet,
    TinyPoseNet,
    decode_centernet,
    decode_heatmaps,
    detector_input_size,
)
from radteach.models.weights import load_weights, save_weights


@pytest.mark.parametrize(
    "make, shape",
    [(lambda: TinyCenterNet(width=8, head_width=16), (2, 3, 64, 80)), (lambda: TinyPoseNet(width=8), (3, 3, 96, 64))],
    ids=["centernet", "posenet"],
)
def test_forward_backward_and_finite_gradients(make, shape):
    torch.manual_seed(0)
    model = make()
    out = model(torch.rand(shape))
    tensors = list(out.values()) if isinstance(out, dict) else [out]
    sum((t**2).mean() for t in tensors).backward()
    for name, p in model.named_parameters():
        assert p.grad is not None, name
        assert torch.isfinite(p.grad).all(), name


def test_output_shapes_and_input_size():
    det = TinyCenterNet(width=8, head_width=16).eval()
    with torch.no_grad():
        out = det(torch.rand(1, 3, 128, 160))
    assert out["heatmap"].shape == (1, 1, 32, 40) and out["ltrb"].shape == (1, 4, 32, 40)
    assert (out["ltrb"] > 0).all()
    assert detector_input_size(240, 320, 0.5) == (128, 160)  # 120 rows padded to 128
    for stride in (2, 4):
        pose = TinyPoseNet(width=8, input_height=64, input_width=48, output_stride=stride).eval()
        with torch.no_grad():
            assert pose(torch.rand(2, 3, 64, 48)).shape == (2, 17, 64 // stride, 48 // stride)
            assert pose.forward_flip(torch.rand(2, 3, 64, 48)).shape == (2, 17, 64 // stride, 48 // stride)
    with pytest.raises(ValueError, match="multiples of 16"):
        TinyPoseNet(input_height=60)
    with pytest.raises(ValueError, match="output_stride"):
        TinyPoseNet(output_stride=8)


def test_decode_centernet_by_hand():
    h, w = 30, 40
    heat = torch.full((1, 1, h, w), -10.0)
    heat[0, 0, 12, 7] = 3.0  # a peak: sigmoid(3) = 0.9526
    heat[0, 0, 12, 8] = 2.0  # its weaker neighbour: suppressed by the 3×3 max-pool
    heat[0, 0, 3, 30] = -1.0  # a second, weak peak (0.269)
    ltrb = torch.ones(1, 4, h, w)
    ltrb[0, :, 12, 7] = torch.tensor([10.0, 20.0, 5.0, 8.0])
    ((boxes, scores),) = decode_centernet({"heatmap": heat, "ltrb": ltrb}, score_threshold=0.2)
    assert len(boxes) == 2
    assert scores[0].item() == pytest.approx(1 / (1 + math.exp(-3)), abs=1e-6)
    cx, cy = (7 + 0.5) * 4, (12 + 0.5) * 4  # the cell's centre in input pixels
    np.testing.assert_allclose(boxes[0].numpy(), [cx - 10, cy - 20, cx + 5, cy + 8], atol=1e-4)
    np.testing.assert_allclose(boxes[1].numpy(), [121, 13, 123, 15], atol=1e-4)
    ((boxes, _),) = decode_centernet({"heatmap": heat, "ltrb": ltrb}, score_threshold=0.5)
    assert len(boxes) == 1


def test_decode_heatmaps_finds_sub_pixel_peaks():
    gy, gx = torch.meshgrid(torch.arange(32.0), torch.arange(24.0), indexing="ij")
    truth = torch.tensor([[10.3, 7.6], [0.0, 31.0], [20.8, 15.2]])  # (x, y) in cells, one on the border
    # log-probabilities of Gaussians (sigma 1 cell): a parabola, whose vertex the decoder finds exactly
    logits = torch.stack([-((gx - x) ** 2 + (gy - y) ** 2) / 2.0 for x, y in truth])[None]
    uv, score = decode_heatmaps(logits)
    assert uv.shape == (1, 3, 2) and score.shape == (1, 3)
    np.testing.assert_allclose(uv[0, [0, 2]].numpy(), truth[[0, 2]].numpy(), atol=1e-4)
    np.testing.assert_allclose(uv[0, 1].numpy(), truth[1].numpy(), atol=0.5)  # on the border: no refinement
    # score: softmax mass of the 3×3 cells at the peak; a Gaussian of sigma 1 holds about 0.6 there
    assert 0.4 < score[0, 0] < 0.8
    flat = torch.zeros(1, 1, 8, 8)  # no idea where: 9 of 64 equal cells
    flat[0, 0, 4, 4] = 1e-4
    assert decode_heatmaps(flat)[1].item() == pytest.approx(9 / 64, rel=1e-3)


def test_flip_test_swaps_left_and_right():
    model = TinyPoseNet(width=8, output_stride=2).eval()
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        a = model.forward_flip(x)
        b = model.forward_flip(torch.flip(x, dims=[3]))
    # the flip-averaged heatmaps of the mirrored crop are the mirrored ones with left and right swapped
    torch.testing.assert_close(torch.flip(b, dims=[3])[:, list(COCO17_FLIP)], a, atol=1e-5, rtol=1e-4)


def test_weights_round_trip(tmp_path):
    model = TinyCenterNet(width=8, head_width=16, input_scale=0.75)
    path = save_weights(model, tmp_path / "det.pt", {"width": 8, "head_width": 16, "input_scale": 0.75})
    loaded, _ = load_weights(path, "detector", "train it", expected=TinyCenterNet)
    assert loaded.input_scale == 0.75 and not loaded.training
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        torch.testing.assert_close(loaded(x)["heatmap"], model.eval()(x)["heatmap"])
