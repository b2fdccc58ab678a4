"""Baseline classifiers on RadHAR windows: gradient boosting on window features, and the authors'
SVM, MLP and time-distributed CNN + BiLSTM on voxels.

Each function takes window sets (:class:`radteach.data.radhar.RadharWindows`: train, val and an
optional test set; their ``mode`` does not matter, each baseline builds the inputs it needs) and
returns ``{"name", "val_acc" (NaN without validation windows), "test_acc" (None without a test set),
"seconds", "n_train", "n_val", "n_test", "model", "inputs"}``; ``seconds`` covers building the inputs, fitting
and evaluating.

Input reductions (the authors flatten a window's 60 × 10 × 32 × 32 = 614,400 voxel counts):

- SVM, MLP: the window's voxel grids summed over its 60 frames, 10 × 32 × 32 = 10,240 counts (the
  temporal order is lost; the per-frame min-max scaling is kept). SVM: PCA to 256 whitened
  components (the authors: 6000 on 614,400), RBF kernel, ``C=10``, ``gamma="scale"`` (the authors:
  ``C=1e3``, ``gamma=1e-4`` on their 6000), balanced class weights, as theirs.
- CNN + BiLSTM: the full [60, 10, 32, 32] windows, voxelised per batch; the network is reduced (see
  :mod:`radteach.models.radhar_baselines`), and ``max_train_windows`` can subsample training windows.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset

from radteach.data.radhar import RadharWindows, collate_windows, window_feature_matrix
from radteach.data.voxels import voxel_cells
from radteach.errors import ConfigError
from radteach.models.radhar_baselines import TdCnnBiLstm, VoxelMlp


def _result(name: str, started: float, model, inputs: str, train: RadharWindows, val: RadharWindows,
            test: RadharWindows | None, acc: Callable[[RadharWindows], float]) -> dict:
    """The baseline's result dict, ``acc`` scored on ``val`` and ``test``: NaN for an empty set (no
    validation files in a refit on all of them), None for no test set."""

    def score(ds: RadharWindows | None) -> float | None:
        return None if ds is None else float(acc(ds)) if len(ds) else float("nan")

    return {"name": name, "val_acc": score(val), "test_acc": score(test),
            "seconds": time.perf_counter() - started, "n_train": len(train), "n_val": len(val),
            "n_test": None if test is None else len(test), "model": model, "inputs": inputs}


def _subsample(n: int, limit: int | None, seed: int) -> np.ndarray:
    if limit is None or limit >= n:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=limit, replace=False))


# ------------------------------------------------------------------------------- gradient boosting
def hgb_baseline(train: RadharWindows, val: RadharWindows, test: RadharWindows | None = None, *, seed: int = 0,
                 max_iter: int = 200, learning_rate: float = 0.1, max_leaf_nodes: int = 31,
                 l2_regularization: float = 0.0, threads: int | None = 1) -> dict:
    """``HistGradientBoostingClassifier`` on :func:`radteach.data.radhar.window_features` (128 numbers a
    window: per-frame point statistics summarised over the window, plus FFT magnitudes). No early
    stopping (its internal split would be by window, hence leaky).

    ``threads`` caps its OpenMP threads (None: all cores). One thread is the default: on 2 cores that
    other processes keep busy, the fit took 290 s with both cores and 5 s with one (3 s on idle cores).
    """
    from sklearn.ensemble import HistGradientBoostingClassifier
    from threadpoolctl import threadpool_limits

    started = time.perf_counter()
    x_train, y_train = window_feature_matrix(train)
    model = HistGradientBoostingClassifier(max_iter=max_iter, learning_rate=learning_rate,
                                           max_leaf_nodes=max_leaf_nodes, l2_regularization=l2_regularization,
                                           early_stopping=False, random_state=seed)
    with threadpool_limits(limits=threads, user_api="openmp"):
        model.fit(x_train, y_train)

    def acc(ds: RadharWindows) -> float:
        x, y = window_feature_matrix(ds)
        with threadpool_limits(limits=threads, user_api="openmp"):
            return float((model.predict(x) == y).mean())

    return _result("hgb", started, model, "window_features", train, val, test, acc)


# ------------------------------------------------------------------------------------ voxel sums
def voxel_window_sums(windows: RadharWindows) -> tuple[np.ndarray, np.ndarray]:
    """(X float32 [W, 10 * 32 * 32], y int64 [W]): each window's voxel grids summed over its frames.

    Each recording's points are binned once (``windows.binning``, :func:`voxel_cells`); a window's sum
    counts the cells of the points of its frames."""
    size = int(np.prod(windows.voxel_shape))
    x = np.empty((len(windows), size), dtype=np.float32)
    for r in np.unique(windows.index[:, 0]):
        rows = np.flatnonzero(windows.index[:, 0] == r)
        rec = windows.recordings[r]
        frame, cell = voxel_cells(rec.points, rec.frame_offsets, windows.voxel_shape, windows.binning)
        starts = windows.index[rows, 1]
        first = np.searchsorted(frame, starts)
        last = np.searchsorted(frame, starts + windows.length)
        for row, a, b in zip(rows, first, last, strict=True):
            x[row] = np.bincount(cell[a:b], minlength=size)
    return x, windows.labels


def svm_baseline(train: RadharWindows, val: RadharWindows, test: RadharWindows | None = None, *, seed: int = 0,
                 n_components: int = 256, C: float = 10.0, max_train_windows: int | None = None) -> dict:
    """The authors' SVM (PCA with whitening, then an RBF ``SVC`` with balanced class weights) on
    time-summed voxel windows (module docstring); ``max_train_windows`` subsamples training windows."""
    from sklearn.decomposition import PCA
    from sklearn.pipeline import make_pipeline
    from sklearn.svm import SVC

    started = time.perf_counter()
    x_train, y_train = voxel_window_sums(train)
    keep = _subsample(len(y_train), max_train_windows, seed)
    x_train, y_train = x_train[keep], y_train[keep]
    n_comp = int(min(n_components, x_train.shape[0] - 1, x_train.shape[1]))
    model = make_pipeline(PCA(n_components=n_comp, whiten=True, svd_solver="randomized", random_state=seed),
                          SVC(kernel="rbf", C=C, gamma="scale", class_weight="balanced", random_state=seed))
    model.fit(x_train, y_train)

    def acc(ds: RadharWindows) -> float:
        x, y = voxel_window_sums(ds)
        return float((model.predict(x) == y).mean())

    inputs = f"voxel sums over time (10240) -> PCA {n_comp} whitened; {len(y_train)} training windows"
    return _result("svm", started, model, inputs, train, val, test, acc)


# ------------------------------------------------------------------------------------------ torch
def _fit_torch(model: torch.nn.Module, loader: DataLoader, epochs: int, lr: float) -> None:
    optimiser = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = torch.nn.CrossEntropyLoss()
    for _ in range(epochs):
        model.train()
        for batch in loader:
            optimiser.zero_grad()
            loss = loss_fn(model(batch), batch["label"])
            loss.backward()
            optimiser.step()


@torch.no_grad()
def _torch_accuracy(model: torch.nn.Module, loader: DataLoader) -> float:
    model.eval()
    right = total = 0
    for batch in loader:
        right += int((model(batch).argmax(dim=1) == batch["label"]).sum())
        total += len(batch["label"])
    return right / max(total, 1)


def _feature_loader(x: np.ndarray, y: np.ndarray, batch_size: int, shuffle: bool, seed: int) -> DataLoader:
    items = [{"features": torch.from_numpy(x[i]), "label": torch.tensor(int(y[i]))} for i in range(len(y))]

    def collate(batch: list[dict]) -> dict:
        return {"features": torch.stack([b["features"] for b in batch]),
                "label": torch.stack([b["label"] for b in batch])}

    gen = torch.Generator().manual_seed(seed)
    return DataLoader(items, batch_size=batch_size, shuffle=shuffle, collate_fn=collate, generator=gen)


def mlp_baseline(train: RadharWindows, val: RadharWindows, test: RadharWindows | None = None, *, seed: int = 0,
                 epochs: int = 30, batch_size: int = 64, lr: float = 1e-3) -> dict:
    """The authors' MLP (64-128-128-64, dropout 0.5, Adam 1e-3) on time-summed voxel windows,
    standardised with the training windows' mean and std."""
    started = time.perf_counter()
    torch.manual_seed(seed)
    x_train, y_train = voxel_window_sums(train)
    mean = x_train.mean(axis=0)
    std = x_train.std(axis=0)
    std[std == 0] = 1.0

    def scaled(x: np.ndarray) -> np.ndarray:
        return ((x - mean) / std).astype(np.float32)

    model = VoxelMlp(x_train.shape[1])
    _fit_torch(model, _feature_loader(scaled(x_train), y_train, batch_size, True, seed), epochs, lr)

    def acc(ds: RadharWindows) -> float:
        x, y = voxel_window_sums(ds)
        return _torch_accuracy(model, _feature_loader(scaled(x), y, 256, False, seed))

    return _result("mlp", started, model, "voxel sums over time (10240), standardised", train, val, test, acc)


