"""RadHAR training augmentation (radteach.data.radhar.Augment): off by default and for validation /
test, on only for the data module's training windows; shapes, masks and untouched columns; the
time shift's clipping; rotation about the vertical; determinism under a seed; config errors."""

from __future__ import annotations

import lightning as L
import numpy as np
import pytest
import torch

from radteach.data.datamodule import RadharDataModule
from radteach.data.radhar import Augment, RadharWindows, augment_points, shifted_start
from radteach.errors import ConfigError
from radteach.io.radhar import ACTIVITIES, Recording
from tests.radhar_files import write_root

ALL_ON = {"time_shift": 5, "rotate_deg": 15.0, "scale": 0.1, "jitter_m": 0.02, "point_drop": 0.2}


def recording(num_frames: int = 100, label: int = 0, seed: int = 0, path: str = "mem.txt") -> Recording:
    """A Recording of ``num_frames`` frames of 3..40 random points each (radteach axes); frame f's points
    have velocity f and intensity 100 + f, so a window's frames can be told apart."""
    rng = np.random.default_rng(seed)
    frames = []
    for f in range(num_frames):
        n = int(rng.integers(3, 41))
        xyz = rng.normal([0.0, 2.0, 0.5], 0.3, size=(n, 3))
        frames.append(np.column_stack([xyz, np.full(n, float(f)), np.full(n, 100.0 + f)]))
    points = np.concatenate(frames).astype(np.float32)
    offsets = np.concatenate([[0], np.cumsum([len(f) for f in frames])]).astype(np.int64)
    return Recording(path, ACTIVITIES[label], label, points, offsets, 100.0 + np.arange(num_frames) / 30.0)


def recordings() -> list[Recording]:
    return [recording(100, 0, 0, "a.txt"), recording(85, 2, 1, "b.txt")]


def items(ds: RadharWindows, seed: int = 0) -> list[dict]:
    torch.manual_seed(seed)
    return [ds[i] for i in range(len(ds))]


def assert_valid(item: dict, max_points: int = 16, length: int = 60) -> None:
    p, m = item["points"], item["mask"]
    assert p.shape == (length, max_points, 5) and p.dtype == torch.float32
    assert m.shape == (length, max_points) and m.dtype == torch.bool
    assert torch.all(p[~m] == 0)  # padding is zeros
    # real points first in every frame: once a slot is padding, every later one is
    assert torch.all(m[:, 1:] <= m[:, :-1])
    assert torch.isfinite(p).all()


# --------------------------------------------------------------------------------------- off / on
def test_off_by_default_gives_identical_items_and_leaves_torch_rng_alone():
    recs = recordings()
    plain = RadharWindows(recs, max_points=16)
    zeros = RadharWindows(recs, max_points=16, augment={k: 0 for k in ALL_ON})
    assert not plain.augment.active and not zeros.augment.active
    torch.manual_seed(3)
    before = torch.get_rng_state()
    a = [plain[i] for i in range(len(plain))]
    assert torch.equal(torch.get_rng_state(), before)  # no draw: un-augmented runs are as before
    b = items(zeros, seed=99)
    for x, y in zip(a, b, strict=True):
        assert torch.equal(x["points"], y["points"]) and torch.equal(x["mask"], y["mask"])
        assert x["meta"] == y["meta"] and x["label"] == y["label"]


def test_on_changes_items_keeps_shapes_masks_labels_and_velocity_intensity():
    recs = recordings()
    plain = RadharWindows(recs, max_points=16)
    aug = RadharWindows(recs, max_points=16, augment=ALL_ON)
    changed = 0
    for x, y in zip(items(plain), items(aug, seed=1), strict=True):
        assert_valid(y)
        assert y["label"] == x["label"] and y["meta"]["file"] == x["meta"]["file"]
        changed += not torch.equal(x["points"], y["points"])
        # velocity / intensity untouched: each real point's (v, i) is one of its frame's own values, and
        # frame t of the window is recording frame start + t (velocity f, intensity 100 + f)
        start = y["meta"]["start_frame"]
        frame_of = torch.arange(start, start + 60, dtype=torch.float32)[:, None].expand(-1, 16)
        m = y["mask"]
        assert torch.equal(y["points"][..., 3][m], frame_of[m])
        assert torch.equal(y["points"][..., 4][m], 100.0 + frame_of[m])
        assert abs(start - x["meta"]["start_frame"]) <= 5
    assert changed == len(plain)


