"""Losses of the teacher's training systems against hand computations; one training step each."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
import torch

from radteach.data.teacher_frames import DetectionFrames, FrameTargets, PoseCrops
from radteach.models.teacher_nets import TinyCenterNet, TinyPoseNet
from radteach.systems.detection import CenterNetSystem, focal_heatmap_loss, giou_loss
from radteach.systems.pose import HeatmapPoseSystem, heatmap_kl_loss, weighted_heatmap_mse


def test_focal_loss_by_hand():
    # one peak and one background cell, both predicted at p = 0.5:
    # (1 - 0.5)^2 · ln 2 + (1 - 0)^4 · 0.5^2 · ln 2 = 0.5 · ln 2, over one peak
    logits = torch.zeros(1, 1, 1, 2)
    target = torch.tensor([[[[1.0, 0.0]]]])
    assert focal_heatmap_loss(logits, target, torch.ones_like(target)).item() == pytest.approx(0.5 * math.log(2))
    # background near a peak (target 0.5) is penalised (1 - 0.5)^4 = 1/16 as much
    near = torch.tensor([[[[1.0, 0.5]]]])
    expected = 0.25 * math.log(2) + 0.0625 * 0.25 * math.log(2)
    assert focal_heatmap_loss(logits, near, torch.ones_like(near)).item() == pytest.approx(expected)
    # weight 0 (an ignored person) removes the cell
    w = torch.tensor([[[[1.0, 0.0]]]])
    assert focal_heatmap_loss(logits, target, w).item() == pytest.approx(0.25 * math.log(2))


def test_giou_loss_by_hand():
    a = torch.tensor([0.0, 0.0, 2.0, 2.0])
    assert giou_loss(a, a).item() == pytest.approx(0.0, abs=1e-6)
    # [0,0,2,2] vs [1,0,3,2]: IoU 2/6, hull 6 = union: loss 1 - 1/3
    assert giou_loss(a, torch.tensor([1.0, 0.0, 3.0, 2.0])).item() == pytest.approx(2 / 3)
    # disjoint [0,0,1,1] vs [2,0,3,1]: IoU 0, hull 3, union 2: GIoU = -1/3, loss 4/3
    assert giou_loss(torch.tensor([0.0, 0, 1, 1]), torch.tensor([2.0, 0, 3, 1])).item() == pytest.approx(4 / 3)


def test_weighted_mse_by_hand():
    pred = torch.zeros(1, 2, 2, 2)
    target = torch.ones(1, 2, 2, 2)
    target[0, 1] = 3.0
    # per-joint MSE 1 and 9; weights 1 and 0.5: (1 + 4.5) / 1.5
    assert weighted_heatmap_mse(pred, target, torch.tensor([[1.0, 0.5]])).item() == pytest.approx(5.5 / 1.5)


def test_kl_loss_by_hand():
    # one keypoint over two cells: target (1, 1) -> (0.5, 0.5); logits (0, ln 3) -> p = (0.25, 0.75)
    logits = torch.tensor([0.0, math.log(3.0)]).view(1, 1, 1, 2)
    target = torch.ones(1, 1, 1, 2)
    expected = 0.5 * math.log(0.5 / 0.25) + 0.5 * math.log(0.5 / 0.75)
    assert heatmap_kl_loss(logits, target, torch.ones(1, 1)).item() == pytest.approx(expected)
    assert heatmap_kl_loss(torch.zeros(1, 1, 1, 2), target, torch.ones(1, 1)).item() == pytest.approx(0.0, abs=1e-7)


def scene():
    frames = np.full((2, 240, 320, 3), 200, np.uint8)
    frames[:, 60:200, 100:140] = 30
    kp = np.zeros((1, 17, 3), np.float32)
    kp[0, :, 0], kp[0, :, 1], kp[0, :, 2] = 120, np.linspace(65, 195, 17), 2
    return frames, FrameTargets([0], [[100, 60, 140, 200]], kp, [False])


def batch_of(dataset, n=2):
    items = [dataset[i % len(dataset)] for i in range(n)]
    return {k: torch.stack([it[k] for it in items]) for k in items[0]}


@pytest.mark.parametrize("kind", ["detection", "pose"])
def test_one_training_step_is_finite_and_lowers_the_loss(kind):
    torch.manual_seed(0)
    frames, t = scene()
    if kind == "detection":
        system = CenterNetSystem(TinyCenterNet(width=8, head_width=16), partial(torch.optim.Adam, lr=1e-3))
        batch = batch_of(DetectionFrames(frames, t))
    else:
        system = HeatmapPoseSystem(TinyPoseNet(width=8), partial(torch.optim.Adam, lr=1e-3))
        batch = batch_of(PoseCrops(frames, t))
    opt = system.configure_optimizers()
    losses = []
    for _ in range(5):
        loss = _loss(system, batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert all(np.isfinite(losses)) and losses[-1] < losses[0]


def _loss(system, batch):
    return system.losses(batch)["loss"] if isinstance(system, CenterNetSystem) else system.loss(batch)
