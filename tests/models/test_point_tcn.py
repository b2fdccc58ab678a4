"""PointStatsTcn: its frame statistics and window summary against hand computations, every option's
forward / backward pass, padding invariance, and translation invariance without the window summary."""

from __future__ import annotations

import math

import pytest
import torch

from radteach.models.point_tcn import FRAME_STATS, PointStatsTcn, doppler_profiles, frame_statistics, window_summary


def test_frame_statistics_by_hand():
    # One window of two frames: frame 0 has three real points and one padded one, frame 1 is empty.
    pts = torch.zeros(1, 2, 4, 5)
    pts[0, 0, :3] = torch.tensor([[0.0, 1.0, 0.0, -1.0, 30.0], [1.0, 2.0, 1.0, 0.0, 32.0], [2.0, 3.0, 2.0, 1.0, 34.0]])
    pts[0, 0, 3] = 99.0  # padding: must be ignored
    mask = torch.zeros(1, 2, 4, dtype=torch.bool)
    mask[0, 0, :3] = True
    centre = torch.tensor([[1.0, 1.0, 0.0]])
    s = frame_statistics(pts, mask, centre, intensity_db=(30.0, 2.0))[0]
    got = dict(zip(FRAME_STATS, s[0].tolist(), strict=True))
    sd = math.sqrt(2.0 / 3.0)  # population std of (0, 1, 2)
    expected = {
        "log_count": math.log(4.0),
        "cx": 0.0,
        "cy": 1.0,
        "cz": 1.0,
        "sx": sd,
        "sy": sd,
        "sz": sd,
        "ex": 2.0,
        "ey": 2.0,
        "ez": 2.0,
        "v_mean": 0.0,
        "v_std": sd,
        "v_min": -1.0,
        "v_max": 1.0,
        "i_mean": 1.0,
        "i_std": 2 * sd / 2.0,
    }
    assert got == pytest.approx(expected, abs=1e-6)
    assert s[1].tolist() == [0.0] * len(FRAME_STATS)  # the empty frame


def test_window_summary_fft_of_a_cosine():
    # cz(t) = 0.3 cos(2π·3t/T) + 1: |rfft|/T is 0.3 / 2 at bin 3 and 0 at the other bins 1..8.
    t = 60
    stats = torch.zeros(2, t, len(FRAME_STATS))
    stats[..., FRAME_STATS.index("cz")] = 1.0 + 0.3 * torch.cos(2 * math.pi * 3 * torch.arange(t) / t)
    stats[1, :, FRAME_STATS.index("v_mean")] = 0.5  # a constant: no spectrum after the mean is removed
    centre = torch.tensor([[0.1, 2.0, 0.5], [0.0, 1.0, 0.0]])
    out = window_summary(stats, centre, fft_bins=8)
    n = len(FRAME_STATS)
    assert out.shape == (2, 4 * n + 3 + 16)
    cz_fft = out[:, 4 * n + 3 : 4 * n + 3 + 8]
    expected = torch.zeros(8)
    expected[2] = 0.15  # bin 3
    torch.testing.assert_close(cz_fft[0], expected, atol=1e-6, rtol=0)
    torch.testing.assert_close(out[:, 4 * n + 3 + 8 :], torch.zeros(2, 8), atol=1e-6, rtol=0)
    torch.testing.assert_close(out[:, 4 * n : 4 * n + 3], centre)
    i = FRAME_STATS.index("cz")
    assert out[0, i].item() == pytest.approx(1.0, abs=1e-6)  # mean over time
    assert out[0, n + i].item() == pytest.approx(0.3 / math.sqrt(2), abs=1e-5)  # std of a cosine
    assert out[0, 2 * n + i].item() == pytest.approx(0.7, abs=1e-5)  # min
    assert out[0, 3 * n + i].item() == pytest.approx(1.3, abs=1e-6)  # max


def test_the_spectra_follow_fft_stats():
    # ex(t) = 0.2 cos(2π·5t/T) + 0.6 (a jumping jack's lateral extent): bin 5 holds 0.1, in fft_stats' order.
    t = 40
    stats = torch.zeros(1, t, len(FRAME_STATS))
    stats[..., FRAME_STATS.index("ex")] = 0.6 + 0.2 * torch.cos(2 * math.pi * 5 * torch.arange(t) / t)
    out = window_summary(stats, torch.zeros(1, 3), fft_bins=6, fft_stats=("cz", "ex"))
    n = len(FRAME_STATS)
    assert out.shape == (1, 4 * n + 3 + 12)
    expected = torch.zeros(12)
    expected[6 + 4] = 0.1
    torch.testing.assert_close(out[0, 4 * n + 3 :], expected, atol=1e-6, rtol=0)
    model = PointStatsTcn(num_classes=3, fft_stats=["cz", "v_mean", "ex"])  # a list, as Hydra gives it
    assert model.summary_norm.num_features == 4 * n + 3 + 3 * 8
    with pytest.raises(ValueError, match="fft_stats has width"):
        PointStatsTcn(num_classes=3, fft_stats=("cz", "width"))


