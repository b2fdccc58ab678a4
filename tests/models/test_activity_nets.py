"""The activity networks follow the student contract: forward on dummy batches from their declared input
spec, logits [B, C], a backward pass reaching every parameter with a finite gradient; they rebuild from
a weights file; bad constructor values are ConfigErrors."""

from __future__ import annotations

import pytest
import torch

from radteach.errors import ConfigError
from radteach.models.activity_nets import KeypointTemporalNet, SkeletonImageCnn
from radteach.models.weights import load_weights, save_weights

NETS = {
    "skeleton_cnn": lambda: SkeletonImageCnn(num_classes=4, in_channels=8, image_size=64, motion_features=9),
    "skeleton_cnn_image_only": lambda: SkeletonImageCnn(num_classes=3, in_channels=4, image_size=32, motion_features=0),
    "temporal_cnn": lambda: KeypointTemporalNet(num_classes=4, in_features=60, kind="cnn"),
    "temporal_gru": lambda: KeypointTemporalNet(num_classes=4, in_features=60, kind="gru", layers=2),
}


@pytest.mark.parametrize("name", NETS)
def test_forward_backward_and_finite_gradients(name):
    torch.manual_seed(0)
    model = NETS[name]()
    batch = model.input_spec.dummy_batch(3, free=(16,))
    logits = model(batch)
    assert logits.shape == (3, model.num_classes)
    logits.logsumexp(dim=1).sum().backward()
    for pname, p in model.named_parameters():
        assert p.grad is not None, pname
        assert torch.isfinite(p.grad).all(), pname


@pytest.mark.parametrize("name", ["skeleton_cnn", "temporal_cnn"])
def test_window_length_is_free(name):
    model = NETS[name]().eval()
    with torch.no_grad():
        for t in (9, 24):
            assert model(model.input_spec.dummy_batch(2, free=(t,))).shape == (2, 4)


@pytest.mark.parametrize("name", ["skeleton_cnn", "temporal_gru"])
def test_rebuilt_from_a_weights_file(name, tmp_path):
    torch.manual_seed(1)
    model = NETS[name]().eval()
    kwargs = {k: getattr(model, k) for k in ("num_classes",)}
    if isinstance(model, SkeletonImageCnn):
        kwargs |= {"in_channels": 8, "image_size": 64, "motion_features": 9}
    else:
        kwargs |= {"in_features": 60, "kind": "gru", "layers": 2}
    save_weights(model, tmp_path / "w.pt", kwargs)
    again, _ = load_weights(tmp_path / "w.pt", "activity", "test")
    batch = model.input_spec.dummy_batch(2, free=(16,))
    with torch.no_grad():
        torch.testing.assert_close(again(batch), model(batch))


@pytest.mark.parametrize(
    "build",
    [
        lambda: KeypointTemporalNet(kind="lstm"),
        lambda: KeypointTemporalNet(kernel=4),
        lambda: KeypointTemporalNet(num_classes=1),
        lambda: SkeletonImageCnn(width=0),
        lambda: SkeletonImageCnn(image_size=True),
    ],
)
def test_bad_constructor_values_are_config_errors(build):
    with pytest.raises(ConfigError):
        build()
