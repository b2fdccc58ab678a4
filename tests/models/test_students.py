"""Every student config: forward and backward pass, finite gradients everywhere (dummy batches from each
model's declared input spec, so point, range-Doppler and micro-Doppler students alike); padding invariance and
empty frames for the students that read points."""

from __future__ import annotations

import pytest
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from student_configs import classifier_configs

STUDENTS = classifier_configs()  # the detectors (yolox, rv_yolox) have their own tests (test_yolox.py)
POINT_STUDENTS = [p for p in STUDENTS
                  if "points" in instantiate(OmegaConf.load(p), num_classes=2, in_features=5).input_spec.shapes]


@pytest.mark.parametrize("path", STUDENTS, ids=lambda p: p.stem)
def test_forward_backward_and_finite_gradients(path):
    torch.manual_seed(0)
    model = instantiate(OmegaConf.load(path), num_classes=5, in_features=5)
    batch = model.input_spec.dummy_batch(4, free=(12, 16))
    logits = model(batch)
    assert logits.shape == (4, 5)
    loss = logits.logsumexp(dim=1).sum()
    if getattr(model, "frame_head", None) is not None:  # per-frame logits too (system.frame_loss)
        logits, frame_logits = model(batch, per_frame=True)
        assert frame_logits.shape[::2] == (4, 5)
        loss = loss + frame_logits.logsumexp(dim=-1).sum()
    loss.backward()
    for name, p in model.named_parameters():
        assert p.grad is not None, name
        assert torch.isfinite(p.grad).all(), name


def test_the_point_students_are_found():
    assert {p.stem for p in POINT_STUDENTS} >= {"point_cnn", "pointnet_temporal"}


@pytest.mark.parametrize("path", POINT_STUDENTS, ids=lambda p: p.stem)
def test_padded_points_do_not_change_the_output(path):
    torch.manual_seed(1)
    model = instantiate(OmegaConf.load(path), num_classes=5, in_features=5).eval()
    batch = model.input_spec.dummy_batch(3, free=(10, 12))
    garbage = {**batch, "points": torch.where(batch["mask"][..., None], batch["points"],
                                              100 * torch.randn_like(batch["points"]))}
    with torch.no_grad():
        torch.testing.assert_close(model(batch), model(garbage))


@pytest.mark.parametrize("path", POINT_STUDENTS, ids=lambda p: p.stem)
def test_empty_frames_are_handled(path):
    model = instantiate(OmegaConf.load(path), num_classes=5, in_features=5).eval()
    batch = model.input_spec.dummy_batch(2, free=(6, 8))
    batch["mask"][:, 2] = False  # a frame without points
    with torch.no_grad():
        assert torch.isfinite(model(batch)).all()
