"""The range-Doppler, micro-Doppler and fusion students: the common constructor, declared inputs, any map size,
and Doppler-sign awareness (approaching and receding must not look the same)."""

from __future__ import annotations

import pytest
import torch

from radteach.models.doppler_students import FusionStudent, MicroDopplerCnn, RangeDopplerCnn


def test_declared_inputs():
    assert RangeDopplerCnn(4).input_spec.shapes == {"rd": (-1, 64, 16)}
    assert MicroDopplerCnn(4).input_spec.shapes == {"spec": (-1, 64)}
    assert FusionStudent(4).input_spec.shapes == {"points": (-1, -1, 5), "mask": (-1, -1), "spec": (-1, 64)}
    assert RangeDopplerCnn(4, doppler_bins=32, range_bins=8).input_spec.shapes == {"rd": (-1, 32, 8)}


@pytest.mark.parametrize(
    "make",
    [
        lambda: RangeDopplerCnn(3, in_features=7, width=4, doppler_bins=32, range_bins=8),
        lambda: MicroDopplerCnn(3, in_features=7, width=4, doppler_bins=32),
        lambda: FusionStudent(3, in_features=4, width=8, spec_width=4, doppler_bins=32),
    ],
    ids=["range_doppler", "micro_doppler", "fusion"],
)
def test_other_sizes_and_in_features(make):
    torch.manual_seed(0)
    model = make()
    for free in ((4, 2), (9, 5)):  # a short and a longer window (PointNetTemporal pools time twice: T >= 4)
        batch = model.input_spec.dummy_batch(2, free=free)
        logits = model(batch)
        assert logits.shape == (2, 3) and torch.isfinite(logits).all()


@pytest.mark.parametrize(
    "key, make", [("rd", lambda: RangeDopplerCnn(3, width=4)), ("spec", lambda: MicroDopplerCnn(3, width=4))]
)
def test_mirrored_doppler_changes_the_output(key, make):
    torch.manual_seed(0)  # before building: the weights must not depend on the tests collected earlier
    model = make().eval()
    batch = model.input_spec.dummy_batch(2, free=(6,))
    x = torch.zeros_like(batch[key])
    axis = 2  # [B, T, D, R] and [B, L, F]: the Doppler axis
    x.narrow(axis, 40, 10).fill_(3.0)  # energy at positive velocities only
    with torch.no_grad():
        a = model.embed({key: x})
        b = model.embed({key: x.flip(axis)})
    # The window features (not the untrained head's near-constant logits) must tell the two signs apart.
    assert (a - b).abs().max() > 0.01 * a.abs().max()
