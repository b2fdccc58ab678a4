"""ClassificationSystem's training loss: hard and soft (teacher-probability) cross-entropy, confidence weights,
against hand-computed values; and a short Lightning fit on camera-labeled windows with soft targets."""

from __future__ import annotations

import functools
import math

import lightning as L
import pytest
import torch
from labeled_frames import make_frames

from radteach.data.labeled import LabeledDataModule, LabeledSession
from radteach.errors import ConfigError
from radteach.models.doppler_students import MicroDopplerCnn
from radteach.systems.classification import ClassificationSystem

LOGITS = [[2.0, 0.0, -1.0], [0.5, 0.5, 0.0]]
PROBS = [[0.7, 0.2, 0.1], [0.0, 0.5, 0.5]]
LABELS = [0, 2]


def _system(**kw) -> ClassificationSystem:
    return ClassificationSystem(
        torch.nn.Identity(), ["a", "b", "c"], optimizer=functools.partial(torch.optim.SGD, lr=0.1), ema_decay=None, **kw
    )


def _log_softmax(row: list[float]) -> list[float]:
    z = math.log(sum(math.exp(v) for v in row))
    return [v - z for v in row]


def _soft_ce(row: list[float], p: list[float]) -> float:
    return -sum(pi * li for pi, li in zip(p, _log_softmax(row), strict=True))


def _batch(weight=None) -> dict:
    b = {"label": torch.tensor(LABELS), "prob": torch.tensor(PROBS)}
    if weight is not None:
        b["weight"] = torch.tensor(weight)
    return b


def test_soft_target_loss_is_the_cross_entropy_with_the_teacher_probabilities():
    logits = torch.tensor(LOGITS)
    expected = [_soft_ce(r, p) for r, p in zip(LOGITS, PROBS, strict=True)]
    loss = _system(target="soft")._loss(logits, _batch())
    assert float(loss) == pytest.approx(sum(expected) / 2, rel=1e-6)
    hard = [-_log_softmax(r)[y] for r, y in zip(LOGITS, LABELS, strict=True)]
    assert float(_system()._loss(logits, _batch())) == pytest.approx(sum(hard) / 2, rel=1e-6)
    # Label smoothing eps mixes the target with the uniform distribution: (1 - eps) p + eps / C.
    eps = 0.1
    smoothed = [[(1 - eps) * pi + eps / 3 for pi in p] for p in PROBS]
    expected = [_soft_ce(r, p) for r, p in zip(LOGITS, smoothed, strict=True)]
    loss = _system(target="soft", label_smoothing=eps)._loss(logits, _batch())
    assert float(loss) == pytest.approx(sum(expected) / 2, rel=1e-6)


@pytest.mark.parametrize("target", ["hard", "soft"])
def test_weights_make_a_weighted_mean(target):
    logits = torch.tensor(LOGITS)
    per = (
        [_soft_ce(r, p) for r, p in zip(LOGITS, PROBS, strict=True)]
        if target == "soft"
        else [-_log_softmax(r)[y] for r, y in zip(LOGITS, LABELS, strict=True)]
    )
    system = _system(target=target)
    assert float(system._loss(logits, _batch([0.9, 0.3]))) == pytest.approx((0.9 * per[0] + 0.3 * per[1]) / 1.2)
    assert float(system._loss(logits, _batch([1.0, 0.0]))) == pytest.approx(per[0])  # zero confidence: ignored
    assert float(system._loss(logits, _batch([2.0, 2.0]))) == pytest.approx(sum(per) / 2)  # only relative weights
    unweighted = _system(target=target, use_weights=False)
    assert float(unweighted._loss(logits, _batch([1.0, 0.0]))) == pytest.approx(sum(per) / 2)


def test_soft_targets_need_probabilities():
    with pytest.raises(ConfigError, match="target"):
        _system(target="fuzzy")
    with pytest.raises(ConfigError, match="prob"):
        _system(target="soft")._loss(torch.tensor(LOGITS), {"label": torch.tensor(LABELS)})


