"""The correlation labeler: camera tracks with activity probabilities in, labeled radar track samples out.

``Labeler(settings).run(radar_tracks, camera_tracks, where)``:

1. checks both inputs (DataFormatError naming ``where``): empty tracks, non-finite values, per-track
   timestamps not strictly increasing, and clocks that do not overlap are errors;
2. optionally estimates a residual camera-minus-radar clock offset (`associate.estimate_offset`) and
   removes it from the camera times;
3. aligns every radar track to the camera frame times (`align`), correlates and assigns camera and
   radar tracks per sliding window and decides a partner per frame (`associate`);
4. labels every radar sample (radar frame × track) whose track has a partner at the nearest camera
   frame (streaming: the newest camera frame at or before it) and that lies inside the partner's
   camera coverage: the class probabilities are the partner's, linearly interpolated in time
   (streaming: its newest row at or before the sample), optionally averaged along the track over
   ``label_smoothing_s``;
5. returns a `LabeledSet` (rows in the radar table's order) with the association table.

An empty result (nobody associated, or a session shorter than one window) is a valid `LabeledSet`
with no rows; empty *input* tracks are an error, since a session whose teacher or radar saw nobody
cannot be labeled and usually means a wrong path or a failed stage.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from radteach.camera.types import CameraTracks
from radteach.errors import ConfigError, DataFormatError
from radteach.label.align import RadarTracks, align_radar, camera_grid, interpolate_rows
from radteach.label.associate import (
    FrameDecisions,
    OffsetEstimate,
    WindowAssignments,
    assign_windows,
    decide_frames,
    estimate_offset,
    extend_decisions,
    pair_windows,
)
from radteach.validation import is_int, is_real

ASSIGN_MODES = ("hungarian", "paper")
STILL_MODES = ("gate", "gate_both", "unlabeled")


@dataclass
class LabelSettings:
    """Labeler settings (config group ``label``; conf/label/default.yaml). Units SI.

    window: n, camera frames per sliding correlation window (>= 3; n − 1 displacements).
    assign: "hungarian" (global one-to-one per window, default) or "paper" (max |r| per radar track).
    min_abs_r: smallest correlation score that associates a moving pair, 0..1.
    abs_r: hungarian scores |r| (as the paper) instead of the signed r; "paper" always uses |r|.
    use_distance: hungarian adds the ground distance to the cost and gates pairs on max_distance_m.
    max_distance_m: largest mean ground distance of a pair over a window (m, > 0); also the gate of
        still pairs.
    distance_weight: weight of ``distance / max_distance_m`` in the hungarian cost (>= 0).
    still: "gate" (a pair where either barely moves is associated by position), "gate_both" (the same,
        except a pair where one track clearly moves and the other does not) or "unlabeled".
    min_motion_mps: a track moves in a window if the speed implied by the spread of its positions
        (`associate.window_motion`) is at least this (m/s, > 0); a pair where either does not is
        handled by ``still``.
    smooth_windows: the windows around a frame vote on its partner (else one window decides).
    streaming: causal mode: alignment and decisions never look ahead.
    max_extrapolation_s: furthest a radar position is extrapolated past a sample (s, >= 0).
    max_gap_s: longest step that is interpolated across, in radar tracks, camera tracks and the
        camera's frame times (s, > 0).
    estimate_offset: estimate a residual camera-minus-radar clock offset and remove it.
    offset_range_s: search the offset in ±this (s, > 0).
    offset_step_s: trial offset step (s, > 0); None: the camera's median frame period.
    extend_s: an established pair also labels the radar track's undecided frames up to this far from its
        nearest decision, where the two tracks stay within ``max_distance_m`` (`associate.extend_decisions`;
        s, >= 0; 0 = off).
    label_smoothing_s: average the class probabilities along a radar track over this time window
        (centred; trailing when streaming), within runs of the same partner (s, >= 0; 0 = off).
    """

    window: int = 15
    assign: str = "hungarian"
    min_abs_r: float = 0.2
    abs_r: bool = False
    use_distance: bool = True
    max_distance_m: float = 1.0
    distance_weight: float = 0.5
    still: str = "gate"
    min_motion_mps: float = 0.25
    smooth_windows: bool = True
    streaming: bool = False
    max_extrapolation_s: float = 0.2
    max_gap_s: float = 0.5
    estimate_offset: bool = False
    offset_range_s: float = 0.5
    offset_step_s: float | None = None
    label_smoothing_s: float = 0.0
    extend_s: float = 0.0

    def __post_init__(self) -> None:
        where = "label"
        if not is_int(self.window) or self.window < 3:
            raise ConfigError(f"{where}.window is {self.window!r}, expected an integer >= 3 (camera frames)")
        for name, choices in (("assign", ASSIGN_MODES), ("still", STILL_MODES)):
            if getattr(self, name) not in choices:
                raise ConfigError(f"{where}.{name} is {getattr(self, name)!r}, expected one of {list(choices)}")
        for name in ("abs_r", "use_distance", "smooth_windows", "streaming", "estimate_offset"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"{where}.{name} is {getattr(self, name)!r}, expected true or false")
        if not is_real(self.min_abs_r) or not 0.0 <= self.min_abs_r <= 1.0:
            raise ConfigError(f"{where}.min_abs_r is {self.min_abs_r!r}, expected a number in [0, 1]")
        checks = (
            ("max_distance_m", True, "m"),
            ("distance_weight", False, ""),
            ("min_motion_mps", True, "m/s"),
            ("max_extrapolation_s", False, "s"),
            ("max_gap_s", True, "s"),
            ("offset_range_s", True, "s"),
            ("label_smoothing_s", False, "s"),
            ("extend_s", False, "s"),
        )
        for name, strict, unit in checks:
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or (value <= 0 if strict else value < 0):
                rel = "> 0" if strict else ">= 0"
                raise ConfigError(
                    f"{where}.{name} is {value!r}, expected a number {rel}" + (f" ({unit})" if unit else "")
                )
        if self.offset_step_s is not None and (
            not is_real(self.offset_step_s) or not math.isfinite(self.offset_step_s) or self.offset_step_s <= 0
        ):
            raise ConfigError(f"{where}.offset_step_s is {self.offset_step_s!r}, expected null or a number > 0 (s)")
        if self.offset_step_s is not None and self.offset_step_s > self.offset_range_s:
            raise ConfigError(
                f"{where}.offset_step_s is {self.offset_step_s!r}, "
                f"expected at most offset_range_s ({self.offset_range_s})"
            )


@dataclass
class AssociationTable:
    """Which camera track labels which radar track over which time span: one row per span.

    A span is a run of consecutive camera frames in which the radar track had the same partner.
    radar_track_id, camera_track_id: int64 [S].
    t_start, t_end: float64 [S], first and last camera frame time of the span, reference clock (s).
    num_frames: int64 [S], camera frames in the span.
    r: float64 [S], mean correlation r over the span's correlated frames (0 if all were gated).
    gated_fraction: float64 [S], share of the span's frames associated by position gating only.
    distance_m: float64 [S], mean camera-to-radar ground distance over the span (m).
    """

    radar_track_id: np.ndarray
    camera_track_id: np.ndarray
    t_start: np.ndarray
    t_end: np.ndarray
    num_frames: np.ndarray
    r: np.ndarray
    gated_fraction: np.ndarray
    distance_m: np.ndarray

    def __len__(self) -> int:
        return len(self.radar_track_id)

    def to_columns(self) -> dict[str, np.ndarray]:
        """The table as a columnar dict (for ``np.savez``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass
class WindowTable:
    """The pair chosen in every sliding window (for plots and diagnostics): one row per chosen pair.

    t_start, t_end: float64 [A], first and last camera frame time of the window (s).
    camera_track_id, radar_track_id: int64 [A].
    r: float64 [A], combined Pearson r (0 where ``gated``).
    gated: bool [A], associated by position (a track barely moved), not by correlation.
    distance_m: float64 [A], mean ground distance over the window (m).
    quality: float64 [A], 0..1 (`associate.WindowAssignments.quality`).
    """

    t_start: np.ndarray
    t_end: np.ndarray
    camera_track_id: np.ndarray
    radar_track_id: np.ndarray
    r: np.ndarray
    gated: np.ndarray
    distance_m: np.ndarray
    quality: np.ndarray

    def __len__(self) -> int:
        return len(self.t_start)

    def to_columns(self) -> dict[str, np.ndarray]:
        """The table as a columnar dict (for ``np.savez``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


_ROW_FIELDS = ("frame", "t", "track_id", "camera_track_id", "label", "prob", "confidence", "r", "gated", "distance_m")


@dataclass
class LabeledSet:
    """Labeled radar track samples: one row per (radar frame, radar track) that got a label.

    frame: int64 [N], radar frame index (the radar table's ``frame``).
    t: float64 [N], radar frame time on the reference clock (s).
    track_id: int64 [N], radar track id.
    camera_track_id: int64 [N], the associated camera track.
    label: int64 [N], class index into ``classes`` (arg-max of ``prob``).
    prob: float32 [N, C], the teacher's class probabilities at ``t`` (after label smoothing).
    confidence: float32 [N], 0..1: ``max(prob) · quality · agreement``, where quality is the
        correlation score of the association (r, or |r|; for position-gated samples
        ``1 − distance / max_distance_m``) and agreement the share of the voting windows that chose
        this camera track.
    r: float32 [N], the association's mean correlation r (0 for position-gated samples).
    gated: bool [N], associated by position gating (someone barely moved), not by correlation.
    distance_m: float32 [N], ground distance between the radar sample and the camera track at ``t`` (m).
    classes: the C class names.
    offset_s: residual clock offset removed from the camera times (camera − radar, s; 0 if not estimated).
    offset: the estimate with its search curve, or None if ``estimate_offset`` was off.
    associations: the association spans (`AssociationTable`).
    windows: the per-window assignment (`WindowTable`).
    where: the session.
    settings: the `LabelSettings` used.
    """

    frame: np.ndarray
    t: np.ndarray
    track_id: np.ndarray
    camera_track_id: np.ndarray
    label: np.ndarray
    prob: np.ndarray
    confidence: np.ndarray
    r: np.ndarray
    gated: np.ndarray
    distance_m: np.ndarray
    classes: tuple[str, ...]
    offset_s: float = 0.0
    offset: OffsetEstimate | None = None
    associations: AssociationTable | None = None
    windows: WindowTable | None = None
    where: str = ""
    settings: LabelSettings = field(default_factory=LabelSettings)

    def __len__(self) -> int:
        return len(self.t)

    def rows_for(self, frame: np.ndarray, track_id: np.ndarray) -> np.ndarray:
        """int64 [Q]: this set's row of each (radar frame, track id) query, −1 where it has none."""
        frame, track_id = np.asarray(frame, np.int64).reshape(-1), np.asarray(track_id, np.int64).reshape(-1)
        out = np.full(frame.size, -1, np.int64)
        if len(self) == 0 or frame.size == 0:
            return out
        lo_f = min(int(self.frame.min()), int(frame.min()))
        lo_k = min(int(self.track_id.min()), int(track_id.min()))
        span = max(int(self.track_id.max()), int(track_id.max())) - lo_k + 1
        key = (self.frame - lo_f) * span + (self.track_id - lo_k)  # one integer per (frame, track id)
        query = (frame - lo_f) * span + (track_id - lo_k)
        order = np.argsort(key, kind="stable")
        pos = np.clip(np.searchsorted(key[order], query), 0, key.size - 1)
        hit = key[order][pos] == query
        out[hit] = order[pos[hit]]
        return out

    def labels_for(self, frame: np.ndarray, track_id: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dense labels for a radar table (e.g. `TrackFrames` rows): (label int64 [Q], −1 where unlabeled;
        prob float32 [Q, C], 0 where unlabeled; confidence float32 [Q], 0 where unlabeled)."""
        rows = self.rows_for(frame, track_id)
        has = rows >= 0
        label = np.full(rows.size, -1, np.int64)
        label[has] = self.label[rows[has]]
        prob = np.zeros((rows.size, len(self.classes)), np.float32)
        prob[has] = self.prob[rows[has]]
        confidence = np.zeros(rows.size, np.float32)
        confidence[has] = self.confidence[rows[has]]
        return label, prob, confidence

    def to_columns(self) -> dict[str, np.ndarray]:
        """The per-sample rows as a columnar dict (for ``np.savez``), plus ``classes``."""
        return {**{k: getattr(self, k) for k in _ROW_FIELDS}, "classes": np.array(self.classes)}


def _check_camera(camera: CameraTracks, where: str) -> None:
    if not isinstance(camera, CameraTracks):
        raise TypeError(f"camera must be CameraTracks, got {type(camera).__name__}")
    if len(camera) == 0:
        raise DataFormatError(f"{where}: camera tracks are empty (the teacher saw nobody), expected at least one row")
    for name, values in (("t", camera.t), ("ground", camera.ground), ("activity_prob", camera.activity_prob)):
        bad = ~np.isfinite(values)
        if bad.ndim > 1:
            bad = bad.any(axis=tuple(range(1, bad.ndim)))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataFormatError(
                f"{where}: camera tracks '{name}' is not finite at row {i} (track {camera.track_id[i]}, "
                f"frame {camera.frame[i]}), expected finite values"
            )
    order = np.argsort(camera.track_id, kind="stable")
    same = camera.track_id[order][1:] == camera.track_id[order][:-1]
    bad = np.flatnonzero(same & ~(np.diff(camera.t[order]) > 0))
    if bad.size:
        i, j = int(order[bad[0]]), int(order[bad[0] + 1])
        raise DataFormatError(
            f"{where}: camera track {camera.track_id[j]} has t={camera.t[j]:.6g} s at row {j} after "
            f"t={camera.t[i]:.6g} s at row {i}, expected strictly increasing timestamps per track"
        )


def _check_overlap(radar: RadarTracks, camera: CameraTracks, where: str) -> None:
    c0, c1 = float(camera.t.min()), float(camera.t.max())
    r0, r1 = float(radar.t.min()), float(radar.t.max())
    if c1 < r0 or r1 < c0:
        raise DataFormatError(
            f"{where}: the camera covers {c0:.3f}…{c1:.3f} s and the radar {r0:.3f}…{r1:.3f} s: the clocks do not "
            "overlap, expected both on the reference clock (check the clock offsets in session.json)"
        )


class Labeler:
    """Hands the camera teacher's labels to the radar tracks (module docstring for the steps)."""

    def __init__(self, settings: LabelSettings | None = None) -> None:
        self.settings = settings or LabelSettings()

    def run(self, radar_tracks: RadarTracks, camera: CameraTracks, where: str = "session") -> LabeledSet:
        """Label the radar samples of one session; ``where`` names it in errors."""
        s = self.settings
        if not isinstance(radar_tracks, RadarTracks):
            raise TypeError(f"radar_tracks must be RadarTracks, got {type(radar_tracks).__name__}")
        if len(radar_tracks) == 0:
            raise DataFormatError(
                f"{where}: radar tracks are empty (the radar tracked nobody), expected at least one row"
            )
        radar_tracks.validate(where)
        _check_camera(camera, where)
        _check_overlap(radar_tracks, camera, where)

        offset = estimate_offset(radar_tracks, camera, s, where) if s.estimate_offset else None
        offset_s = offset.offset_s if offset is not None else 0.0

        grid = camera_grid(camera, offset_s, 0.0 if s.streaming else s.max_gap_s)
        radar_ids, radar_pos = align_radar(radar_tracks, grid.times, s.streaming, s.max_extrapolation_s, s.max_gap_s)
        pairs = pair_windows(grid, radar_ids, radar_pos, s)
        chosen = assign_windows(pairs, s)
        decisions = decide_frames(
            chosen, grid.times.size, s.window, s.streaming, s.smooth_windows, one_to_one=s.assign == "hungarian"
        )
        if s.extend_s > 0:
            reach = int(round(s.extend_s / grid.frame_period_s)) if grid.frame_period_s > 0 else 0
            decisions = extend_decisions(decisions, grid, radar_pos, reach, s.max_distance_m, s.streaming)

        rows = self._label_samples(radar_tracks, camera, offset_s, grid.times, radar_ids, grid.track_ids, decisions)
        return LabeledSet(
            **rows,
            classes=camera.classes,
            offset_s=offset_s,
            offset=offset,
            associations=_spans(decisions, grid.times, radar_ids, grid.track_ids),
            windows=_window_table(chosen, grid.times, s.window, grid.track_ids, radar_ids),
            where=where,
            settings=s,
        )

    def _label_samples(
        self,
        radar: RadarTracks,
        camera: CameraTracks,
        offset_s: float,
        times: np.ndarray,
        radar_ids: np.ndarray,
        camera_ids: np.ndarray,
        decisions: FrameDecisions,
    ) -> dict[str, np.ndarray]:
        s = self.settings
        K, C = times.size, len(camera.classes)
        n = len(radar)
        # The camera frame that decides each radar sample.
        j = np.searchsorted(times, radar.t, side="right") - 1  # newest camera frame at or before
        if s.streaming:
            k = j
            ok = (k >= 0) & (radar.t - times[np.clip(k, 0, K - 1)] <= s.max_extrapolation_s)
        else:
            lo, hi = np.clip(j, 0, K - 1), np.clip(j + 1, 0, K - 1)
            k = np.where(np.abs(times[hi] - radar.t) < np.abs(radar.t - times[lo]), hi, lo)
            ok = np.abs(times[k] - radar.t) <= s.max_gap_s
        m = np.searchsorted(radar_ids, radar.track_id)
        table = np.full((radar_ids.size, K), -1, np.int64)
        table[decisions.radar, decisions.frame] = np.arange(len(decisions))
        d = np.where(ok, table[m, np.clip(k, 0, K - 1)], -1)
        has = d >= 0
        partner = np.full(n, -1, np.int64)
        partner[has] = camera_ids[decisions.camera[d[has]]]

        prob = np.full((n, C), np.nan)
        ground = np.full((n, 2), np.nan)
        for cid in np.unique(partner[has]):
            sel = np.flatnonzero(partner == cid)
            rows = np.flatnonzero(camera.track_id == cid)
            rows = rows[np.argsort(camera.t[rows], kind="stable")]
            ct = camera.t[rows] - offset_s
            if s.streaming:
                i = np.searchsorted(ct, radar.t[sel], side="right") - 1
                fresh = (i >= 0) & (radar.t[sel] - ct[np.maximum(i, 0)] <= s.max_extrapolation_s)
                src = rows[np.maximum(i, 0)]
                prob[sel[fresh]] = camera.activity_prob[src[fresh]]
                ground[sel[fresh]] = camera.ground[src[fresh]]
            else:
                prob[sel] = interpolate_rows(ct, camera.activity_prob[rows], radar.t[sel], s.max_gap_s)
                ground[sel] = interpolate_rows(ct, camera.ground[rows], radar.t[sel], s.max_gap_s)
        keep = np.flatnonzero(has & np.isfinite(prob).all(axis=1) & np.isfinite(ground).all(axis=1))
        dk = d[keep]
        prob = prob[keep]
        if s.label_smoothing_s > 0 and keep.size:
            prob = _smooth_along_tracks(radar, keep, partner[keep], prob, s.label_smoothing_s, s.streaming)
        quality = decisions.quality[dk] * decisions.agreement[dk]
        dist = np.linalg.norm(radar.position[keep] - ground[keep], axis=1)
        label = np.argmax(prob, axis=1) if keep.size else np.zeros(0, np.int64)
        return {
            "frame": radar.frame[keep],
            "t": radar.t[keep],
            "track_id": radar.track_id[keep],
            "camera_track_id": partner[keep].astype(np.int64),
            "label": label.astype(np.int64),
            "prob": prob.astype(np.float32).reshape(-1, C),
            "confidence": np.clip(prob.max(axis=1, initial=0.0) * quality, 0.0, 1.0).astype(np.float32),
            "r": decisions.r[dk].astype(np.float32),
            "gated": decisions.gated[dk].astype(bool),
            "distance_m": dist.astype(np.float32),
        }


def _smooth_along_tracks(
    radar: RadarTracks, keep: np.ndarray, partner: np.ndarray, prob: np.ndarray, width_s: float, streaming: bool
) -> np.ndarray:
    """Moving average of ``prob`` over ``width_s`` along each radar track, within runs of one partner.

    A run is a sequence of consecutive samples of one radar track (none skipped) with the same camera
    partner. Offline the window is centred (``t ± width/2``), streaming it trails (``t − width … t``).
    """
    # Rank of every radar row within its track (rows of a track are in time order).
    order_all = np.lexsort((radar.t, radar.track_id))
    rank = np.empty(len(radar), np.int64)
    starts = np.r_[0, np.flatnonzero(np.diff(radar.track_id[order_all])) + 1]
    counts = np.diff(np.r_[starts, len(radar)])
    rank[order_all] = np.arange(len(radar)) - np.repeat(starts, counts)
    order = np.lexsort((radar.t[keep], radar.track_id[keep]))
    tid, t, rk, pt = radar.track_id[keep][order], radar.t[keep][order], rank[keep][order], partner[order]
    brk = np.r_[True, (tid[1:] != tid[:-1]) | (pt[1:] != pt[:-1]) | (rk[1:] != rk[:-1] + 1)]
    bounds = np.r_[np.flatnonzero(brk), order.size]
    p = prob[order]
    out = np.empty_like(p)
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        tt, pp = t[a:b], p[a:b]
        cs = np.vstack([np.zeros((1, pp.shape[1])), np.cumsum(pp, axis=0)])
        if streaming:
            lo, hi = np.searchsorted(tt, tt - width_s - 1e-9, "left"), np.arange(1, b - a + 1)
        else:
            lo = np.searchsorted(tt, tt - width_s / 2 - 1e-9, "left")
            hi = np.searchsorted(tt, tt + width_s / 2 + 1e-9, "right")
        out[a:b] = (cs[hi] - cs[lo]) / (hi - lo)[:, None]
    result = np.empty_like(prob)
    result[order] = out
    return result


def _spans(
    decisions: FrameDecisions, times: np.ndarray, radar_ids: np.ndarray, camera_ids: np.ndarray
) -> AssociationTable:
    if len(decisions) == 0:
        z = np.zeros(0)
        zi = z.astype(np.int64)
        return AssociationTable(zi, zi, z, z, zi, z, z, z)
    order = np.lexsort((decisions.frame, decisions.radar))
    f, m, c = decisions.frame[order], decisions.radar[order], decisions.camera[order]
    brk = np.r_[True, (m[1:] != m[:-1]) | (c[1:] != c[:-1]) | (f[1:] != f[:-1] + 1)]
    span = np.cumsum(brk) - 1
    first = np.flatnonzero(brk)
    last = np.r_[first[1:], order.size] - 1
    num = np.bincount(span).astype(np.int64)
    gated = decisions.gated[order]
    corr = np.bincount(span, weights=~gated)
    r_sum = np.bincount(span, weights=np.where(gated, 0.0, decisions.r[order]))
    return AssociationTable(
        radar_track_id=radar_ids[m[first]],
        camera_track_id=camera_ids[c[first]],
        t_start=times[f[first]],
        t_end=times[f[last]],
        num_frames=num,
        r=np.where(corr > 0, r_sum / np.maximum(corr, 1), 0.0),
        gated_fraction=np.bincount(span, weights=gated) / num,
        distance_m=np.bincount(span, weights=decisions.distance_m[order]) / num,
    )


def _window_table(
    chosen: WindowAssignments, times: np.ndarray, n: int, camera_ids: np.ndarray, radar_ids: np.ndarray
) -> WindowTable:
    return WindowTable(
        t_start=times[chosen.start] if len(chosen) else np.zeros(0),
        t_end=times[chosen.start + n - 1] if len(chosen) else np.zeros(0),
        camera_track_id=camera_ids[chosen.camera] if len(chosen) else np.zeros(0, np.int64),
        radar_track_id=radar_ids[chosen.radar] if len(chosen) else np.zeros(0, np.int64),
        r=chosen.r,
        gated=~chosen.moving,
        distance_m=chosen.distance_m,
        quality=chosen.quality,
    )
