"""Camera-labeled radar windows: `LabeledWindows` (a torch Dataset) and `LabeledDataModule`.

Input: one `LabeledSession` per recorded session, i.e. the session's `TrackFrames` (one row per
confirmed radar track and radar frame) with the labeler's per-row label (−1 = unlabeled), optionally
the teacher's class probabilities and its confidence.

Windows: ``window`` consecutive rows of ONE radar track in consecutive radar frames (a missing frame
ends a run, so a window never crosses a track or a gap), started every ``stride`` rows from the start
of each run. A window's label is that of its centre row (row ``window // 2``; for an even window the
later of the two middle rows); windows whose centre row is unlabeled are skipped, and with
``require_majority`` also windows whose centre label is held by no more than half of their rows.
``weight`` and ``prob`` are the centre row's.

Context: with ``context`` = c > 0 an item also carries the c rows before and the c rows after its
window (T = window + 2c), so the network sees what led to and followed the labeled moment (a fall
before a person lies still) while the windows, their labels and so the test population stay those
of ``window``. Where the run ends sooner, the edge row is repeated with its points masked out (an
empty frame, as when the track coasts).

Items (DESIGN.md's batch format, before collation):

- ``points`` float32 [T, P, 5] (columns `POINT_FEATURES`: dx, dy (m, world, relative to the track),
  z (m above the floor), radial velocity (m/s), SNR (dB); physical units, not normalised) and
  ``mask`` bool [T, P]; P = the window's largest point count capped at ``max_points`` (at least 1).
  A frame with more points keeps a random subset (in their original order) drawn from
  ``numpy.random.default_rng([seed, session index, row])``: the same frame gets the same subset in
  every window and epoch.
- ``rd`` float32 [T, D, R]: the range-Doppler crops (zero Doppler at D // 2), normalised.
- ``spec`` float32 [T·S, F]: the frames' micro-Doppler columns concatenated in time, normalised.
- ``speed`` float32 [T]: the radar track's filtered ground speed, hypot(vx, vy) (m/s), per frame (the
  tracker's, so a runner's pace survives a path across the line of sight that hides it from Doppler).
- ``label`` int64 [], ``weight`` float32 [] (teacher confidence; 1 when not given),
  ``frame_label`` int64 [T] and ``frame_weight`` float32 [T]: every row's own label (−1 where unlabeled
  or past the run's ends) and confidence, for students that also learn a label per frame,
  ``prob`` float32 [C] (teacher probabilities, rows scaled to sum to 1; only when given),
  ``meta`` dict: ``session``, ``track_id``, ``start_frame``, ``start_time`` (s), ``centre_time`` (s).

Normalisation of the dB maps (``norm``): ``standard`` subtracts a fixed mean and divides by a fixed
standard deviation per map kind (``stats``: ``rd_mean``, ``rd_std``, ``spec_mean``, ``spec_std``, in
dB; when not given they are measured on the dataset's own rows; `LabeledDataModule` measures them on
the training sessions and uses the same constants for validation and test); ``sample`` standardises
each item's map by its own mean and standard deviation; ``none`` keeps dB.

Augmentation (``augment=True``, for training): one random rotation of (dx, dy) about the vertical
per window (uniform in ±``rotate_rad``), Gaussian jitter of dx, dy, z (``jitter_m``, m) and a random
time shift of the window by up to ``time_shift`` frames inside its run (label unchanged). Its random
numbers come from torch's generator, so ``seed_everything(..., workers=True)`` makes runs repeat.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from radteach.errors import ConfigError, DataFormatError
from radteach.radar.track_frames import POINT_FEATURES, TrackFrames

INPUTS = ("points", "rd", "spec", "speed")
NORMS = ("standard", "sample", "none")
STAT_KEYS = ("rd_mean", "rd_std", "spec_mean", "spec_std")


@dataclass
class LabeledSession:
    """One session's labeled radar track frames.

    frames: `TrackFrames` with N rows. labels: int64 [N], class index per row, −1 = unlabeled.
    probs: float32 [N, C] or None, the teacher's class probabilities per row.
    weights: float32 [N] or None, the teacher's confidence per row (>= 0). session: the session's name.
    """

    frames: TrackFrames
    labels: np.ndarray
    probs: np.ndarray | None = None
    weights: np.ndarray | None = None
    session: str = ""

    def __post_init__(self) -> None:
        n = len(self.frames)
        where = f"session {self.session or '?'}"
        self.labels = np.asarray(self.labels)
        if self.labels.shape != (n,) or not np.issubdtype(self.labels.dtype, np.integer):
            raise DataFormatError(
                f"{where}: labels has shape {self.labels.shape} and dtype {self.labels.dtype}, "
                f"expected integers [{n}] (one per track frame)"
            )
        self.labels = self.labels.astype(np.int64)
        if (self.labels < -1).any():
            raise DataFormatError(f"{where}: labels has {int(self.labels.min())}, expected a class index or −1")
        if self.probs is not None:
            self.probs = np.asarray(self.probs, dtype=np.float32)
            if self.probs.ndim != 2 or len(self.probs) != n:
                raise DataFormatError(f"{where}: probs has shape {self.probs.shape}, expected [{n}, classes]")
            if not np.isfinite(self.probs).all() or (self.probs < 0).any():
                raise DataFormatError(f"{where}: probs has negative or non-finite values, expected probabilities")
            if (self.labels >= self.probs.shape[1]).any():
                raise DataFormatError(
                    f"{where}: labels reach {int(self.labels.max())}, expected < "
                    f"{self.probs.shape[1]} (the columns of probs)"
                )
        if self.weights is not None:
            self.weights = np.asarray(self.weights, dtype=np.float32)
            if self.weights.shape != (n,) or not np.isfinite(self.weights).all() or (self.weights < 0).any():
                raise DataFormatError(
                    f"{where}: weights has shape {self.weights.shape} or negative / non-finite "
                    f"values, expected finite confidences >= 0 [{n}]"
                )
        if len(self.frames.point_start) != n or len(self.frames.num_points) != n:
            raise DataFormatError(f"{where}: point_start / num_points do not have one entry per row ({n})")


def needed_inputs(input_spec: Any) -> tuple[str, ...]:
    """The `INPUTS` a student's `InputSpec` reads (``points`` for points / mask), for ``inputs=``."""
    keys = set(input_spec.shapes)
    return tuple(k for k in INPUTS if k in keys or (k == "points" and "mask" in keys))


