"""Which radar cues tell the activities apart? A gradient-boosting probe on hand-made window features.

Reads the prepared sessions `train +exp=har_indoor` leaves in ``<cache_dir>/prepared`` (one per seed of
``env``, the first ``count`` seeds), splits them as `har_indoor` does (by session, 60/20/20, seed 0), and
fits ``HistGradientBoostingClassifier`` on the windows' features with ground-truth labels, once with all
features and once without each group (experiments/paper_tables.md).

    python experiments/radar_feature_probe.py ~/.cache/radteach/prepared [indoor_normal] [20]
"""

from __future__ import annotations

import re
import sys
import warnings
from pathlib import Path

import numpy as np
from sklearn.ensemble import HistGradientBoostingClassifier

from radteach.data.labeled import LabeledWindows
from radteach.tasks.har_indoor import load_prepared, split_sessions

ROW = ["speed", "count", "z_mean", "z_max", "z_min", "z_std", "absv_mean", "v_std", "absv_max", "snr", "r"]
GROUPS = {"speed": ["speed"], "heights": ["z_mean", "z_max", "z_min", "z_std"], "micro-Doppler": [],
          "point Doppler": ["absv_mean", "v_std", "absv_max"]}  # fmt: skip


def row_features(frames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per track-frame row: `ROW` (NaN where the row has no points), micro-Doppler power above the
    median per velocity bin [N, F], and |velocity| of the bins [F]."""
    out = np.full((len(frames.t), len(ROW)), np.nan)
    out[:, 0], out[:, 1] = np.hypot(frames.vx, frames.vy), frames.num_points
    for r in np.flatnonzero(frames.num_points > 0):
        p = frames.points[frames.point_start[r] : frames.point_start[r] + frames.num_points[r]]
        z, v = p[:, 2], p[:, 3]
        out[r, 2:] = [z.mean(), z.max(), z.min(), z.std(), np.abs(v).mean(), v.std(), np.abs(v).max(),
                      p[:, 4].mean(), np.hypot(p[:, 0], p[:, 1]).mean()]  # fmt: skip
    power = 10 ** (frames.spec.astype(np.float32) / 10)
    power = np.clip(power - np.median(power, axis=-1, keepdims=True), 0, None).sum(axis=1)
    return out, power, np.abs(frames.spec_velocity)


def window_features(folders: list[Path]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    ds = LabeledWindows([load_prepared(f, True) for f in folders], window=20, stride=5, inputs=("points",), norm="none")
    rows_of = [row_features(s.frames) for s in ds.sessions]
    names = [f"{stat}({n})" for stat in ("mean", "std", "max", "min") for n in ROW]
    names += ["speed(centre)", "z_mean(rise)", "z_max(rise)", "mD_q50", "mD_q75", "mD_q90", "mD_q97"]
    names += ["mD_bw_mean", "mD_bw_std", "mD_bw_max"]
    X = []
    for i in range(len(ds)):
        per, power, vel = rows_of[int(ds.index[i, 0])]
        rows = ds.rows(i)
        per, e, h = per[rows], power[rows], len(rows) // 2
        total, order = e.sum(axis=0), np.argsort(vel)
        cdf = np.cumsum(total[order]) / max(total.sum(), 1e-9)
        quantiles = [vel[order][min(np.searchsorted(cdf, q), len(vel) - 1)] for q in (0.5, 0.75, 0.9, 0.97)]
        bandwidth = (e * vel).sum(axis=1) / np.maximum(e.sum(axis=1), 1e-9)
        with warnings.catch_warnings():  # all-NaN columns where a window has no points: NaN, as HGB takes
            warnings.simplefilter("ignore")
            f = [*np.nanmean(per, 0), *np.nanstd(per, 0), *np.nanmax(per, 0), *np.nanmin(per, 0), per[h, 0]]
            f += [np.nanmean(per[h:, 2]) - np.nanmean(per[:h, 2]), np.nanmean(per[h:, 3]) - np.nanmean(per[:h, 3])]
        X.append(f + quantiles + [bandwidth.mean(), bandwidth.std(), bandwidth.max()])
    return np.array(X, dtype=float), ds.labels.copy(), names


def main(root: Path, env: str = "indoor_normal", count: int = 20) -> None:
    by_seed: dict[int, Path] = {}
    for folder in sorted(root.glob(f"{env}_seed*")):
        by_seed.setdefault(int(re.search(r"seed(\d+)_", folder.name).group(1)), folder)
    seeds = sorted(by_seed)[:count]
    parts = split_sessions(len(seeds), [0.6, 0.2, 0.2], 0)
    (Xtr, ytr, names), (Xva, yva, _), (Xte, yte, _) = (window_features([by_seed[seeds[i]] for i in p]) for p in parts)
    print(f"windows train {len(ytr)} val {len(yva)} test {len(yte)}")
    for drop, keys in [("nothing", []), *GROUPS.items()]:
        keep = [j for j, n in enumerate(names) if not any(f"({k})" in n or n.startswith(f"{k}(") for k in keys)]
        if drop == "micro-Doppler":
            keep = [j for j in keep if not names[j].startswith("mD_")]
        clf = HistGradientBoostingClassifier(max_iter=200, learning_rate=0.05, class_weight="balanced", random_state=0)
        clf.fit(Xtr[:, keep], ytr)
        val, test = (clf.predict(Xva[:, keep]) == yva).mean(), (clf.predict(Xte[:, keep]) == yte).mean()
        print(f"without {drop:14s} val {val:.3f} test {test:.3f}")


if __name__ == "__main__":
    main(Path(sys.argv[1]).expanduser(), *sys.argv[2:3], *(int(a) for a in sys.argv[3:4]))
