"""Camera ↔ radar track association by Pearson correlation of displacements (seed paper, Eqs. 7–9).

Everything runs on the camera's frame-time grid (`radteach.label.align.camera_grid`), with every radar
track aligned to it (`radteach.label.align.align_radar`). A **window** is ``n`` consecutive grid frames
(``settings.window``), starting at every frame; window ``s`` covers frames ``s … s + n − 1``. Windows
spanning a step longer than ``max_gap_s`` (camera frames missing) are skipped.

1. **Displacements** (Eqs. 7, 8): for a track present on all ``n`` frames of a window, the ``n − 1``
   steps ``p_{i+1} − p_i`` per ground axis (`displacements`).
2. **Correlation** (Eq. 9, combined over x and y): `displacement_correlation` is Pearson's r of the two
   displacement vectors after centring each axis on its own mean and stacking the axes,

       r = Σ_a Σ_i (c_ai − c̄_a)(q_ai − q̄_a) / sqrt(Σ_a Σ_i (c_ai − c̄_a)² · Σ_a Σ_i (q_ai − q̄_a)²),

   i.e. the trace of the cross-covariance over the square root of the traces of the two covariances.
   Why this combination: it is bounded by ±1 (Cauchy–Schwarz); it is unchanged by any rotation of the
   world's ground axes (so the answer does not depend on how the room's x and y were chosen); it weighs
   each axis by how much the person moves along it (an axis along which neither moves adds almost
   nothing, where a plain mean of per-axis r would add a pure-noise r at full weight); and for motion
   along one axis it is exactly Eq. 9 on that axis. It needs only the total displacement variance of
   each track to be non-zero (``MIN_STEP_STD_M``, step 3).
3. **Still tracks**: the motion of a track in a window (`window_motion`) is the speed implied by the
   spread of its n positions, ``sqrt(12 · Σ_a var_a(p) / (n² − 1)) / Δ`` with Δ = D / (n − 1) the mean
   frame step over the window's duration D (m/s): exact for walking straight at constant speed on
   evenly spaced frames, about ``√12 · σ / D`` for someone standing with position noise σ. (The
   spread of the displacement steps, the denominator of r, is no measure of motion on real tracks:
   differencing doubles the noise variance, so a standing person's jitter looks like brisk walking,
   while a steady walker's steps hardly vary.) A pair is *moving* when both tracks move at least
   ``min_motion_mps`` and both displacement vectors have a spread of at least ``MIN_STEP_STD_M``
   (else r is undefined: never divided by ~0). If not, with ``still="gate"`` the pair may still be
   associated by position (mean ground distance over the window within ``max_distance_m``); with
   ``still="gate_both"`` not when one track clearly moves and the other does not (`MISMATCH_FACTOR`:
   a walker's radar track never takes a standing person's camera track because they are close); with
   ``still="unlabeled"`` it is not a candidate.
4. **Assignment** per window (`assign_windows`):
   * ``assign="hungarian"`` (default): global one-to-one `scipy.optimize.linear_sum_assignment` over
     the candidates of the window. A correlated pair is a candidate when its score (r, or |r| with
     ``abs_r``) is at least ``min_abs_r`` and, with ``use_distance``, its mean ground distance is
     within ``max_distance_m``; it costs ``(1 − score) + distance_weight · d / max_distance_m`` (the
     distance term only with ``use_distance``). A gated pair (still) costs ``1 + d / max_distance_m``,
     so correlation evidence beats mere proximity. Both tracks are in world coordinates after
     calibration, so the same person moves the same way in both and the default score is the signed
     r: a pair moving in opposite ways (a mirror ghost, say) never matches.
   * ``assign="paper"``: the seed paper's rule: every radar track takes the camera track of maximal
     |r| (at least ``min_abs_r``), without distance and not one-to-one; a radar track without a
     correlated candidate may fall back to the nearest gated one (``still="gate"``).
   Objects seen by one sensor only have no candidate and stay unassigned (dropped).
5. **Per-frame decision** (`decide_frames`): a radar track's partner at a grid frame comes from the
   windows around it. With ``smooth_windows`` the windows vote (the camera track chosen by most of
   them; ties → the larger summed quality): offline the ``n`` windows containing the frame, streaming
   the ``n`` windows ending at or before it. Without, one window decides: offline the one centred on
   the frame (else the nearest-centred one containing the frame that assigned the track), streaming
   the one ending at the frame. Decisions can change along a track: a radar track may change partner
   when tracks fragment or cross. With ``assign="hungarian"`` the decisions stay one-to-one per frame:
   where the votes of two radar tracks pick the same camera track, only the stronger
   (``agreement · quality``) is kept.

6. **Extension** (`extend_decisions`, ``extend_s`` > 0): a pair decided at some frames of a radar track
   also holds at the track's undecided frames up to ``extend_s`` away from its nearest decision (streaming:
   only after it), where the camera track is present within ``max_distance_m`` of the radar track and no
   other radar track holds that camera track. Correlation windows need ``n`` frames of both tracks and a
   clear motion, so they leave gaps at track ends and in short weak stretches; the pair, once found, is
   still the same two people there.

`estimate_offset` finds a residual camera-minus-radar clock offset by maximising the mean correlation
score of the assignment over a grid of trial offsets, with a parabolic refinement of the peak.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.optimize import linear_sum_assignment

from radteach.camera.types import CameraTracks
from radteach.errors import RadteachWarning
from radteach.label.align import CameraGrid, RadarTracks, align_radar, camera_grid

if TYPE_CHECKING:
    from radteach.label.labeler import LabelSettings

# Cost of a non-candidate entry of the assignment matrix: far above any real cost, finite so that
# linear_sum_assignment always finds a matching; such matches are dropped.
_NOT_A_CANDIDATE = 1e9
# Smallest spread of a displacement vector (m per step) for which r is computed; far above rounding
# errors of positions of tens of metres, far below any real motion or sensor noise.
MIN_STEP_STD_M = 1e-6
# A pair is a mismatch (``still="gate_both"``) when one track moves at least this many times ``min_motion_mps``
# and the other less than it: the margin keeps a standing person whose radar track jitters (about
# sqrt(12)·σ / D, 0.35 m/s for σ = 0.1 m over 1 s) gateable with their still camera track.
MISMATCH_FACTOR = 2.0


def displacements(positions: np.ndarray) -> np.ndarray:
    """Eqs. 7 and 8: the steps between consecutive positions, ``[..., n, 2] → [..., n − 1, 2]`` (m).

    The paper lists them newest first (``cp_n − cp_{n−1}, …``); the order does not change r.
    """
    return np.diff(np.asarray(positions, dtype=np.float64), axis=-2)


@dataclass
class Correlation:
    """Result of `displacement_correlation`, arrays of the broadcast leading shape ``[...]``.

    r: float64, combined Pearson r in [−1, 1]; 0 where undefined (never NaN).
    defined: bool, both displacement vectors had a spread of at least ``min_std_m``.
    camera_std_m, radar_std_m: float64, spread of each displacement vector, ``sqrt(Σ_a var_a)`` (m per step).
    """

    r: np.ndarray
    defined: np.ndarray
    camera_std_m: np.ndarray
    radar_std_m: np.ndarray


def displacement_correlation(camera_disp: np.ndarray, radar_disp: np.ndarray, min_std_m: float) -> Correlation:
    """Eq. 9 combined over the ground axes (module docstring, step 2).

    camera_disp, radar_disp: float64 [..., n − 1, 2] displacement vectors (m).
    min_std_m: r is defined only where both spreads are at least this (> 0, m per step).
    """
    if not min_std_m > 0:
        raise ValueError(f"min_std_m must be > 0, got {min_std_m}")
    c = np.asarray(camera_disp, dtype=np.float64)
    q = np.asarray(radar_disp, dtype=np.float64)
    c = c - c.mean(axis=-2, keepdims=True)
    q = q - q.mean(axis=-2, keepdims=True)
    m = c.shape[-2]
    cov = np.sum(c * q, axis=(-2, -1))
    var_c = np.sum(c * c, axis=(-2, -1))
    var_q = np.sum(q * q, axis=(-2, -1))
    std_c, std_q = np.sqrt(var_c / m), np.sqrt(var_q / m)
    defined = (std_c >= min_std_m) & (std_q >= min_std_m)
    denom = np.sqrt(np.where(defined, var_c * var_q, 1.0))
    r = np.where(defined, np.clip(cov / denom, -1.0, 1.0), 0.0)
    return Correlation(r, defined, std_c, std_q)


def window_motion(positions: np.ndarray, duration_s: float | np.ndarray) -> np.ndarray:
    """Speed implied by the spread of positions ``[..., n, 2]`` over ``duration_s`` (m/s; module step 3)."""
    p = np.asarray(positions, dtype=np.float64)
    n = p.shape[-2]
    var = np.sum(np.var(p, axis=-2), axis=-1)
    step = np.asarray(duration_s, dtype=np.float64) / (n - 1)
    return np.sqrt(12.0 * var / (n * n - 1.0)) / step


@dataclass
class PairWindows:
    """Every (window, camera track, radar track) with both tracks present on all frames of the window.

    times: float64 [K], the grid (s); window: n; camera_ids int64 [L]; radar_ids int64 [M].
    start: int64 [P], first grid frame of the window.
    camera, radar: int64 [P], indices into ``camera_ids`` / ``radar_ids``.
    r: float64 [P], combined Pearson r (0 where not ``moving``).
    moving: bool [P], both tracks moved at least ``min_motion_mps`` and r is defined.
    distance_m: float64 [P], mean ground distance between the two over the window (m).
    one_moving: bool [P], one track moved at least ``MISMATCH_FACTOR · min_motion_mps`` while the other
        moved less than ``min_motion_mps`` (with ``still="gate_both"`` such a pair is no candidate: one
        person cannot walk for one sensor and stand for the other).
    """

    times: np.ndarray
    window: int
    camera_ids: np.ndarray
    radar_ids: np.ndarray
    start: np.ndarray
    camera: np.ndarray
    radar: np.ndarray
    r: np.ndarray
    moving: np.ndarray
    distance_m: np.ndarray
    one_moving: np.ndarray

    def __len__(self) -> int:
        return len(self.start)


def _valid_windows(valid: np.ndarray, step_ok: np.ndarray, n: int) -> np.ndarray:
    """bool [..., K − n + 1]: all n frames valid and all n − 1 steps short enough."""
    frames = sliding_window_view(valid, n, axis=-1).all(axis=-1)
    steps = sliding_window_view(step_ok, n - 1, axis=-1).all(axis=-1) if n > 1 else True
    return frames & steps


def _window_sums(x: np.ndarray, length: int) -> np.ndarray:
    """Sums over every run of ``length`` entries along axis 1: ``[T, K, ...] → [T, K − length + 1, ...]``."""
    cs = np.cumsum(x, axis=1)
    cs = np.concatenate([np.zeros_like(cs[:, :1]), cs], axis=1)
    return cs[:, length:] - cs[:, :-length]


@dataclass
class _TrackWindows:
    """Per track and window: the centred positions and displacements and their window statistics."""

    raw: np.ndarray  # [T, K, 2] positions, NaN → 0 (m)
    disp: np.ndarray  # [T, K − 1, 2] displacements of the track-centred positions (m)
    disp_sum: np.ndarray  # [T, W, 2] window sums of disp
    disp_var: np.ndarray  # [T, W] Σ_a Σ_i (d_ai − d̄_a)² (m²)
    motion: np.ndarray  # [T, W] `window_motion` (m/s)


def _track_windows(pos: np.ndarray, n: int, duration: np.ndarray) -> _TrackWindows:
    """Window statistics of tracks ``pos [T, K, 2]`` (NaN where absent) by running sums.

    Positions are centred on each track's mean first, so the running sums stay small and exact to far
    below any threshold; windows that include an absent frame are garbage and must be masked out.
    """
    m = n - 1
    present = np.isfinite(pos)
    count = np.maximum(present.sum(axis=1, keepdims=True), 1)
    centre = np.where(present, pos, 0.0).sum(axis=1, keepdims=True) / count  # 0 for a track never present
    p = np.nan_to_num(pos - centre)
    d = np.diff(p, axis=1)
    disp_sum = _window_sums(d, m)
    disp_var = np.maximum(np.sum(_window_sums(d * d, m) - disp_sum**2 / m, axis=-1), 0.0)
    pos_sum = _window_sums(p, n)
    pos_var = np.maximum(np.sum(_window_sums(p * p, n) / n - (pos_sum / n) ** 2, axis=-1), 0.0)
    motion = np.sqrt(12.0 * pos_var / (n * n - 1.0)) / (duration / m)
    return _TrackWindows(np.nan_to_num(pos), d, disp_sum, disp_var, motion)


def pair_windows(
    grid: CameraGrid, radar_ids: np.ndarray, radar_pos: np.ndarray, settings: LabelSettings
) -> PairWindows:
    """Correlation and distance of every camera/radar pair over every window where both are present.

    grid: camera tracks on the grid; radar_ids int64 [M], radar_pos float64 [M, K, 2] aligned to ``grid.times``.
    The sums run over whole tracks (O(K) per pair, not O(K · n)); the result equals
    `displacement_correlation`, `window_motion` and the mean distance applied to each window.
    """
    n = settings.window
    times = grid.times
    K = times.size
    empty = np.zeros(0, np.int64)
    out = PairWindows(times, n, grid.track_ids, np.asarray(radar_ids), empty, empty, empty,
                      np.zeros(0), np.zeros(0, bool), np.zeros(0), np.zeros(0, bool))  # fmt: skip
    if K < n or grid.track_ids.size == 0 or len(radar_ids) == 0:
        return out
    m = n - 1
    step_ok = np.diff(times) <= settings.max_gap_s
    cam_win = _valid_windows(np.isfinite(grid.positions).all(axis=-1), step_ok, n)  # [L, W]
    rad_win = _valid_windows(np.isfinite(radar_pos).all(axis=-1), step_ok, n)  # [M, W]
    both = cam_win.astype(np.int64) @ rad_win.T.astype(np.int64)  # [L, M], windows in common
    duration = times[n - 1 :] - times[: K - n + 1]  # [W]
    cam = _track_windows(grid.positions, n, duration)
    rad = _track_windows(radar_pos, n, duration)
    min_var = m * MIN_STEP_STD_M**2
    keys = ("start", "camera", "radar", "r", "moving", "distance_m", "one_moving")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    for li, mi in zip(*np.nonzero(both), strict=True):
        starts = np.flatnonzero(cam_win[li] & rad_win[mi])
        lo, hi = starts[0], starts[-1] + n  # frames touched
        idx = starts - lo
        prod = np.sum(cam.disp[li, lo : hi - 1] * rad.disp[mi, lo : hi - 1], axis=-1)
        cross = (
            _window_sums(prod[None], m)[0, idx] - np.sum(cam.disp_sum[li, starts] * rad.disp_sum[mi, starts], -1) / m
        )
        var_c, var_r = cam.disp_var[li, starts], rad.disp_var[mi, starts]
        defined = (var_c >= min_var) & (var_r >= min_var)
        cam_speed, rad_speed = cam.motion[li, starts], rad.motion[mi, starts]
        cam_moves, rad_moves = cam_speed >= settings.min_motion_mps, rad_speed >= settings.min_motion_mps
        moving = defined & cam_moves & rad_moves
        r = np.where(moving, np.clip(cross / np.sqrt(np.where(moving, var_c * var_r, 1.0)), -1.0, 1.0), 0.0)
        gap = np.linalg.norm(cam.raw[li, lo:hi] - rad.raw[mi, lo:hi], axis=-1)
        dist = _window_sums(gap[None], n)[0, idx] / n
        cols["start"].append(starts)
        cols["camera"].append(np.full(starts.size, li, np.int64))
        cols["radar"].append(np.full(starts.size, mi, np.int64))
        cols["r"].append(r)
        cols["moving"].append(moving)
        cols["distance_m"].append(dist)
        clear = MISMATCH_FACTOR * settings.min_motion_mps
        cols["one_moving"].append(((cam_speed >= clear) & ~rad_moves) | ((rad_speed >= clear) & ~cam_moves))
    if cols["start"]:
        for key, parts in cols.items():
            setattr(out, key, np.concatenate(parts))
    return out


@dataclass
class WindowAssignments:
    """The pairs chosen in each window: a subset of the rows of a `PairWindows`.

    start, camera, radar, r, moving, distance_m: as in `PairWindows`, [A].
    quality: float64 [A] in [0, 1]: the correlation score (r, or |r|) for correlated pairs,
        ``1 − d / max_distance_m`` for gated ones.
    """

    start: np.ndarray
    camera: np.ndarray
    radar: np.ndarray
    r: np.ndarray
    moving: np.ndarray
    distance_m: np.ndarray
    quality: np.ndarray

    def __len__(self) -> int:
        return len(self.start)


def _score(pairs: PairWindows, settings: LabelSettings) -> np.ndarray:
    return np.abs(pairs.r) if (settings.abs_r or settings.assign == "paper") else pairs.r


def assign_windows(pairs: PairWindows, settings: LabelSettings, threshold: bool = True) -> WindowAssignments:
    """Choose the pairs of every window by ``settings.assign`` (module docstring, step 4).

    threshold: False drops the ``min_abs_r`` test and the still fallback (only correlated pairs, any r):
        `estimate_offset` uses it so that every trial offset is scored on the same pairs.
    """
    score = _score(pairs, settings)
    d, dmax = pairs.distance_m, settings.max_distance_m
    moving = pairs.moving.copy()
    corr_ok = moving & ((score >= settings.min_abs_r) if threshold else True)
    if settings.assign == "hungarian" and settings.use_distance:
        corr_ok &= d <= dmax
    gate_ok = ~moving & (d <= dmax) & (settings.still != "unlabeled") & threshold
    if settings.still == "gate_both":
        gate_ok &= ~pairs.one_moving
    cand = np.flatnonzero(corr_ok | gate_ok)
    is_corr = corr_ok[cand]
    quality = np.where(is_corr, np.clip(score[cand], 0.0, 1.0), np.clip(1.0 - d[cand] / dmax, 0.0, 1.0))
    if settings.assign == "paper":
        chosen = _assign_paper(pairs, cand, is_corr, score[cand], d[cand])
    else:
        cost = np.where(is_corr, 1.0 - score[cand], 1.0 + d[cand] / dmax)
        if settings.use_distance:
            cost = cost + np.where(is_corr, settings.distance_weight * d[cand] / dmax, 0.0)
        chosen = _assign_hungarian(pairs, cand, cost)
    rows = cand[chosen]
    return WindowAssignments(
        pairs.start[rows], pairs.camera[rows], pairs.radar[rows], pairs.r[rows], pairs.moving[rows],
        pairs.distance_m[rows], quality[chosen],
    )  # fmt: skip


def _assign_paper(
    pairs: PairWindows, cand: np.ndarray, is_corr: np.ndarray, score: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """Per (window, radar track): the correlated candidate of maximal |r|, else the nearest gated one."""
    if cand.size == 0:
        return np.zeros(0, np.int64)
    start, radar = pairs.start[cand], pairs.radar[cand]
    # Rank: correlated before gated, then larger score, then smaller distance.
    key = np.where(is_corr, -score, 10.0 + d)
    order = np.lexsort((key, radar, start))
    s, m = start[order], radar[order]
    first = np.ones(order.size, bool)
    first[1:] = (s[1:] != s[:-1]) | (m[1:] != m[:-1])
    return np.sort(order[first])


def _local_index(group: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Rank of each ``value`` among the distinct values of its ``group``: 0, 1, ... (int64, same shape)."""
    order = np.lexsort((value, group))
    g, v = group[order], value[order]
    new_group = np.r_[True, g[1:] != g[:-1]]
    new_value = new_group | np.r_[True, v[1:] != v[:-1]]
    count = np.cumsum(new_value) - 1
    first = count[np.flatnonzero(new_group)]
    out = np.empty(group.size, np.int64)
    out[order] = count - np.repeat(first, np.diff(np.r_[np.flatnonzero(new_group), group.size]))
    return out