def as_session(entry: LabeledSession | Mapping[str, Any] | Sequence[Any]) -> LabeledSession:
    """A `LabeledSession` from itself, a dict of its fields or a tuple (frames, labels, probs, weights, session)."""
    if isinstance(entry, LabeledSession):
        return entry
    if isinstance(entry, Mapping):
        return LabeledSession(**entry)
    return LabeledSession(*entry)


def track_runs(frames: TrackFrames) -> list[np.ndarray]:
    """Row indices (int64) of every run: one track's rows in consecutive frames, in frame order."""
    if len(frames) == 0:
        return []
    tid, fr = np.asarray(frames.track_id), np.asarray(frames.frame)
    order = np.lexsort((fr, tid))
    t, f = tid[order], fr[order]
    same_track = np.diff(t) == 0
    if (same_track & (np.diff(f) == 0)).any():
        raise DataFormatError("track frames: a track has two rows in one frame, expected one row per track and frame")
    breaks = np.flatnonzero(~same_track | (np.diff(f) != 1)) + 1
    return np.split(order.astype(np.int64), breaks)


def window_index(runs: Sequence[np.ndarray], window: int, stride: int) -> np.ndarray:
    """int64 [W, 3]: (run, first position in the run, run length) of every window of ``window`` rows."""
    parts = [np.empty((0, 3), dtype=np.int64)]
    for r, run in enumerate(runs):
        starts = np.arange(0, len(run) - window + 1, stride, dtype=np.int64)
        parts.append(np.stack([np.full(len(starts), r), starts, np.full(len(starts), len(run))], axis=1))
    return np.concatenate(parts).astype(np.int64)


def _check_int(name: str, value: Any, least: int) -> int:
    if isinstance(value, bool) or int(value) != value or value < least:
        raise ConfigError(f"{name}: found {value!r}, expected an integer >= {least}")
    return int(value)