def cnn_bilstm_baseline(train: RadharWindows, val: RadharWindows, test: RadharWindows | None = None, *,
                        seed: int = 0, epochs: int = 3, batch_size: int = 16, lr: float = 1e-3,
                        max_train_windows: int | None = None, size: str = "small") -> dict:
    """The authors' time-distributed CNN + BiLSTM (:class:`TdCnnBiLstm`, reduced by default) on voxel
    windows built on the fly; Adam, cross-entropy, ``epochs`` passes over (a subsample of
    ``max_train_windows``) training windows; the last epoch's model is evaluated."""
    started = time.perf_counter()
    torch.manual_seed(seed)

    def voxels(ds: RadharWindows) -> RadharWindows:
        view = copy.copy(ds)
        view.mode = "voxels"
        return view

    train_v = voxels(train)
    keep = _subsample(len(train_v), max_train_windows, seed)
    gen = torch.Generator().manual_seed(seed)
    loader = DataLoader(Subset(train_v, keep.tolist()), batch_size=batch_size, shuffle=True,
                        collate_fn=collate_windows, generator=gen)
    model = TdCnnBiLstm(size=size)
    _fit_torch(model, loader, epochs, lr)

    def acc(ds: RadharWindows) -> float:
        return _torch_accuracy(model, DataLoader(voxels(ds), batch_size=64, collate_fn=collate_windows))

    inputs = f"voxels [60, 10, 32, 32]; {len(keep)} training windows x {epochs} epochs; size={size}"
    return _result("cnn_bilstm", started, model, inputs, train, val, test, acc)


BASELINES = {"hgb": hgb_baseline, "svm": svm_baseline, "mlp": mlp_baseline, "cnn_bilstm": cnn_bilstm_baseline}


def run(name: str, datamodule, seed: int = 0, **kwargs) -> dict:
    """Baseline ``name`` (a key of :data:`BASELINES`) on the recordings of a set-up RadHAR data module
    (``train_recordings``, ``val_recordings``, optional ``test_recordings``; its ``window`` and
    ``stride``), windows as the data module makes them."""
    if name not in BASELINES:
        raise ConfigError(f"baselines: found '{name}', expected some of {', '.join(BASELINES)}")
    if getattr(datamodule, "train_recordings", None) is None:
        datamodule.setup("fit")
    length = int(getattr(datamodule, "window", 60))
    stride = int(getattr(datamodule, "stride", 10))

    def windows(recordings) -> RadharWindows:
        return RadharWindows(recordings, length=length, stride=stride)

    test_recs = getattr(datamodule, "test_recordings", None)
    return BASELINES[name](windows(datamodule.train_recordings), windows(datamodule.val_recordings),
                           windows(test_recs) if test_recs else None, seed=seed, **kwargs)