def _assign_hungarian(pairs: PairWindows, cand: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Per window, the one-to-one matching of minimal total cost among the candidates (indices into cand)."""
    if cand.size == 0:
        return np.zeros(0, np.int64)
    start, cam, rad = pairs.start[cand], pairs.camera[cand], pairs.radar[cand]
    # Windows where some camera or radar track has two candidates need a real assignment.
    dup = np.zeros(cand.size, bool)
    for a in (cam, rad):
        key = start * (a.max() + 1) + a
        _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
        dup |= counts[inv] > 1
    conflicted = np.isin(start, np.unique(start[dup]))
    chosen = [np.flatnonzero(~conflicted)]
    rows = np.flatnonzero(conflicted)
    if rows.size:
        rows = rows[np.argsort(start[rows], kind="stable")]
        ci, ri = _local_index(start[rows], cam[rows]), _local_index(start[rows], rad[rows])
        bounds = np.r_[0, np.flatnonzero(np.diff(start[rows])) + 1, rows.size]
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            gc, gr = ci[a:b], ri[a:b]
            matrix = np.full((gc.max() + 1, gr.max() + 1), _NOT_A_CANDIDATE)
            index = np.full(matrix.shape, -1, np.int64)
            matrix[gc, gr] = cost[rows[a:b]]
            index[gc, gr] = rows[a:b]
            r_idx, c_idx = linear_sum_assignment(matrix)
            keep = matrix[r_idx, c_idx] < _NOT_A_CANDIDATE
            chosen.append(index[r_idx[keep], c_idx[keep]])
    return np.sort(np.concatenate(chosen))


@dataclass
class FrameDecisions:
    """A radar track's camera partner at a grid frame, for every (frame, radar track) that has one.

    frame: int64 [D], grid frame index; radar, camera: int64 [D], indices into the id arrays.
    r: float64 [D], mean r of the agreeing correlated windows (0 where all were gated).
    quality: float64 [D], mean quality (`WindowAssignments.quality`) of the agreeing windows, 0..1.
    agreement: float64 [D], share of the voting windows that chose this camera track, 0..1.
    gated: bool [D], no agreeing window was correlated: the partner comes from position gating only.
    distance_m: float64 [D], mean window distance of the agreeing windows (m).
    """

    frame: np.ndarray
    radar: np.ndarray
    camera: np.ndarray
    r: np.ndarray
    quality: np.ndarray
    agreement: np.ndarray
    gated: np.ndarray
    distance_m: np.ndarray

    def __len__(self) -> int:
        return len(self.frame)


def _window_range(num_frames: int, n: int, streaming: bool) -> tuple[np.ndarray, np.ndarray]:
    """For every frame k, the inclusive range [lo, hi] of window starts that vote on it."""
    k = np.arange(num_frames)
    if streaming:  # windows ending at k − n + 1 … k
        return k - 2 * n + 2, k - n + 1
    return k - n + 1, k  # windows containing k


def decide_frames(
    assignments: WindowAssignments,
    num_frames: int,
    window: int,
    streaming: bool,
    smooth: bool,
    one_to_one: bool = False,
) -> FrameDecisions:
    """Per (grid frame, radar track) decision from the window assignments (module docstring, step 5).

    one_to_one: votes of different radar tracks may pick the same camera track at a frame; keep only
        the decision with the largest ``agreement · quality`` there (the hungarian rule's promise).
    """
    n = window
    W = num_frames - n + 1
    parts: dict[str, list[np.ndarray]] = {f: [] for f in FrameDecisions.__dataclass_fields__}
    if W <= 0 or len(assignments) == 0:
        z = np.zeros(0)
        zi = z.astype(np.int64)
        return FrameDecisions(zi, zi, zi, z, z, z, z.astype(bool), z)
    k = np.arange(num_frames)
    for m in np.unique(assignments.radar):
        rows = np.flatnonzero(assignments.radar == m)
        partner = np.full(W, -1, np.int64)
        partner[assignments.start[rows]] = assignments.camera[rows]
        per = {}
        for name in ("quality", "distance_m"):
            per[name] = np.zeros(W)
            per[name][assignments.start[rows]] = getattr(assignments, name)[rows]
        moving = np.zeros(W, bool)
        moving[assignments.start[rows]] = assignments.moving[rows]
        r = np.zeros(W)
        r[assignments.start[rows]] = assignments.r[rows]
        if smooth:
            lo, hi = _window_range(num_frames, n, streaming)
            lo, hi = np.clip(lo, 0, W), np.clip(hi, -1, W - 1) + 1  # half-open [lo, hi)
            hi = np.maximum(hi, lo)

            def window_sum(x: np.ndarray, lo: np.ndarray = lo, hi: np.ndarray = hi) -> np.ndarray:
                cs = np.concatenate([[0.0], np.cumsum(x, dtype=np.float64)])
                return cs[hi] - cs[lo]

            total = window_sum(partner >= 0)
            best = np.full(num_frames, -1, np.int64)
            best_key = np.full((num_frames, 2), -np.inf)
            stats = {}
            for p in np.unique(partner[partner >= 0]):
                ind = partner == p
                count, qsum = window_sum(ind), window_sum(np.where(ind, per["quality"], 0.0))
                better = (count > 0) & (
                    (count > best_key[:, 0]) | ((count == best_key[:, 0]) & (qsum > best_key[:, 1]))
                )
                best[better] = p
                best_key[better] = np.stack([count, qsum], axis=1)[better]
                stats[p] = (count, qsum, window_sum(np.where(ind, per["distance_m"], 0.0)),
                            window_sum(ind & moving), window_sum(np.where(ind & moving, r, 0.0)))  # fmt: skip
            has = best >= 0
            frames = k[has]
            cam = best[has]
            count = np.zeros(frames.size)
            qsum, dsum, nmov, rsum = (np.zeros(frames.size) for _ in range(4))
            for p, (c_, q_, d_, nm_, rs_) in stats.items():
                sel = cam == p
                f = frames[sel]
                count[sel], qsum[sel], dsum[sel], nmov[sel], rsum[sel] = c_[f], q_[f], d_[f], nm_[f], rs_[f]
            agreement = count / total[has]
        else:
            if streaming:
                offsets = [n - 1]
            else:
                centre = (n - 1) / 2
                offsets = sorted(range(n), key=lambda j: (abs(j - centre), -j))
            chosen = np.full(num_frames, -1, np.int64)
            for j in offsets:
                s = k - j
                ok = (chosen < 0) & (s >= 0) & (s < W)
                ok[ok] = partner[s[ok]] >= 0
                chosen[ok] = s[ok]
            has = chosen >= 0
            frames = k[has]
            s = chosen[has]
            cam = partner[s]
            count = np.ones(frames.size)
            qsum, dsum = per["quality"][s], per["distance_m"][s]
            nmov = moving[s].astype(np.float64)
            rsum = np.where(moving[s], r[s], 0.0)
            agreement = np.ones(frames.size)
        parts["frame"].append(frames)
        parts["radar"].append(np.full(frames.size, m, np.int64))
        parts["camera"].append(cam)
        parts["r"].append(np.where(nmov > 0, rsum / np.maximum(nmov, 1.0), 0.0))
        parts["quality"].append(qsum / count)
        parts["agreement"].append(agreement)
        parts["gated"].append(nmov == 0)
        parts["distance_m"].append(dsum / count)
    out = FrameDecisions(**{f: np.concatenate(v) for f, v in parts.items()})
    if one_to_one and len(out):
        strength = out.agreement * out.quality
        order = np.lexsort((-strength, out.camera, out.frame))
        first = np.r_[True, (np.diff(out.frame[order]) != 0) | (np.diff(out.camera[order]) != 0)]
        keep = np.sort(order[first])
        out = FrameDecisions(**{f: getattr(out, f)[keep] for f in FrameDecisions.__dataclass_fields__})
    return out


def extend_decisions(
    decisions: FrameDecisions,
    grid: CameraGrid,
    radar_pos: np.ndarray,
    max_frames: int,
    max_distance_m: float,
    streaming: bool,
) -> FrameDecisions:
    """``decisions`` plus each radar track's undecided frames within ``max_frames`` of a decision (step 6).

    An extended frame takes the partner, quality and agreement of the radar track's nearest decided frame
    (streaming: the newest before it), r = 0, ``gated`` true and its own distance; it needs the radar
    track and that camera track present there, at most ``max_distance_m`` apart, and the camera track
    free of other radar tracks' decisions. Where two radar tracks would extend onto the same camera track
    at a frame, the one nearer (in frames) to its decision keeps it.
    """
    fields = FrameDecisions.__dataclass_fields__
    if max_frames <= 0 or len(decisions) == 0:
        return decisions
    M, K = radar_pos.shape[:2]
    taken = np.zeros((grid.track_ids.size, K), bool)
    taken[decisions.camera, decisions.frame] = True
    src = np.full((M, K), -1, np.int64)
    src[decisions.radar, decisions.frame] = np.arange(len(decisions))
    new: dict[str, list[np.ndarray]] = {f: [] for f in fields}
    reach: list[np.ndarray] = []
    k = np.arange(K)
    for m in np.unique(decisions.radar):
        decided = np.flatnonzero(src[m] >= 0)
        # nearest decided frame before and after every frame
        i = np.searchsorted(decided, k, side="right") - 1
        before = np.where(i >= 0, decided[np.maximum(i, 0)], -(10**9))
        j = np.searchsorted(decided, k, side="left")
        after = np.where(j < decided.size, decided[np.minimum(j, decided.size - 1)], 10**9)
        use_after = (after - k < k - before) & (not streaming)
        nearest = np.where(use_after, after, before)
        gap = np.abs(nearest - k)
        cand = np.flatnonzero((src[m] < 0) & (gap <= max_frames) & np.isfinite(radar_pos[m]).all(axis=1))
        if cand.size == 0:
            continue
        d = src[m, nearest[cand]]
        cam = decisions.camera[d]
        dist = np.linalg.norm(grid.positions[cam, cand] - radar_pos[m, cand], axis=1)
        ok = np.isfinite(dist) & (dist <= max_distance_m) & ~taken[cam, cand]
        cand, d, cam, dist = cand[ok], d[ok], cam[ok], dist[ok]
        if cand.size == 0:
            continue
        new["frame"].append(cand)
        new["radar"].append(np.full(cand.size, m, np.int64))
        new["camera"].append(cam)
        new["r"].append(np.zeros(cand.size))
        new["quality"].append(decisions.quality[d])
        new["agreement"].append(decisions.agreement[d])
        new["gated"].append(np.ones(cand.size, bool))
        new["distance_m"].append(dist)
        reach.append(gap[cand])
    if not reach:
        return decisions
    added = {f: np.concatenate(v) for f, v in new.items()}
    order = np.lexsort((np.concatenate(reach), added["camera"], added["frame"]))  # one radar track per camera frame
    first = np.r_[True, (np.diff(added["frame"][order]) != 0) | (np.diff(added["camera"][order]) != 0)]
    keep = order[first]
    return FrameDecisions(**{f: np.concatenate([getattr(decisions, f), added[f][keep]]) for f in fields})


@dataclass
class OffsetEstimate:
    """Residual clock offset found by `estimate_offset`.

    offset_s: camera time minus radar time of the same event (s); the labeler subtracts it from the
        camera times. NaN-free: 0.0 when it could not be estimated (nobody moved; a warning says so).
    offsets_s: float64 [G], the trial offsets (s).
    scores: float64 [G], mean correlation score of the assignment at each trial offset (NaN where
        no window had a correlated pair).
    """

    offset_s: float
    offsets_s: np.ndarray
    scores: np.ndarray


def offset_score(radar: RadarTracks, camera: CameraTracks, offset_s: float, settings: LabelSettings) -> float:
    """Mean, over windows with correlated pairs, of the mean score of that window's assignment.

    The assignment ignores ``min_abs_r`` (``threshold=False``) so that each trial offset is scored on
    the same pairs, not only on those that happen to pass the threshold. NaN if no window qualifies.
    """
    grid = camera_grid(camera, offset_s, 0.0 if settings.streaming else settings.max_gap_s)
    ids, pos = align_radar(radar, grid.times, settings.streaming, settings.max_extrapolation_s, settings.max_gap_s)
    pairs = pair_windows(grid, ids, pos, settings)
    chosen = assign_windows(pairs, settings, threshold=False)
    if len(chosen) == 0:
        return math.nan
    score = np.abs(chosen.r) if (settings.abs_r or settings.assign == "paper") else chosen.r
    starts, inv = np.unique(chosen.start, return_inverse=True)
    per_window = np.bincount(inv, weights=score) / np.bincount(inv)
    return float(per_window.mean())


def estimate_offset(
    radar: RadarTracks,
    camera: CameraTracks,
    settings: LabelSettings,
    where: str = "session",
) -> OffsetEstimate:
    """Residual camera-minus-radar clock offset that maximises the association's mean correlation.

    Trial offsets ``−range … +range`` in steps of ``settings.offset_step_s`` (None: the camera's
    median frame period), then a least-squares parabola over the peak (`refine_peak`). A peak on the
    edge of the range is returned as is, with a RadteachWarning naming ``where``.
    """
    times = np.unique(camera.t)
    step = settings.offset_step_s
    if step is None:
        step = float(np.median(np.diff(times))) if times.size > 1 else settings.offset_range_s
    half = int(math.floor(settings.offset_range_s / step + 1e-9))
    offsets = np.arange(-half, half + 1) * step
    scores = np.array([offset_score(radar, camera, float(o), settings) for o in offsets])
    if not np.isfinite(scores).any():
        warnings.warn(
            f"{where}: cannot estimate the clock offset (no window where a camera and a radar track both move); "
            "using 0 s",
            RadteachWarning,
            stacklevel=2,
        )
        return OffsetEstimate(0.0, offsets, scores)
    i = int(np.nanargmax(scores))
    best = float(offsets[i])
    if i in (0, offsets.size - 1):
        warnings.warn(
            f"{where}: the best clock offset {best:+.3f} s is at the edge of the search range "
            f"±{settings.offset_range_s:g} s; the true offset may lie outside (label.offset_range_s)",
            RadteachWarning,
            stacklevel=2,
        )
        return OffsetEstimate(best, offsets, scores)
    return OffsetEstimate(refine_peak(offsets, scores, i), offsets, scores)


def refine_peak(x: np.ndarray, y: np.ndarray, i: int) -> float:
    """Sub-step position of the peak of ``y(x)`` at the interior index ``i``.

    A least-squares parabola through the contiguous trials around ``i`` in the upper half of the peak
    (score at least halfway from the curve's minimum to its maximum), with at least two trials on each
    side where the range allows. A wide fit averages the noise of the single trials, which a parabola
    through three points would follow; the result is kept within the fitted span.
    """
    finite = np.isfinite(y)
    level = np.nanmin(y) + 0.5 * (y[i] - np.nanmin(y))
    lo = i
    while lo > 0 and finite[lo - 1] and y[lo - 1] >= level:
        lo -= 1
    hi = i
    while hi < y.size - 1 and finite[hi + 1] and y[hi + 1] >= level:
        hi += 1
    lo, hi = max(0, min(lo, i - 2)), min(y.size - 1, max(hi, i + 2))
    keep = np.arange(lo, hi + 1)
    keep = keep[finite[keep]]
    if keep.size < 3:
        return float(x[i])
    xc = x[keep] - x[i]
    a, b, _ = np.polyfit(xc, y[keep], 2)
    if not a < 0:
        return float(x[i])
    return float(x[i] + np.clip(-b / (2.0 * a), xc.min(), xc.max()))
