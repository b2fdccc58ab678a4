"""The environment sweep's table and bar chart (the seed paper's Table 4 and Figure 8).

`SweepTable` is a Hydra callback: when a ``--multirun`` ends it reads every job's ``metrics.json``
and ``config.yaml`` in the sweep folder and writes ``paper_tables.md`` (environment × camera,
camera-trained radar, ground-truth-trained radar, similarity; mean ± std over the seeds, beside the
paper's figures) and ``figure8.png``. `sweep_table(folder)` does the same for a finished sweep.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

COLUMNS = (
    ("test/camera_acc", "camera"),
    ("test/radar_acc", "radar (camera-trained)"),
    ("test/radar_gt_acc", "radar (ground-truth-trained)"),
    ("test/similarity", "similarity"),
)
# What the seed paper reports (Table 4 / Figure 8), for comparison only; never used in a computation.
PAPER = {
    "indoor_normal": "similarity 97.69 %, radar below camera",
    "outdoor_near": "similarity 99.55 %, radar above camera",
    "outdoor_far": "similarity 92.34 %, radar 7.66 points below camera",
    "indoor_lowlight": "radar 56.84 points above camera",
}


def row_name(cfg: DictConfig) -> str:
    """The table row of a job: its test environment, and where it trained when that is several environments."""
    fit = cfg.get("sessions", {}).get("train_env")
    if fit is None or isinstance(fit, str):
        return str(cfg.env.name)
    return f"{cfg.env.name}, trained on {' + '.join(str(e) for e in fit)}"


def collect(folder: Path) -> dict[str, list[dict[str, float]]]:
    """Table row (`row_name`) → the metrics of each of its jobs under ``folder``."""
    runs: dict[str, list[dict[str, float]]] = {}
    def job_order(path: Path) -> tuple[int, str]:  # Hydra's job folders 0, 1, ..., 10 in number order
        name = path.parent.name
        return (int(name), name) if name.isdigit() else (1 << 30, name)

    for metrics_file in sorted(Path(folder).glob("*/metrics.json"), key=job_order):
        cfg = OmegaConf.load(metrics_file.parent / "config.yaml")
        runs.setdefault(row_name(cfg), []).append(json.loads(metrics_file.read_text()))
    return runs


def sweep_table(folder: str | Path) -> str:
    """Write ``paper_tables.md`` and ``figure8.png`` into ``folder``; return the markdown table."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    runs = collect(folder)
    lines = [
        "| environment | seeds | " + " | ".join(name for _, name in COLUMNS) + " | paper |",
        "|---|---|" + "---|" * len(COLUMNS) + "---|",
    ]
    means = {}
    for env, jobs in runs.items():
        cells, means[env] = [], []
        for key, _ in COLUMNS:
            values = np.array([j[key] for j in jobs if key in j])
            mean, std = (float(values.mean()), float(values.std())) if values.size else (float("nan"), 0.0)
            means[env].append((mean, std))
            cells.append(f"{100 * mean:.1f} ± {100 * std:.1f}")
        lines.append(f"| {env} | {len(jobs)} | " + " | ".join(cells) + f" | {PAPER.get(env, '')} |")
    table = "\n".join(lines)
    (folder / "paper_tables.md").write_text(
        f"# Environment sweep ({folder})\n\nAccuracy in %, mean ± std over seeds.\n\n{table}\n"
    )
    if means:
        fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
        envs = list(means)
        width = 0.8 / 3
        for k in range(3):
            m = [means[e][k][0] for e in envs]
            s = [means[e][k][1] for e in envs]
            ax.bar(np.arange(len(envs)) + (k - 1) * width, m, width, yerr=s, label=COLUMNS[k][1], capsize=3)
        ax.set_xticks(np.arange(len(envs)), [e.replace(", trained on ", "\n← ") for e in envs], fontsize=8)
        ax.set_ylabel("test accuracy")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=8, loc="lower left")
        ax.set_title("camera teacher vs camera-trained radar per environment")
        fig.savefig(folder / "figure8.png", dpi=110)
        plt.close(fig)
    return table


class SweepTable(Callback):
    """Hydra callback: `sweep_table` of the sweep folder when the multirun ends."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        print(sweep_table(Path(config.hydra.sweep.dir)))