def test_short_windows_pad_the_spectrum():
    out = window_summary(torch.randn(1, 6, len(FRAME_STATS)), torch.zeros(1, 3), fft_bins=8)
    assert out.shape == (1, 4 * len(FRAME_STATS) + 3 + 16)
    assert (out[0, -8 + 3 :] == 0).all()  # T = 6: rfft bins 1..3 exist, 4..8 are padding


OPTIONS = [
    {},
    {"point_encoder": True},
    {"point_encoder": True, "attention": True},
    {"summary": False},
    {"depth": 1, "kernel": 3},
    {"track_speed": True},
    {"track_speed": True, "micro_doppler": True, "doppler_bins": 16},
    {"centre_frames": 3},
]


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "default")
def test_every_option_trains_and_ignores_padding(options):
    torch.manual_seed(0)
    model = PointStatsTcn(num_classes=5, **options)
    batch = model.input_spec.dummy_batch(4, free=(12, 9))
    batch["points"][..., 4] = 28 + 3 * batch["points"][..., 4]
    model(batch).logsumexp(dim=1).sum().backward()
    for name, p in model.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all(), name
    model.eval()
    garbage = {
        **batch,
        "points": torch.where(batch["mask"][..., None], batch["points"], 1e3 * torch.randn_like(batch["points"])),
    }
    with torch.no_grad():
        torch.testing.assert_close(model(batch), model(garbage))


def test_without_the_summary_a_translation_changes_nothing():
    # Every input the network sees is relative to a centroid except the window centre in the summary.
    torch.manual_seed(2)
    model = PointStatsTcn(num_classes=5, point_encoder=True, summary=False).eval()
    batch = model.input_spec.dummy_batch(3, free=(10, 8))
    moved = batch["points"].clone()
    moved[..., :3] += torch.tensor([0.7, -1.5, 0.4])
    with torch.no_grad():
        torch.testing.assert_close(model(batch), model({**batch, "points": moved}), atol=1e-4, rtol=1e-4)


def test_track_speed_is_read_only_when_asked_for():
    torch.manual_seed(3)
    with_speed = PointStatsTcn(num_classes=4, track_speed=True).eval()
    assert with_speed.input_spec.shapes["speed"] == (-1,)
    assert "speed" not in PointStatsTcn(num_classes=4).input_spec.shapes
    batch = with_speed.input_spec.dummy_batch(3, free=(10, 8))
    with torch.no_grad():
        assert not torch.allclose(with_speed(batch), with_speed({**batch, "speed": batch["speed"] + 3.0}))


def test_doppler_profiles_are_each_frames_mean_and_max():
    # Two frames of three micro-Doppler columns over two velocity bins.
    spec = torch.tensor([[[1.0, 0.0], [2.0, 3.0], [3.0, 0.0], [0.0, -1.0], [0.0, -2.0], [6.0, -3.0]]])
    expected = torch.tensor([[[2.0, 1.0, 3.0, 3.0], [2.0, -2.0, 6.0, -1.0]]])
    torch.testing.assert_close(doppler_profiles(spec, frames=2), expected)
    with pytest.raises(ValueError, match="multiple of the window's 4 frames"):
        doppler_profiles(spec, frames=4)


def test_micro_doppler_is_read_only_when_asked_for():
    torch.manual_seed(4)
    model = PointStatsTcn(num_classes=4, micro_doppler=True, doppler_bins=8).eval()
    assert model.input_spec.shapes["spec"] == (-1, 8)
    assert "spec" not in PointStatsTcn(num_classes=4).input_spec.shapes
    batch = model.input_spec.dummy_batch(3, free=(10, 8))
    batch["spec"] = torch.randn(3, 20, 8)  # 2 columns per frame
    with torch.no_grad():
        assert not torch.allclose(model(batch), model({**batch, "spec": batch["spec"].flip(-1)}))


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="kernel"):
        PointStatsTcn(num_classes=5, kernel=4)
    with pytest.raises(ValueError, match="in_features"):
        PointStatsTcn(num_classes=5, in_features=3)
    with pytest.raises(ValueError, match="centre_frames"):
        PointStatsTcn(num_classes=5, centre_frames=-1)


def test_the_centre_readout_is_the_mean_of_the_middle_frames():
    torch.manual_seed(4)
    model = PointStatsTcn(num_classes=4, width=8, centre_frames=3, summary=False).eval()
    batch = model.input_spec.dummy_batch(2, free=(9, 6))
    seen = {}
    model.temporal.register_forward_hook(lambda _m, _i, out: seen.update(z=out.transpose(1, 2)))
    model.head[1].register_forward_hook(lambda _m, inputs, _o: seen.update(head_in=inputs[0]))
    with torch.no_grad():
        model(batch)
    d = 16
    z = seen["z"]  # [B, T = 9, d]: the middle three frames are 3, 4 and 5
    torch.testing.assert_close(seen["head_in"][:, :d], z.mean(dim=1))
    torch.testing.assert_close(seen["head_in"][:, 2 * d : 3 * d], (z[:, 3] + z[:, 4] + z[:, 5]) / 3)