def test_same_seed_same_items_other_seed_other_items():
    ds = RadharWindows(recordings(), max_points=16, augment=ALL_ON)
    a, b, c = items(ds, seed=7), items(ds, seed=7), items(ds, seed=8)
    for x, y in zip(a, b, strict=True):
        assert torch.equal(x["points"], y["points"]) and torch.equal(x["mask"], y["mask"])
    assert any(not torch.equal(x["points"], z["points"]) for x, z in zip(a, c, strict=True))


# ------------------------------------------------------------------------------------------- parts
def test_rotation_preserves_horizontal_norms_height_and_order():
    rec = recording(70)
    plain = RadharWindows([rec], max_points=16)[0]
    torch.manual_seed(0)
    rot = RadharWindows([rec], max_points=16, augment={"rotate_deg": 15.0})[0]
    assert torch.equal(rot["mask"], plain["mask"])
    m = plain["mask"]
    p, q = plain["points"][m].double(), rot["points"][m].double()
    torch.testing.assert_close(torch.hypot(q[:, 0], q[:, 1]), torch.hypot(p[:, 0], p[:, 1]), atol=1e-5, rtol=0)
    assert torch.equal(q[:, 2:], p[:, 2:])  # z, velocity, intensity unchanged
    # one angle for the whole window, within +-15 degrees, not zero
    angle = torch.atan2(q[:, 1], q[:, 0]) - torch.atan2(p[:, 1], p[:, 0])
    angle = torch.remainder(angle + torch.pi, 2 * torch.pi) - torch.pi
    assert float(angle.std()) < 1e-4 and 0 < abs(float(angle.mean())) <= np.deg2rad(15.0) + 1e-6


def test_rotation_by_hand():
    # angle 90 degrees exactly: (x, y) -> (-y, x)
    pts = np.zeros((1, 3, 5), dtype=np.float32)
    pts[0, 0] = [1.0, 2.0, 0.5, 0.3, 30.0]
    pts[0, 1] = [0.0, 3.0, 1.0, -0.2, 20.0]
    mask = np.array([[True, True, False]])

    class Fixed(np.random.Generator):
        def uniform(self, low=0.0, high=1.0, size=None):
            return high

    out, m = augment_points(pts, mask, Augment(rotate_deg=90.0), Fixed(np.random.PCG64(0)))
    np.testing.assert_allclose(out[0, 0], [-2.0, 1.0, 0.5, 0.3, 30.0], atol=1e-6)
    np.testing.assert_allclose(out[0, 1], [-3.0, 0.0, 1.0, -0.2, 20.0], atol=1e-6)
    assert np.all(out[0, 2] == 0) and m.tolist() == mask.tolist()
    assert pts[0, 0, 0] == 1.0  # the input is not changed


def test_scale_keeps_the_window_centroid_and_scales_spread():
    rec = recording(70)
    plain = RadharWindows([rec], max_points=16)[0]
    torch.manual_seed(0)
    sc = RadharWindows([rec], max_points=16, augment={"scale": 0.2})[0]
    m = plain["mask"]
    p, q = plain["points"][m][:, :3].double(), sc["points"][m][:, :3].double()
    torch.testing.assert_close(q.mean(0), p.mean(0), atol=1e-5, rtol=0)
    ratio = (q - q.mean(0)).norm(dim=1) / (p - p.mean(0)).norm(dim=1)
    assert float(ratio.std()) < 1e-4 and 0.8 - 1e-6 <= float(ratio.mean()) <= 1.2 + 1e-6
    assert abs(float(ratio.mean()) - 1.0) > 1e-6


def test_jitter_moves_real_points_only_and_dropout_compacts_frames():
    rec = recording(70)
    plain = RadharWindows([rec], max_points=16)[0]
    torch.manual_seed(0)
    jit = RadharWindows([rec], max_points=16, augment={"jitter_m": 0.05})[0]
    assert torch.equal(jit["mask"], plain["mask"])
    d = (jit["points"] - plain["points"])[plain["mask"]][:, :3]
    assert 0.03 < float(d.std()) < 0.07
    torch.manual_seed(0)
    drop = RadharWindows([rec], max_points=16, augment={"point_drop": 0.5})[0]
    assert_valid(drop)
    kept, total = int(drop["mask"].sum()), int(plain["mask"].sum())
    assert 0.35 * total < kept < 0.65 * total
    # the points kept are the frame's points, in their order
    for t in range(60):
        real = plain["points"][t][plain["mask"][t]]
        left = drop["points"][t][drop["mask"][t]]
        rows = [int(torch.nonzero((real == r).all(dim=1))[0]) for r in left]
        assert rows == sorted(rows)