class LabeledWindows(Dataset):
    """Windows of camera-labeled radar track frames (see the module docstring for windows and items).

    sessions: `LabeledSession` entries (or what `as_session` takes); window / stride: rows (frames) per
    window and between window starts; max_points: points kept per frame; inputs: which of ``points``,
    ``rd``, ``spec`` items carry; norm / stats: the dB maps' normalisation; require_majority: keep only
    windows whose centre label holds a strict majority of their rows; augment, rotate_rad, jitter_m,
    time_shift: training augmentation; seed: the point subsampling; context: extra rows each side.

    Attributes: ``index`` int64 [W, 4]: (session, run, first position in the run, run length) per window;
    ``labels`` int64 [W].
    """

    def __init__(
        self,
        sessions: Sequence[LabeledSession | Mapping[str, Any] | Sequence[Any]],
        window: int = 40,
        stride: int = 10,
        max_points: int = 32,
        inputs: Sequence[str] = INPUTS,
        norm: str = "standard",
        stats: Mapping[str, float] | None = None,
        require_majority: bool = False,
        augment: bool = False,
        rotate_rad: float = float(np.pi),
        jitter_m: float = 0.02,
        time_shift: int = 1,
        seed: int = 0,
        context: int = 0,
    ) -> None:
        self.window = _check_int("window", window, 1)
        self.context = _check_int("context", context, 0)
        self.stride = _check_int("stride", stride, 1)
        self.max_points = _check_int("max_points", max_points, 1)
        self.time_shift = _check_int("time_shift", time_shift, 0)
        self.inputs = tuple(inputs)
        bad = [k for k in self.inputs if k not in INPUTS]
        if bad or not self.inputs:
            raise ConfigError(f"inputs: found {list(self.inputs)}, expected a non-empty subset of {list(INPUTS)}")
        if norm not in NORMS:
            raise ConfigError(f"norm: found '{norm}', expected one of {', '.join(NORMS)}")
        if rotate_rad < 0 or jitter_m < 0:
            raise ConfigError(f"rotate_rad / jitter_m: found {rotate_rad} / {jitter_m}, expected values >= 0")
        self.sessions = [as_session(s) for s in sessions]
        self.norm, self.require_majority = norm, bool(require_majority)
        self.augment, self.rotate_rad, self.jitter_m = bool(augment), float(rotate_rad), float(jitter_m)
        self.seed = int(seed)
        self.runs = [track_runs(s.frames) for s in self.sessions]
        self.index, self.labels = self._build_index()
        self.stats = dict(stats) if stats is not None else (self.measure_stats() if norm == "standard" else {})
        if norm == "standard":
            missing = [k for k in STAT_KEYS if k not in self.stats]
            if missing:
                raise ConfigError(f"stats: missing {missing}, expected {list(STAT_KEYS)}")

    # ------------------------------------------------------------------ index
    def _build_index(self) -> tuple[np.ndarray, np.ndarray]:
        rows, labels = [np.empty((0, 4), dtype=np.int64)], [np.empty(0, dtype=np.int64)]
        half = self.window // 2
        for s, (sess, runs) in enumerate(zip(self.sessions, self.runs, strict=True)):
            idx = window_index(runs, self.window, self.stride)
            if not len(idx):
                continue
            win = np.stack([runs[r][p : p + self.window] for r, p, _ in idx])  # [W, T] rows
            lab = sess.labels[win]  # [W, T]
            centre = lab[:, half]
            keep = centre >= 0
            if self.require_majority:
                keep &= (lab == centre[:, None]).sum(axis=1) * 2 > self.window
            rows.append(np.column_stack([np.full(int(keep.sum()), s), idx[keep]]))
            labels.append(centre[keep])
        return np.concatenate(rows).astype(np.int64), np.concatenate(labels)

    def __len__(self) -> int:
        return len(self.index)

    @property
    def num_prob_classes(self) -> int | None:
        """Columns of the sessions' ``probs`` (None when a session has none)."""
        widths = {s.probs.shape[1] if s.probs is not None else None for s in self.sessions}
        return widths.pop() if len(widths) == 1 else None

    def rows(self, i: int, shift: int = 0) -> np.ndarray:
        """int64 [T]: the TrackFrames rows of window ``i`` (moved by ``shift`` rows, clipped to its run)."""
        s, r, p, n = self._start(i, shift)
        return self.runs[s][r][p : p + self.window]

    def _start(self, i: int, shift: int) -> tuple[int, int, int, int]:
        """(session, run, first position, run length) of window ``i`` moved by ``shift``, clipped to its run."""
        s, r, p, n = (int(v) for v in self.index[i])
        return s, r, min(max(p + shift, 0), n - self.window), n

    def context_rows(self, i: int, shift: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(rows int64 [window + 2·context], inside bool): window ``i``'s rows (moved by ``shift``) with
        ``context`` rows each side; positions past the run's ends repeat its edge row, inside False."""
        s, r, p, n = self._start(i, shift)
        pos = np.arange(p - self.context, p + self.window + self.context)
        return self.runs[s][r][np.clip(pos, 0, n - 1)], (pos >= 0) & (pos < n)

    def measure_stats(self) -> dict[str, float]:
        """Mean and standard deviation (dB) of the ``rd`` and ``spec`` values of all rows of the sessions."""
        out: dict[str, float] = {}
        for key in ("rd", "spec"):
            total, total2, count = 0.0, 0.0, 0
            for sess in self.sessions:
                a = getattr(sess.frames, key).astype(np.float64)
                a = a[np.isfinite(a)]
                total, total2, count = total + a.sum(), total2 + (a * a).sum(), count + a.size
            mean = total / max(count, 1)
            out[f"{key}_mean"] = float(mean)
            out[f"{key}_std"] = float(np.sqrt(max(total2 / max(count, 1) - mean * mean, 0.0)))
        return out

    # ------------------------------------------------------------------ items
    def _normalise(self, a: np.ndarray, key: str) -> np.ndarray:
        if self.norm == "standard":
            return (a - self.stats[f"{key}_mean"]) / max(self.stats[f"{key}_std"], 1e-6)
        if self.norm == "sample":
            return (a - a.mean()) / max(float(a.std()), 1e-6)
        return a

    def _points(
        self, s: int, rows: np.ndarray, inside: np.ndarray, rng: np.random.Generator | None
    ) -> tuple[np.ndarray, np.ndarray]:
        frames = self.sessions[s].frames
        counts = np.minimum(frames.num_points[rows], self.max_points) * inside
        p = max(1, int(counts.max()) if len(counts) else 1)
        out = np.zeros((len(rows), p, len(POINT_FEATURES)), dtype=np.float32)
        mask = np.zeros((len(rows), p), dtype=bool)
        for t, row in enumerate(rows):
            if not inside[t]:
                continue  # past the run's end: an empty frame
            pts = frames.points_of(int(row))
            if len(pts) > self.max_points:
                keep = np.random.default_rng([self.seed, s, int(row)]).choice(len(pts), self.max_points, replace=False)
                pts = pts[np.sort(keep)]
            out[t, : len(pts)] = pts
            mask[t, : len(pts)] = True
        if rng is not None:
            theta = rng.uniform(-self.rotate_rad, self.rotate_rad)
            c, sn = np.cos(theta), np.sin(theta)
            dx, dy = out[..., 0].copy(), out[..., 1].copy()
            out[..., 0], out[..., 1] = c * dx - sn * dy, sn * dx + c * dy
            out[..., :3] += rng.normal(0.0, self.jitter_m, size=out[..., :3].shape).astype(np.float32)
            out *= mask[..., None]
        return out, mask

    def __getitem__(self, i: int) -> dict[str, Any]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"window {i} of {len(self)}")
        i = i % len(self)
        s = int(self.index[i, 0])
        sess = self.sessions[s]
        rng = None
        shift = 0
        if self.augment:
            rng = np.random.default_rng(int(torch.randint(0, 2**62, ()).item()))
            shift = int(rng.integers(-self.time_shift, self.time_shift + 1)) if self.time_shift else 0
        rows, inside = self.context_rows(i, shift)
        centre = self.rows(i)[self.window // 2]  # the label's row, before any time shift
        item: dict[str, Any] = {}
        if "points" in self.inputs:
            p, m = self._points(s, rows, inside, rng)
            item["points"], item["mask"] = torch.from_numpy(p), torch.from_numpy(m)
        if "rd" in self.inputs:
            rd = self._normalise(sess.frames.rd[rows].astype(np.float32), "rd")
            item["rd"] = torch.from_numpy(np.ascontiguousarray(rd, dtype=np.float32))
        if "spec" in self.inputs:
            spec = sess.frames.spec[rows].astype(np.float32)
            spec = self._normalise(spec.reshape(-1, spec.shape[-1]), "spec")
            item["spec"] = torch.from_numpy(np.ascontiguousarray(spec, dtype=np.float32))
        if "speed" in self.inputs:
            speed = np.hypot(sess.frames.vx[rows], sess.frames.vy[rows]).astype(np.float32)
            item["speed"] = torch.from_numpy(speed)
        item["label"] = torch.tensor(int(sess.labels[centre]), dtype=torch.int64)
        item["frame_label"] = torch.from_numpy(np.where(inside, sess.labels[rows], -1).astype(np.int64))
        weight = float(sess.weights[centre]) if sess.weights is not None else 1.0
        frame_weight = sess.weights[rows] if sess.weights is not None else np.ones(len(rows))
        item["frame_weight"] = torch.from_numpy(np.asarray(frame_weight, dtype=np.float32))
        item["weight"] = torch.tensor(weight, dtype=torch.float32)
        if sess.probs is not None:
            prob = sess.probs[centre].astype(np.float32)
            total = float(prob.sum())
            if total <= 0:  # no probability mass: fall back to the hard label
                prob = np.eye(len(prob), dtype=np.float32)[int(sess.labels[centre])]
            else:
                prob = prob / total
            item["prob"] = torch.from_numpy(prob)
        first = int(self.rows(i, shift)[0])
        item["meta"] = {
            "session": sess.session,
            "track_id": int(sess.frames.track_id[first]),
            "start_frame": int(sess.frames.frame[first]),
            "start_time": float(sess.frames.t[first]),
            "centre_time": float(sess.frames.t[centre]),
        }
        return item


def collate_labeled(items: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Batch window items: ``points`` / ``mask`` padded to the batch's largest P (zeros, mask False),
    the other tensors stacked ([B, ...]), ``meta`` a list of dicts."""
    if not items:
        raise ValueError("collate_labeled: no items")
    batch: dict[str, Any] = {}
    if "points" in items[0]:
        t, f = items[0]["points"].shape[0], items[0]["points"].shape[2]
        p = max(it["points"].shape[1] for it in items)
        points = torch.zeros(len(items), t, p, f, dtype=torch.float32)
        mask = torch.zeros(len(items), t, p, dtype=torch.bool)
        for b, it in enumerate(items):
            n = it["points"].shape[1]
            points[b, :, :n] = it["points"]
            mask[b, :, :n] = it["mask"]
        batch["points"], batch["mask"] = points, mask
    for key in items[0]:
        if key not in ("points", "mask", "meta"):
            batch[key] = torch.stack([it[key] for it in items])
    batch["meta"] = [it["meta"] for it in items]
    return batch


class LabeledDataModule(L.LightningDataModule):
    """Train / validation / test `LabeledWindows` from lists of sessions (the caller splits BY SESSION;
    a session name on two sides is refused).

    class_names: the ordered activity classes (labels index them); window, stride, max_points, inputs,
    norm, require_majority, seed, context: as `LabeledWindows`; stats: the ``standard`` normalisation's
    constants (None: measured on the training sessions, then used for all three splits); augment:
    augment the training windows (``rotate_rad``, ``jitter_m``, ``time_shift``); batch_size,
    num_workers: the loaders'. The training loader drops its last partial batch when there is more
    than one batch (BatchNorm needs more than one sample).

    Used by the train task like `RadharDataModule`: ``num_classes``, ``num_features``, ``class_names``,
    ``test_root`` (the test sessions' names, None without a test split) and the three loaders.
    """

    num_features = len(POINT_FEATURES)

    def __init__(
        self,
        train: Sequence[Any],
        val: Sequence[Any],
        test: Sequence[Any] | None = None,
        class_names: Sequence[str] = (),
        window: int = 40,
        stride: int = 10,
        max_points: int = 32,
        inputs: Sequence[str] = INPUTS,
        norm: str = "standard",
        stats: Mapping[str, float] | None = None,
        require_majority: bool = False,
        augment: bool = True,
        rotate_rad: float = float(np.pi),
        jitter_m: float = 0.02,
        time_shift: int = 1,
        batch_size: int = 64,
        num_workers: int = 0,
        seed: int = 0,
        context: int = 0,
    ) -> None:
        super().__init__()
        if not class_names:
            raise ConfigError("data.class_names is empty, expected the ordered activity classes")
        self._class_names = list(class_names)
        self.train_sessions = [as_session(s) for s in train]
        self.val_sessions = [as_session(s) for s in val]
        self.test_sessions = [as_session(s) for s in test] if test else []
        if not self.train_sessions:
            raise ConfigError("data.train has no sessions, expected at least one")
        seen: dict[str, str] = {}
        for split, sessions in (
            ("train", self.train_sessions),
            ("val", self.val_sessions),
            ("test", self.test_sessions),
        ):
            for sess in sessions:
                if sess.session and seen.setdefault(sess.session, split) != split:
                    raise ConfigError(
                        f"session {sess.session} is in both {seen[sess.session]} and {split}, "
                        "expected splits by session"
                    )
        for sess in self.train_sessions + self.val_sessions + self.test_sessions:
            top = int(sess.labels.max()) if len(sess.labels) else -1
            if top >= len(self._class_names):
                raise DataFormatError(
                    f"session {sess.session}: label {top}, expected < {len(self._class_names)} "
                    f"classes ({', '.join(self._class_names)})"
                )
            if sess.probs is not None and sess.probs.shape[1] != len(self._class_names):
                raise DataFormatError(
                    f"session {sess.session}: probs has {sess.probs.shape[1]} columns, expected "
                    f"{len(self._class_names)} (the classes)"
                )
        self.options = dict(
            window=window,
            stride=stride,
            max_points=max_points,
            inputs=tuple(inputs),
            norm=norm,
            require_majority=require_majority,
            seed=seed,
            context=context,
        )
        self.augment_options = dict(augment=augment, rotate_rad=rotate_rad, jitter_m=jitter_m, time_shift=time_shift)
        self.stats = dict(stats) if stats is not None else None
        self.batch_size, self.num_workers, self.seed = int(batch_size), int(num_workers), int(seed)
        self.train_set: LabeledWindows | None = None
        self.val_set: LabeledWindows | None = None
        self.test_set: LabeledWindows | None = None

    @property
    def class_names(self) -> list[str]:
        return list(self._class_names)

    @property
    def num_classes(self) -> int:
        return len(self._class_names)

    @property
    def test_root(self) -> list[str] | None:
        """The test sessions' names (None without a test split): the train task's "is there a test set"."""
        return [s.session for s in self.test_sessions] or None

    def _dataset(self, sessions: list[LabeledSession], train: bool) -> LabeledWindows:
        aug = self.augment_options if train else {"augment": False}
        return LabeledWindows(sessions, stats=self.stats, **self.options, **aug)

    def setup(self, stage: str | None = None) -> None:
        if self.train_set is None:  # always first: it fixes the normalisation constants
            self.train_set = self._dataset(self.train_sessions, train=True)
            if not len(self.train_set):
                raise ConfigError(
                    f"the training sessions give no labeled windows of {self.options['window']} "
                    "frames, expected at least one (shorter data.window, more data)"
                )
            self.stats = self.train_set.stats if self.stats is None else self.stats
        if stage in (None, "fit", "validate") and self.val_set is None:
            self.val_set = self._dataset(self.val_sessions, train=False)
            if self.val_sessions and not len(self.val_set):
                names = ", ".join(s.session for s in self.val_sessions)
                raise ConfigError(
                    f"the validation sessions ({names}) give no labeled windows of {self.options['window']} "
                    "frames, expected at least one (did the teacher label anything there? more sessions)"
                )
        if stage in (None, "test", "predict") and self.test_set is None and self.test_sessions:
            self.test_set = self._dataset(self.test_sessions, train=False)

    def check_inputs(self, input_spec: Any) -> None:
        """Raise `ConfigError` when a student's `InputSpec` needs a key these items lack or a fixed size
        that differs from theirs."""
        self.setup("fit")
        assert self.train_set is not None
        item = collate_labeled([self.train_set[0]])
        for key, shape in input_spec.shapes.items():
            if key not in item:
                raise ConfigError(
                    f"the student needs batch['{key}'], expected one of {sorted(item)} "
                    f"(data.inputs={list(self.options['inputs'])})"
                )
            have = tuple(item[key].shape[1:])
            if len(have) != len(shape) or any(s not in (-1, h) for s, h in zip(shape, have, strict=True)):
                raise ConfigError(f"the student needs batch['{key}'] of shape {shape}, the data gives {have}")

    def _loader(self, dataset: LabeledWindows | None, train: bool) -> DataLoader:
        if dataset is None:
            raise RuntimeError("LabeledDataModule: call setup() first")
        generator = torch.Generator().manual_seed(self.seed) if train else None
        return DataLoader(
            dataset,
            batch_size=self.batch_size,
            shuffle=train,
            generator=generator,
            drop_last=train and len(dataset) > self.batch_size,
            num_workers=self.num_workers,
            collate_fn=collate_labeled,
            persistent_workers=self.num_workers > 0,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, train=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.val_set, train=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.test_set, train=False)
