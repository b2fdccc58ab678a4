"""Multi-target tracking of radar clusters: constant-velocity Kalman filters, gated global assignment.

`Tracker.update(clusters, t)` takes one frame's `CLUSTER_DTYPE` array (the measurement of a cluster
is its centroid: x, y on the ground plane for ``dim = 2``, x, y, z for ``dim = 3``) and

1. predicts every track to ``t`` with the constant-velocity model ``x' = F x``, ``P' = F P Fᵀ + Q``
   where Q is the continuous white-noise-acceleration model of spectral density ``q`` (m²/s³),
   discretised: per axis ``q · [[dt³/3, dt²/2], [dt²/2, dt]]`` (Bar-Shalom, Li and Kirubarajan,
   *Estimation with Applications to Tracking and Navigation*, §6.2.2);
2. computes the squared Mahalanobis distance ``d² = νᵀ S⁻¹ ν`` of every (track, measurement) pair,
   with the innovation ``ν = z − H x'`` and its covariance ``S = H P' Hᵀ + R``, ``R = σ² I`` (or the
   measurement's own covariance, when `update` is given ``measurement_cov``);
3. gates (``d² <= gate``), then assigns globally with `scipy.optimize.linear_sum_assignment` on the
   cost ``d²`` (gated-out pairs cost a large constant, and assignments above the gate are dropped):
   first the confirmed tracks, then the tentative tracks on the measurements left over;
4. updates the assigned tracks (Kalman gain, Joseph-form covariance), counts a miss for the others;
5. confirms tentative tracks with M of N: ``birth_hits`` hits within their first ``birth_window``
   updates, the birth included; a tentative track that can no longer reach M in N is deleted;
6. deletes confirmed tracks after ``max_misses`` consecutive misses (they move to `Tracker.archive`);
7. births a tentative track at every unassigned measurement (zero velocity, std
   ``initial_velocity_std``, position covariance R; ``birth_hits = 1`` confirms at birth).

Track ids start at 1, increase and are never reused by the same tracker (`Tracker.reset` starts
again at 1). All arrays are float64, positions in m, velocities in m/s, times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

from radteach.errors import ConfigError
from radteach.validation import is_int, is_real

# Cost of a gated-out (track, measurement) pair; far above any gate, finite so the assignment is feasible.
_GATED_OUT_COST = 1e12


@dataclass
class TrackerSettings:
    """Tracker settings (config group ``radar.tracker``).

    dim: 2 = constant velocity on the ground plane, state [x, y, vx, vy];
        3 = state [x, y, z, vx, vy, vz].
    process_noise: white-acceleration spectral density q, m²/s³ (>= 0).
    measurement_noise: std of the centroid per axis, m (> 0).
    gate_chi2: gate on the squared Mahalanobis distance; None → the chi-square 99 % quantile for
        ``dim`` degrees of freedom (9.21 for 2, 11.34 for 3).
    birth_hits, birth_window: M of N; a tentative track is confirmed once it had M hits within its
        first N updates (the birth is the first hit and the first update), else it is deleted.
    max_misses: K; a confirmed track is deleted at its K-th consecutive miss (>= 1).
    initial_velocity_std: std of each velocity component of a new track, m/s (> 0).
    """

    dim: int = 2
    process_noise: float = 1.0
    measurement_noise: float = 0.1
    gate_chi2: float | None = None
    birth_hits: int = 3
    birth_window: int = 5
    max_misses: int = 5
    initial_velocity_std: float = 2.0

    def __post_init__(self) -> None:
        where = "radar.tracker"
        if not is_int(self.dim) or self.dim not in (2, 3):
            raise ConfigError(f"{where}.dim is {self.dim!r}, expected 2 or 3")
        for name, lower, strict, unit in (
            ("process_noise", 0.0, False, "m²/s³"),
            ("measurement_noise", 0.0, True, "m"),
            ("initial_velocity_std", 0.0, True, "m/s"),
        ):
            value = getattr(self, name)
            if (
                not is_real(value)
                or not math.isfinite(value)
                or (value <= lower if strict else value < lower)
            ):
                relation = ">" if strict else ">="
                raise ConfigError(
                    f"{where}.{name} is {value!r}, expected a number {relation} {lower:g} ({unit})"
                )
        if self.gate_chi2 is not None and (
            not is_real(self.gate_chi2) or not math.isfinite(self.gate_chi2) or self.gate_chi2 <= 0
        ):
            raise ConfigError(f"{where}.gate_chi2 is {self.gate_chi2!r}, expected null or a number > 0")
        if not is_int(self.birth_hits) or self.birth_hits < 1:
            raise ConfigError(f"{where}.birth_hits is {self.birth_hits!r}, expected an integer >= 1")
        if not is_int(self.birth_window) or self.birth_window < self.birth_hits:
            raise ConfigError(
                f"{where}.birth_window is {self.birth_window!r}, "
                f"expected an integer >= birth_hits ({self.birth_hits})"
            )
        if not is_int(self.max_misses) or self.max_misses < 1:
            raise ConfigError(f"{where}.max_misses is {self.max_misses!r}, expected an integer >= 1")

    @property
    def gate(self) -> float:
        """The gate on d² actually used: ``gate_chi2``, or the chi-square 99 % quantile for ``dim`` dof."""
        if self.gate_chi2 is None:
            return float(chi2.ppf(0.99, self.dim))
        return float(self.gate_chi2)


@dataclass(eq=False)
class Track:
    """One tracked object. The tracker updates its tracks in place; copy what must outlive an update.
    Tracks compare by identity.

    id: int, stable, increasing from 1, never reused by the tracker.
    state: float64 [2·dim], position then velocity: [x, y, vx, vy] or [x, y, z, vx, vy, vz] (m, m/s),
        at time ``t``.
    covariance: float64 [2·dim, 2·dim], of ``state``.
    confirmed: bool, passed the M-of-N test.
    hits: int, updates with an associated measurement (the birth counts as one).
    misses: int, consecutive updates without one (0 after a hit).
    age: int, updates since birth, the birth included.
    t: float, time of the latest update (the time ``state`` refers to), s.
    last_update_t: float, time of the latest associated measurement, s.
    history: list of tuples (t, x, y[, z], vx, vy[, vz]), the posterior after every update since
        birth (coasted updates included; see ``associations``); `history_array` gives it as an array.
    associations: list[int] aligned with ``history``: the ``cluster`` field of the cluster
        associated at that update (its row index if the array has no such field), −1 for a miss.
    """

    id: int
    state: np.ndarray
    covariance: np.ndarray
    confirmed: bool
    hits: int
    misses: int
    age: int
    t: float
    last_update_t: float
    history: list[tuple[float, ...]] = field(default_factory=list)
    associations: list[int] = field(default_factory=list)

    @property
    def dim(self) -> int:
        """Number of position axes (2 or 3)."""
        return self.state.shape[0] // 2

    @property
    def position(self) -> np.ndarray:
        """float64 [dim], m."""
        return self.state[: self.dim]

    @property
    def velocity(self) -> np.ndarray:
        """float64 [dim], m/s."""
        return self.state[self.dim :]

    @property
    def history_columns(self) -> tuple[str, ...]:
        """Names of the columns of `history_array`."""
        return ("t", "x", "y", "vx", "vy") if self.dim == 2 else ("t", "x", "y", "z", "vx", "vy", "vz")

    def history_array(self) -> np.ndarray:
        """float64 [age, 1 + 2·dim], columns `history_columns`."""
        return np.asarray(self.history, dtype=np.float64).reshape(-1, 1 + self.state.shape[0])


class Tracker:
    """Multi-target tracker; see the module docstring for the steps of `update`."""

    def __init__(self, settings: TrackerSettings | None = None) -> None:
        self.settings = TrackerSettings() if settings is None else settings
        d = self.settings.dim
        self._dim = d
        self._gate = self.settings.gate
        self._R = np.eye(d) * self.settings.measurement_noise**2
        self._H = np.hstack([np.eye(d), np.zeros((d, d))])
        self._P0 = np.diag(
            np.r_[
                np.full(d, self.settings.measurement_noise**2),
                np.full(d, self.settings.initial_velocity_std**2),
            ]
        )
        self.reset()

    def reset(self) -> None:
        """Forget every track (alive and archived) and the time; ids start again at 1."""
        self._tracks: list[Track] = []
        self.archive: list[Track] = []
        self._next_id = 1
        self._t: float | None = None

    @property
    def tracks(self) -> list[Track]:
        """Every alive track, tentative and confirmed, by increasing id."""
        return list(self._tracks)

    @property
    def time(self) -> float | None:
        """Time of the latest update, s (None before the first)."""
        return self._t

    def all_tracks(self) -> list[Track]:
        """Every track ever confirmed, alive or deleted (`archive`), by increasing id, with full history."""
        alive = [track for track in self._tracks if track.confirmed]
        return sorted(self.archive + alive, key=lambda track: track.id)

    def _measurements(self, clusters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centroids float64 [m, dim] and the cluster index of each row."""
        axes = ("x", "y", "z")[: self._dim]
        names = clusters.dtype.names or ()
        missing = [axis for axis in axes if axis not in names]
        if missing:
            raise ValueError(
                f"Tracker.update: clusters lack the fields {missing}; expected a CLUSTER_DTYPE array"
            )
        if clusters.ndim != 1:
            raise ValueError(f"Tracker.update: clusters have shape {clusters.shape}, expected a 1-D array")
        z = np.column_stack([clusters[axis] for axis in axes]).astype(np.float64, copy=False)
        if not np.isfinite(z).all():
            raise ValueError("Tracker.update: clusters have non-finite centroids")
        index = clusters["cluster"] if "cluster" in names else np.arange(clusters.shape[0])
        return z.reshape(-1, self._dim), np.asarray(index, dtype=np.int64)

    def _transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """F and Q of the constant-velocity model over ``dt`` seconds."""
        eye = np.eye(self._dim)
        F = np.kron(np.array([[1.0, dt], [0.0, 1.0]]), eye)
        q = self.settings.process_noise
        Q = q * np.kron(np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]]), eye)
        return F, Q

    def update(self, clusters: np.ndarray, t: float, measurement_cov: np.ndarray | None = None) -> list[Track]:
        """Advance to time ``t`` (s) with one frame's clusters; return the confirmed alive tracks by id.

        ``clusters`` is a 1-D structured array with the fields x, y (and z for ``dim = 3``), normally
        `radteach.radar.cluster.CLUSTER_DTYPE`; it may be empty. ``t`` must increase from call to call.
        ``measurement_cov``: optional float64 [m, dim, dim] covariance of each cluster's position (m²),
        for sensors whose error depends on the measurement (a camera's ground position); None → σ² I.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"Tracker.update: t is {t}, expected a finite time in seconds")
        if self._t is not None and t <= self._t:
            raise ValueError(
                f"Tracker.update: t = {t!r} s is not after the previous update's t = {self._t!r} s; "
                "times must increase"
            )
        z, cluster_index = self._measurements(clusters)
        R = self._measurement_cov(measurement_cov, z.shape[0])  # [m, d, d]
        dt = 0.0 if self._t is None else t - self._t
        self._t = t
        d = self._dim
        tracks = self._tracks
        n, m = len(tracks), z.shape[0]
        track_meas = np.full(n, -1, np.int64)  # measurement row assigned to each track, −1 none

        if n:
            F, Q = self._transition(dt)
            X = np.stack([track.state for track in tracks]) @ F.T  # [n, 2d]
            P = F @ np.stack([track.covariance for track in tracks]) @ F.T + Q  # [n, 2d, 2d]
            if m:
                S_inv = np.linalg.inv(P[:, None, :d, :d] + R[None])  # [n, m, d, d]
                nu = z[None, :, :] - X[:, None, :d]  # [n, m, d]
                d2 = np.einsum("nmi,nmij,nmj->nm", nu, S_inv, nu)
                confirmed = np.array([track.confirmed for track in tracks])
                rows, cols = self._assign(d2, confirmed)
                if rows.size:
                    P_a, R_a = P[rows], R[cols]
                    K = P_a[:, :, :d] @ S_inv[rows, cols]  # P Hᵀ S⁻¹, [a, 2d, d]
                    X[rows] += np.einsum("aij,aj->ai", K, nu[rows, cols])
                    IKH = np.eye(2 * d) - K @ self._H
                    P[rows] = IKH @ P_a @ IKH.transpose(0, 2, 1) + K @ R_a @ K.transpose(0, 2, 1)
                    track_meas[rows] = cols
            self._bookkeep(X, P, track_meas, cluster_index, t)

        used = np.zeros(m, bool)
        used[track_meas[track_meas >= 0]] = True
        for j in np.flatnonzero(~used):
            self._birth(z[j], int(cluster_index[j]), t, R[j])
        return [track for track in self._tracks if track.confirmed]

    def _measurement_cov(self, cov: np.ndarray | None, m: int) -> np.ndarray:
        """R of every measurement, float64 [m, d, d] (σ² I for all when ``cov`` is None)."""
        d = self._dim
        if cov is None:
            return np.broadcast_to(self._R, (m, d, d))
        R = np.asarray(cov, dtype=np.float64)
        if R.shape != (m, d, d):
            raise ValueError(f"Tracker.update: measurement_cov has shape {R.shape}, expected {(m, d, d)}")
        if not np.isfinite(R).all() or (np.linalg.eigvalsh(0.5 * (R + R.transpose(0, 2, 1))) <= 0).any():
            raise ValueError("Tracker.update: measurement_cov is not finite symmetric positive definite")
        return R

    def _assign(self, d2: np.ndarray, confirmed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gated global assignment, confirmed tracks first, then tentative ones on what is left.

        Giving confirmed tracks the first pick keeps a newborn tentative track, whose large velocity
        covariance makes its Mahalanobis distances small, from taking an established track's
        measurements. Returns (track rows, measurement columns) of the pairs inside the gate.
        """
        gated = np.where(d2 <= self._gate, d2, _GATED_OUT_COST)
        free = np.ones(d2.shape[1], bool)
        all_rows, all_cols = [], []
        for group in (np.flatnonzero(confirmed), np.flatnonzero(~confirmed)):
            columns = np.flatnonzero(free)
            if group.size == 0 or columns.size == 0:
                continue
            r, c = linear_sum_assignment(gated[np.ix_(group, columns)])
            rows, cols = group[r], columns[c]
            inside = d2[rows, cols] <= self._gate
            rows, cols = rows[inside], cols[inside]
            free[cols] = False
            all_rows.append(rows)
            all_cols.append(cols)
        if not all_rows:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(all_rows), np.concatenate(all_cols)

    def _bookkeep(
        self, X: np.ndarray, P: np.ndarray, track_meas: np.ndarray, cluster_index: np.ndarray, t: float
    ) -> None:
        """Store the posteriors, count hits and misses, confirm (M of N) and delete."""
        s = self.settings
        alive: list[Track] = []
        for i, track in enumerate(self._tracks):
            track.state, track.covariance, track.t = X[i], P[i], t
            track.age += 1
            j = int(track_meas[i])
            if j >= 0:
                track.hits += 1
                track.misses = 0
                track.last_update_t = t
                track.associations.append(int(cluster_index[j]))
            else:
                track.misses += 1
                track.associations.append(-1)
            track.history.append((t, *X[i].tolist()))
            if not track.confirmed:
                if track.hits >= s.birth_hits:
                    track.confirmed = True
                elif track.hits + (s.birth_window - track.age) < s.birth_hits:
                    continue  # can no longer reach M hits in its first N updates: deleted
            elif track.misses >= s.max_misses:
                self.archive.append(track)
                continue
            alive.append(track)
        self._tracks = alive

    def _birth(self, z: np.ndarray, cluster: int, t: float, R: np.ndarray) -> None:
        state = np.concatenate([z, np.zeros(self._dim)])
        covariance = self._P0.copy()
        covariance[: self._dim, : self._dim] = R
        track = Track(
            id=self._next_id,
            state=state,
            covariance=covariance,
            confirmed=self.settings.birth_hits <= 1,
            hits=1,
            misses=0,
            age=1,
            t=t,
            last_update_t=t,
            history=[(t, *state.tolist())],
            associations=[cluster],
        )
        self._next_id += 1
        self._tracks.append(track)