def test_a_short_fit_on_labeled_windows_with_soft_targets(tmp_path):
    torch.manual_seed(0)
    frames = make_frames({1: list(range(30)), 2: list(range(5, 30))})
    n = len(frames)
    labels = (frames.frame // 10 % 3).astype("int64")
    probs = torch.nn.functional.one_hot(torch.from_numpy(labels), 3).float().numpy() * 0.8 + 0.2 / 3
    sessions = [LabeledSession(frames, labels, probs=probs, weights=torch.rand(n).numpy(), session=s) for s in "abc"]
    dm = LabeledDataModule(
        train=sessions[:1],
        val=sessions[1:2],
        test=sessions[2:],
        class_names=["a", "b", "c"],
        window=4,
        stride=2,
        inputs=("spec",),
        batch_size=8,
    )
    system = ClassificationSystem(
        MicroDopplerCnn(3, width=4),
        dm.class_names,
        optimizer=functools.partial(torch.optim.AdamW, lr=0.01),
        target="soft",
    )
    trainer = L.Trainer(
        max_epochs=1,
        accelerator="cpu",
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        default_root_dir=tmp_path,
    )
    trainer.fit(system, datamodule=dm)
    result = trainer.test(system, datamodule=dm, verbose=False)[0]
    assert 0.0 <= result["test/acc"] <= 1.0 and math.isfinite(result["test/loss"])
    assert "test/file_acc" not in result  # track windows have no file to vote over


def _softmax(row: list[float]) -> list[float]:
    return [math.exp(v) for v in _log_softmax(row)]


def test_generalised_cross_entropy_by_hand():
    logits, q = torch.tensor(LOGITS), 0.7
    hard = [(1 - _softmax(r)[y] ** q) / q for r, y in zip(LOGITS, LABELS, strict=True)]
    assert float(_system(gce_q=q)._loss(logits, _batch())) == pytest.approx(sum(hard) / 2, rel=1e-6)
    soft = [
        sum(pi * (1 - si**q) / q for pi, si in zip(p, _softmax(r), strict=True))
        for r, p in zip(LOGITS, PROBS, strict=True)
    ]
    assert float(_system(gce_q=q, target="soft")._loss(logits, _batch())) == pytest.approx(sum(soft) / 2, rel=1e-6)
    # With q = 1 it is the mean absolute error 1 - p_y, bounded by 1 however wrong the label is.
    assert float(
        _system(gce_q=1.0)._loss(torch.tensor([[50.0, 0.0, 0.0]]), {"label": torch.tensor([2])})
    ) == pytest.approx(1.0)
    with pytest.raises(ConfigError, match="gce_q"):
        _system(gce_q=1.5)


def test_frame_loss_by_hand_ignores_unlabeled_rows_and_weights_by_confidence():
    frame_logits = torch.tensor([[[2.0, 0.0, -1.0], [0.5, 0.5, 0.0], [9.0, 0.0, 0.0]]])  # [B=1, T=3, C]
    batch = {"frame_label": torch.tensor([[0, 2, -1]]), "frame_weight": torch.tensor([[0.9, 0.3, 5.0]])}
    per = [-_log_softmax(LOGITS[0])[0], -_log_softmax(LOGITS[1])[2]]
    system = _system()
    assert float(system._frame_loss(frame_logits, batch)) == pytest.approx((0.9 * per[0] + 0.3 * per[1]) / 1.2)
    unweighted = _system(use_weights=False)
    assert float(unweighted._frame_loss(frame_logits, batch)) == pytest.approx(sum(per) / 2)


@pytest.mark.filterwarnings("ignore:You are trying to `self.log\\(\\)`")
def test_frame_loss_trains_the_frame_head_and_skips_a_student_without_one():
    from radteach.models.point_tcn import PointStatsTcn

    with pytest.warns(UserWarning, match="no frame head"):
        headless = ClassificationSystem(PointStatsTcn(3), ["a", "b", "c"], optimizer=torch.optim.SGD, frame_loss=0.5)
    assert headless.frame_loss == 0.0
    with pytest.raises(ConfigError, match="frame_loss"):
        _system(frame_loss=-1.0)
    system = ClassificationSystem(PointStatsTcn(3, frame_head=True), ["a", "b", "c"], optimizer=torch.optim.SGD,
                                  frame_loss=0.5)
    batch = {"points": torch.randn(2, 6, 4, 5), "mask": torch.ones(2, 6, 4, dtype=torch.bool),
             "label": torch.tensor([0, 1]), "frame_label": torch.tensor([[0] * 6, [1] * 6])}
    system.model.eval()  # no dropout: the two calls must agree
    logits, frame_logits = system.model(batch, per_frame=True)
    assert logits.shape == (2, 3) and frame_logits.shape == (2, 6, 3)
    torch.testing.assert_close(system.model(batch), logits)
    system.model.train()
    assert torch.isfinite(system.training_step(batch, 0))
