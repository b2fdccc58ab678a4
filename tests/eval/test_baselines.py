"""RadHAR baselines: the voxel models' forward/backward contract, and smoke runs of every baseline on a
few files of the real training split (skipped, saying why, when the split is not available)."""

from __future__ import annotations

import tarfile
from collections import Counter
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from shared_data import shared_data_dir

from radteach.data.radhar import RadharWindows, split_by_file
from radteach.errors import ConfigError
from radteach.eval import baselines
from radteach.io.radhar import ACTIVITIES, load_root
from radteach.models.radhar_baselines import TdCnnBiLstm, VoxelMlp

ARCHIVE = (shared_data_dir() / "radhar" / "train.tar.xz") if shared_data_dir() else None
FILES_PER_ACTIVITY = 4
KEYS = {"name", "val_acc", "test_acc", "seconds", "n_train", "n_val", "n_test", "model", "inputs"}


@pytest.mark.parametrize("make, free", [
    (lambda: TdCnnBiLstm(), (5,)),
    (lambda: TdCnnBiLstm(size="authors"), (2,)),
    (lambda: VoxelMlp(40), ()),
], ids=["cnn_bilstm_small", "cnn_bilstm_authors", "mlp"])
def test_models_forward_backward(make, free):
    torch.manual_seed(0)
    model = make()
    batch = model.input_spec.dummy_batch(batch_size=3, free=free)
    logits = model(batch)
    assert logits.shape == (3, len(ACTIVITIES))
    logits.logsumexp(dim=1).sum().backward()
    for name, p in model.named_parameters():
        assert p.grad is not None and torch.isfinite(p.grad).all() and p.grad.abs().sum() > 0, name


@pytest.fixture(scope="module")
def real_subset(tmp_path_factory):
    """The first FILES_PER_ACTIVITY files of each activity in the archive, unpacked once, as windows."""
    if ARCHIVE is None or not ARCHIVE.is_file():
        pytest.skip(f"RadHAR training archive not found ({ARCHIVE or 'no shared/data folder'}; "
                    f"set RADTEACH_SHARED_DATA to the folder holding radhar/train.tar.xz)")
    root = tmp_path_factory.mktemp("radhar_subset") / "Train"
    taken: Counter[str] = Counter()
    with tarfile.open(ARCHIVE) as tf:
        for member in tf:
            parts = Path(member.name).parts
            if not member.isfile() or len(parts) < 3 or parts[-2] not in ACTIVITIES:
                continue
            activity = parts[-2]
            if taken[activity] < FILES_PER_ACTIVITY:
                (root / activity).mkdir(parents=True, exist_ok=True)
                (root / activity / parts[-1]).write_bytes(tf.extractfile(member).read())
                taken[activity] += 1
    recs = load_root(root, cache_dir=root.parent / "cache", progress=False)
    train_idx, val_idx = split_by_file(recs, val_fraction=0.25, seed=0)
    train = RadharWindows([recs[i] for i in train_idx])
    val = RadharWindows([recs[i] for i in val_idx])
    return recs, train, val


def check_result(result, name, train, val, test=None):
    assert set(result) == KEYS and result["name"] == name
    assert 0.0 <= result["val_acc"] <= 1.0 and result["seconds"] > 0
    assert (result["n_train"], result["n_val"]) == (len(train), len(val))
    assert (result["test_acc"] is None) == (test is None)


def test_real_subset_split_by_file(real_subset):
    recs, train, val = real_subset
    assert Counter(r.activity for r in recs) == {a: FILES_PER_ACTIVITY for a in ACTIVITIES}
    assert len(val.recordings) == len(ACTIVITIES)  # one file of four per activity
    assert not {r.path for r in train.recordings} & {r.path for r in val.recordings}
    # about 20 s at ~30 frames/s per file: each file gives roughly (F - 61) / 10 + 1 windows
    assert all(r.num_frames > 400 for r in recs) and len(val) >= 5 * 40


def test_hgb_smoke_on_real_files(real_subset):
    _, train, val = real_subset
    result = baselines.hgb_baseline(train, val, val, max_iter=40)
    check_result(result, "hgb", train, val, val)
    assert result["val_acc"] > 0.6  # five classes: chance is 0.2
    assert result["test_acc"] == result["val_acc"]


def test_voxel_baselines_smoke_on_real_files(real_subset):
    _, train, val = real_subset
    small_val = RadharWindows(val.recordings, stride=60)
    check_result(baselines.svm_baseline(train, small_val, n_components=16, max_train_windows=300), "svm",
                 train, small_val)
    check_result(baselines.mlp_baseline(train, small_val, epochs=2), "mlp", train, small_val)
    result = baselines.cnn_bilstm_baseline(train, small_val, epochs=1, max_train_windows=32)
    check_result(result, "cnn_bilstm", train, small_val)
    assert "32 training windows" in result["inputs"]


def test_voxel_window_sums_count_every_counted_point(real_subset):
    _, _, val = real_subset
    rec = val.recordings[0]
    x, y = baselines.voxel_window_sums(RadharWindows([rec], stride=100, binning="even"))
    assert x.shape == (len(y), 10 * 32 * 32) and np.all(y == rec.label)
    # even bins count every point once: a window's sum is its number of points
    starts = np.arange(len(y)) * 100
    np.testing.assert_array_equal(x.sum(axis=1), rec.frame_offsets[starts + 60] - rec.frame_offsets[starts])
    # the authors' binning leaves out the points in the top bin of any axis: fewer, never more
    x_authors, _ = baselines.voxel_window_sums(RadharWindows([rec], stride=100))
    assert np.all(x_authors.sum(axis=1) < x.sum(axis=1))


def test_run_by_name_on_a_data_module(real_subset):
    _, train, val = real_subset
    module = SimpleNamespace(train_recordings=train.recordings, val_recordings=val.recordings,
                             test_recordings=None, window=60, stride=30)
    result = baselines.run("hgb", module, seed=0, max_iter=20)
    assert result["n_train"] == len(RadharWindows(train.recordings, stride=30)) and result["test_acc"] is None
    with pytest.raises(ConfigError, match="baselines: found 'knn', expected some of hgb, svm, mlp, cnn_bilstm"):
        baselines.run("knn", module)


@pytest.mark.parametrize("name, options", [
    ("hgb", {"max_iter": 5}),
    ("svm", {"n_components": 8, "max_train_windows": 100}),
    ("mlp", {"epochs": 1}),
    ("cnn_bilstm", {"epochs": 1, "max_train_windows": 8}),
])
def test_every_baseline_scores_an_empty_validation_set_as_nan(real_subset, name, options):
    """A refit on every file has no validation windows: each baseline still fits and tests, val_acc is NaN."""
    _, train, val = real_subset
    empty = RadharWindows([])
    small_test = RadharWindows(val.recordings, stride=120)
    result = baselines.BASELINES[name](train, empty, small_test, **options)
    assert np.isnan(result["val_acc"]) and result["n_val"] == 0
    assert 0.0 <= result["test_acc"] <= 1.0 and result["n_test"] == len(small_test)