def test_time_shift_is_clipped_to_the_recording():
    rng = np.random.default_rng(0)
    # 70 frames, last unused: starts 0..9 fit a 60-frame window
    shifted = [shifted_start(s, 70, 60, 5, rng) for s in (0, 9) for _ in range(200)]
    assert min(shifted) == 0 and max(shifted) == 9
    assert shifted_start(4, 70, 60, 0, rng) == 4
    moved = {shifted_start(20, 200, 60, 5, rng) for _ in range(500)}
    assert moved == set(range(15, 26))
    rec = recording(71)  # windows at 0 and 10; a shift may reach 0..10 only
    ds = RadharWindows([rec], max_points=16, augment={"time_shift": 5})
    torch.manual_seed(0)
    starts = {ds[i]["meta"]["start_frame"] for _ in range(100) for i in range(len(ds))}
    assert starts <= set(range(0, 11)) and len(starts) > 3
    item = ds[1]
    assert item["meta"]["start_time"] == pytest.approx(float(rec.frame_times[item["meta"]["start_frame"]]))


def test_voxels_mode_takes_the_time_shift():
    ds = RadharWindows([recording(90)], mode="voxels", augment=ALL_ON)
    torch.manual_seed(0)
    item = ds[0]
    assert item["voxels"].shape == (60, 10, 32, 32)


# ------------------------------------------------------------------------------------------ config
@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"time_shift": -1}, "data.augment.time_shift: found -1, expected an integer >= 0"),
        ({"time_shift": 2.5}, "data.augment.time_shift: found 2.5"),
        ({"rotate_deg": 200}, "data.augment.rotate_deg: found 200, expected a number in"),
        ({"scale": 0.7}, "data.augment.scale: found 0.7"),
        ({"jitter_m": -0.1}, "data.augment.jitter_m: found -0.1"),
        ({"point_drop": 1.0}, "data.augment.point_drop: found 1.0"),
        ({"point_drop": "a lot"}, "data.augment.point_drop: found 'a lot'"),
        ({"rotation": 5}, "data.augment: found key 'rotation', expected some of time_shift"),
        (5, "data.augment: found 5, expected a mapping"),
    ],
)
def test_bad_config_values_are_config_errors(options, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")) as info:
        Augment.from_config(options)
    assert "\n" not in str(info.value)


# ------------------------------------------------------------------------------------- data module
def test_datamodule_augments_training_windows_only(tmp_path):
    root = write_root(tmp_path / "Train", files_per_activity=3, frames=90, seed=0)
    test = write_root(tmp_path / "Test", files_per_activity=1, frames=90, seed=1)
    kw = dict(train_root=str(root), test_root=str(test), max_points=16, cache_dir=str(tmp_path / "cache"))
    plain = RadharDataModule(**kw)
    aug = RadharDataModule(**kw, augment=ALL_ON)
    for dm in (plain, aug):
        dm.setup()
    assert aug.train_dataloader().dataset.augment == Augment(**ALL_ON)
    for name in ("val_dataloader", "test_dataloader"):
        a, b = getattr(plain, name)(), getattr(aug, name)()
        assert not b.dataset.augment.active
        for x, y in zip(a, b, strict=True):
            assert torch.equal(x["points"], y["points"]) and torch.equal(x["mask"], y["mask"])

    def first_batch(dm):
        L.seed_everything(0, workers=True, verbose=False)
        return next(iter(dm.train_dataloader()))

    p, a1, a2 = first_batch(plain), first_batch(aug), first_batch(aug)
    assert torch.equal(p["label"], a1["label"])  # the same shuffle: augmentation draws after it
    assert not torch.equal(p["points"], a1["points"])
    assert torch.equal(a1["points"], a2["points"]) and torch.equal(a1["mask"], a2["mask"])
    with pytest.raises(ConfigError, match="data.augment.scale"):
        RadharDataModule(**kw, augment={"scale": 2})
