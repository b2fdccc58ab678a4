"""Joining a camera track that broke off with the one that later continues it (offline, after tracking).

The ground-plane tracker loses a person when the detector misses them for longer than its coasting
time or when a jump of the monocular ground position leaves its gate, and the person comes back
under a new id. Short tracks hurt the activity network most (its windows are cut at a track's ends),
so the teacher, which labels a finished recording, joins such fragments afterwards: track B
continues track A when B starts after A ends, within ``max_gap_s``, where A's end, carried on at
its last velocity (at most ``max_speed_mps``), lands within ``max_distance_m`` of B's start, and
where the two look alike. Appearance is a colour histogram of each box (hue × saturation, upper and
lower body apart: shirt and trousers), averaged over the track; the distance is Hellinger's
(0 same, 1 disjoint). Candidate pairs are assigned one to one (Hungarian) on a cost adding the
appearance distance and the distance relative to its gate, so each track has at most one
successor and one predecessor; chains of joins then share the first track's id.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from radteach.errors import ConfigError
from radteach.validation import is_real

HUE_BINS, SAT_BINS = 8, 4
APPEARANCE_SIZE = 2 * HUE_BINS * SAT_BINS


@dataclass
class StitchSettings:
    """Track joining (config ``teacher.stitch``); see the module docstring.

    max_gap_s: longest time between A's end and B's start (s, > 0).
    max_distance_m: gate on the distance between A's extrapolated end and B's start (m, > 0).
    max_speed_mps: cap on the extrapolation speed (m/s, >= 0).
    max_appearance_distance: Hellinger distance above which two tracks never join (0..1).
    """

    max_gap_s: float = 2.0
    max_distance_m: float = 1.0
    max_speed_mps: float = 3.0
    max_appearance_distance: float = 0.35

    def __post_init__(self) -> None:
        for name, low in (("max_gap_s", 0.0), ("max_distance_m", 0.0), ("max_speed_mps", -1e-12)):
            value = getattr(self, name)
            if not is_real(value) or not math.isfinite(value) or value <= low:
                relation = ">=" if low < 0 else ">"
                raise ConfigError(f"teacher.stitch.{name} is {value!r}, expected a number {relation} 0")
        d = self.max_appearance_distance
        if not is_real(d) or not 0.0 <= d <= 1.0:
            raise ConfigError(f"teacher.stitch.max_appearance_distance is {d!r}, expected a number in 0..1")


def box_appearance(image: np.ndarray, box: np.ndarray) -> np.ndarray:
    """float32 [APPEARANCE_SIZE]: hue × saturation histograms of the upper and lower half of ``box``
    (x0, y0, x1, y1 px, shrunk by a fifth at each side to keep the background out), each summing to 1
    (zeros where the box leaves no pixel)."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (float(v) for v in box)
    dx, dy = 0.2 * (x1 - x0), 0.1 * (y1 - y0)
    xa, xb = int(np.clip(x0 + dx, 0, w)), int(np.clip(x1 - dx, 0, w))
    ya, yb = int(np.clip(y0 + dy, 0, h)), int(np.clip(y1 - dy, 0, h))
    out = np.zeros(APPEARANCE_SIZE, np.float32)
    if xb - xa < 1 or yb - ya < 2:
        return out
    hsv = cv2.cvtColor(np.ascontiguousarray(image[ya:yb, xa:xb]), cv2.COLOR_BGR2HSV)
    mid = (yb - ya) // 2
    for k, part in enumerate((hsv[:mid], hsv[mid:])):
        hist = cv2.calcHist([part], [0, 1], None, [HUE_BINS, SAT_BINS], [0, 180, 0, 256]).reshape(-1)
        total = hist.sum()
        if total > 0:
            out[k * HUE_BINS * SAT_BINS : (k + 1) * HUE_BINS * SAT_BINS] = hist / total
    return out


def hellinger(a: np.ndarray, b: np.ndarray) -> float:
    """Hellinger distance of two appearance vectors (each half a distribution): 0 same, 1 disjoint."""
    half = HUE_BINS * SAT_BINS
    d = 0.0
    for s in (slice(0, half), slice(half, None)):
        d += 1.0 - float(np.sum(np.sqrt(np.clip(a[s], 0, None) * np.clip(b[s], 0, None))))
    return math.sqrt(max(d / 2.0, 0.0))


def _end_velocity(t: np.ndarray, xy: np.ndarray, span_s: float = 0.5) -> np.ndarray:
    """Mean velocity (m/s) over the last ``span_s`` of a track (zero for a single sample)."""
    k = np.flatnonzero(t >= t[-1] - span_s)[0]
    dt = t[-1] - t[k]
    return (xy[-1] - xy[k]) / dt if dt > 1e-6 else np.zeros(2)


def stitch_tracks(
    t: np.ndarray, ids: np.ndarray, ground: np.ndarray, appearance: np.ndarray, settings: StitchSettings
) -> np.ndarray:
    """New ids (int64 [N]) for rows with times ``t`` [N] (s), track ``ids`` [N], filtered ``ground`` [N, 2]
    (m) and ``appearance`` [N, APPEARANCE_SIZE]: joined tracks take the id of the first of their chain."""
    t = np.asarray(t, np.float64)
    ids = np.asarray(ids, np.int64)
    tracks = []
    for track_id in np.unique(ids):
        r = np.flatnonzero(ids == track_id)
        r = r[np.argsort(t[r], kind="stable")]
        tr, xy = t[r], np.asarray(ground[r], np.float64)
        tracks.append(
            {
                "id": int(track_id),
                "t0": tr[0],
                "t1": tr[-1],
                "start": xy[0],
                "end": xy[-1],
                "v": _end_velocity(tr, xy),
                "look": np.asarray(appearance[r], np.float32).mean(axis=0),
            }
        )
    n = len(tracks)
    cost = np.full((n, n), np.inf)
    for i, a in enumerate(tracks):
        for j, b in enumerate(tracks):
            gap = b["t0"] - a["t1"]
            if i == j or not 0.0 < gap <= settings.max_gap_s:
                continue
            speed = float(np.linalg.norm(a["v"]))
            v = a["v"] * min(1.0, settings.max_speed_mps / speed) if speed > 0 else a["v"]
            dist = float(np.linalg.norm(a["end"] + v * gap - b["start"]))
            look = hellinger(a["look"], b["look"])
            if dist <= settings.max_distance_m and look <= settings.max_appearance_distance:
                cost[i, j] = look / max(settings.max_appearance_distance, 1e-9) + dist / settings.max_distance_m
    successor = {}
    finite = np.isfinite(cost)
    if finite.any():
        rows, cols = linear_sum_assignment(np.where(finite, cost, 1e6))
        successor = {int(i): int(j) for i, j in zip(rows, cols, strict=True) if finite[i, j]}
    has_predecessor = set(successor.values())
    new_id = {}
    for i in range(n):
        if i in has_predecessor:
            continue
        j = i
        while j is not None:
            new_id[tracks[j]["id"]] = tracks[i]["id"]
            j = successor.get(j)
    return np.array([new_id[int(k)] for k in ids], np.int64)
