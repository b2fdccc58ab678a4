"""RadHAR: the students of finished `train +exp=radhar` runs, alone and averaged, with and without HGB.

Reads each run folder's ``config.yaml`` and ``checkpoints/best.ckpt`` (the EMA weights of the best
validation epoch, as the run tested them), rebuilds the data module of the first run (all runs must
share data roots and split seed), and scores on the validation windows (by file, the experiment's own
split) and on the test root: window and file-level (majority vote) accuracy of each student, of the
students' mean probabilities, and of that mean averaged with HGB (`radteach.eval.ensemble`, weight
chosen on validation; HGB fitted as the runs fit it, seed of the first run). Training is not repeated.

    python experiments/radhar_seed_ensemble.py /tmp/radhar/runs/a /tmp/radhar/runs/b
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate
from omegaconf import OmegaConf
from threadpoolctl import threadpool_limits

from radteach.data.radhar import RadharWindows, window_feature_matrix
from radteach.eval import baselines
from radteach.eval.ensemble import ensemble_metrics, file_accuracy, window_probs
from radteach.systems.classification import ClassificationSystem


def load_student(run: Path, datamodule) -> torch.nn.Module:
    """The evaluated (EMA) model of run folder ``run``'s best checkpoint."""
    cfg = OmegaConf.load(run / "config.yaml")
    model = instantiate(cfg.student, num_classes=datamodule.num_classes, in_features=datamodule.num_features)
    system = ClassificationSystem(model=model, class_names=datamodule.class_names,
                                  optimizer=instantiate(cfg.optimizer),
                                  **OmegaConf.to_container(cfg.system, resolve=True))
    state = torch.load(run / "checkpoints" / "best.ckpt", map_location="cpu", weights_only=False)["state_dict"]
    system.load_state_dict(state)
    return system.eval_model()


def scores(probs: np.ndarray, labels: np.ndarray, files: list[str]) -> tuple[float, float]:
    pred = probs.argmax(1)
    return float(np.mean(pred == labels)), file_accuracy(pred, labels, files)


def main(runs: list[Path]) -> dict[str, float]:
    cfg = OmegaConf.load(runs[0] / "config.yaml")
    torch.set_num_threads(int(cfg.get("threads") or 1))
    dm = instantiate(cfg.data)
    dm.setup()
    loaders = {"val": (dm.val_recordings, dm.val_dataloader()), "test": (dm.test_recordings, dm.test_dataloader())}
    labels, files, student = {}, {}, {k: [] for k in loaders}
    for split, (recs, _) in loaders.items():
        windows = RadharWindows(recs, length=dm.window, stride=dm.stride)
        files[split] = [str(windows.recordings[r].path) for r in windows.index[:, 0]]
        labels[split] = windows.labels
    out: dict[str, float] = {}
    for run in runs:
        model = load_student(run, dm)
        for split, (_, loader) in loaders.items():
            p, y = window_probs(model, loader)
            if not np.array_equal(y, labels[split]):
                raise RuntimeError(f"{run}: {split} windows differ from the first run's")
            student[split].append(p)
            out[f"{run.name}/{split}_acc"], out[f"{run.name}/{split}_file_acc"] = scores(p, y, files[split])
    mean = {split: np.mean(student[split], axis=0) for split in loaders}
    for split in loaders:
        out[f"mean/{split}_acc"], out[f"mean/{split}_file_acc"] = scores(mean[split], labels[split], files[split])
    hgb = baselines.run("hgb", dm, seed=int(cfg.seed))["model"]
    x_val, _ = window_feature_matrix(RadharWindows(dm.val_recordings, length=dm.window, stride=dm.stride))
    x_test, _ = window_feature_matrix(RadharWindows(dm.test_recordings, length=dm.window, stride=dm.stride))
    with threadpool_limits(limits=1, user_api="openmp"):
        p_hgb = hgb.predict_proba(x_val), hgb.predict_proba(x_test)
    ens = ensemble_metrics((mean["val"], mean["test"]), p_hgb,
                           labels["val"], labels["test"], files["test"])
    out.update({f"mean+hgb/{k.split('/')[1]}": v for k, v in ens.items()})
    return out


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print(json.dumps(main([Path(a) for a in sys.argv[1:]]), indent=2))
