"""The `train` task: the RadHAR experiment in smoke mode, every trainer/logger/callbacks option,
determinism, overfitting a batch, and the CLI's error policy."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra.utils import instantiate
from radhar_files import ACTIVITIES, write_root
from student_configs import classifier_configs

from radteach.config import compose
from radteach.tasks.train import train

CONF = Path(__file__).parents[2] / "conf"


@pytest.fixture(scope="module")
def roots(tmp_path_factory):
    base = tmp_path_factory.mktemp("radhar")
    train_root = write_root(base / "train", files_per_activity=3, frames=90, seed=0)
    test_root = write_root(base / "test", files_per_activity=1, frames=90, seed=1)
    return train_root, test_root, base / "cache"


def compose_train(roots, out: Path, *overrides: str):
    train_root, test_root, cache = roots
    return compose("train", ["+exp=radhar", "+debug=fast", f"data.train_root={train_root}",
                             f"data.test_root={test_root}", f"data.cache_dir={cache}", f"out={out}",
                             "logger=csv", *overrides])


def test_radhar_experiment_smoke(roots, tmp_path):
    metrics = train(compose_train(roots, tmp_path / "run"))  # the experiment as written, baselines included
    saved = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert saved == pytest.approx(metrics, nan_ok=True)
    keys = ["test/acc", "test/file_acc", *[f"test/f1/{a}" for a in ACTIVITIES],
            *[f"baseline/{b}/test_acc" for b in ("hgb", "svm", "mlp", "cnn_bilstm")],
            "validated/ensemble/weight", "validated/ensemble/val_acc",
            "ensemble/weight", "ensemble/test_acc", "ensemble/test_file_acc"]
    for key in keys:
        assert key in metrics and 0.0 <= metrics[key] <= 1.0, key
    assert metrics["ensemble/weight"] == metrics["validated/ensemble/weight"]  # chosen on validation, then applied
    assert not any(k.startswith(("validated/test/", "refit/0/test/")) for k in metrics)  # tested once, as the mean
    assert metrics["train/seconds"] == metrics["refit/0/train/seconds"] + metrics["refit/1/train/seconds"]
    assert (tmp_path / "run" / "confusion_test.png").is_file()
    assert (tmp_path / "run" / "config.yaml").is_file()


def test_without_refit_the_validated_fit_is_the_one_tested(roots, tmp_path):
    metrics = train(compose_train(roots, tmp_path / "run", "refit=0", "baselines=[]"))
    for key in ("test/acc", "ensemble/weight", "ensemble/val_acc", "ensemble/test_acc"):
        assert key in metrics and 0.0 <= metrics[key] <= 1.0, key
    assert not any(k.startswith("validated/") for k in metrics)


def test_refit_trains_on_the_validation_files_too_without_callbacks_watching_validation(roots, tmp_path):
    from radteach.tasks.train import refit_config

    cfg = compose_train(roots, tmp_path)
    validated, refit = instantiate(cfg.data), instantiate(refit_config(cfg).data)
    validated.setup("fit")
    refit.setup("fit")
    names = lambda recs: sorted(str(r.path) for r in recs)  # noqa: E731
    assert validated.val_recordings and not refit.val_recordings
    assert names(refit.train_recordings) == names(validated.train_recordings + validated.val_recordings)
    watching = [c for c in (refit_config(cfg).callbacks or {}).values() if "monitor" in c]
    assert not watching and refit_config(cfg).trainer.max_epochs == cfg.trainer.max_epochs


def _reads_points_only(path: Path) -> bool:
    from omegaconf import OmegaConf

    model = instantiate(OmegaConf.load(path), num_classes=2, in_features=5)
    return set(model.input_spec.shapes) <= {"points", "mask"}


# RadHAR has point clouds only; the range-Doppler / micro-Doppler students train in the labeled-radar experiments.
@pytest.mark.parametrize("student", sorted(p.stem for p in classifier_configs() if _reads_points_only(p)))
def test_every_student_trains_in_smoke_mode(roots, tmp_path, student):
    metrics = train(compose_train(roots, tmp_path / student, f"student={student}", "baselines=[]", "refit=0"))
    assert 0.0 <= metrics["test/acc"] <= 1.0


def test_same_seed_same_result(roots, tmp_path):
    a = train(compose_train(roots, tmp_path / "a", "baselines=[]", "seed=3"))
    b = train(compose_train(roots, tmp_path / "b", "baselines=[]", "seed=3"))
    assert a["test/acc"] == b["test/acc"] and a["test/loss"] == b["test/loss"]


def test_a_fit_does_not_depend_on_what_ran_before_it(roots, tmp_path):
    from radteach.tasks.train import fit_and_test

    cfg = compose_train(roots, tmp_path, "baselines=[]", "seed=3")
    results = []
    for draws in (0, 1000):
        torch.rand(draws)  # another fit (or anything else) used the global generators before this one
        datamodule = instantiate(cfg.data)
        results.append(fit_and_test(cfg, datamodule, tmp_path / f"after_{draws}"))
    assert results[0]["test/acc"] == results[1]["test/acc"] and results[0]["test/loss"] == results[1]["test/loss"]


def test_overfitting_two_batches(roots, tmp_path):
    train_root, test_root, cache = roots
    cfg = compose("train", ["+exp=radhar", "+debug=overfit", f"data.train_root={train_root}",
                            f"data.test_root={test_root}", f"data.cache_dir={cache}", f"out={tmp_path}",
                            "logger=csv", "baselines=[]", "refit=0", "data.batch_size=8", "trainer.max_epochs=25",
                            "optimizer.lr=0.005", "trainer.limit_val_batches=1", "trainer.limit_test_batches=1",
                            "student=point_cnn"])
    metrics = train(cfg)
    assert metrics["train/loss"] < 0.2


@pytest.mark.parametrize("group, option", [("trainer", "cpu"), ("trainer", "ddp"), ("logger", "tensorboard"),
                                           ("logger", "csv"), ("callbacks", "default"), ("callbacks", "none")])
def test_every_option_instantiates(tmp_path, group, option):
    cfg = compose("train", [f"{group}={option}", "data.train_root=unused"])
    node = cfg[group]
    if group == "logger":
        assert instantiate(node, save_dir=str(tmp_path)) is not None
    elif group == "callbacks":
        assert all(instantiate(c) is not None for c in node.values())
    else:
        assert instantiate(node) is not None


@pytest.mark.gpu
def test_gpu_trainer_instantiates():
    if not torch.cuda.is_available():
        pytest.skip("no CUDA device: the gpu trainer option needs one")
    cfg = compose("train", ["trainer=gpu", "data.train_root=unused"])
    assert instantiate(cfg.trainer).accelerator is not None


def test_cli_errors_are_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "radteach", "train", "+exp=radhar",
                           f"data.train_root={tmp_path / 'missing'}", f"out={tmp_path / 'o'}"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("radteach: error: ") and "missing" in lines[-1]


@pytest.mark.parametrize("value", [-1, 1.5, "two"])
def test_a_bad_refit_count_is_a_config_error(roots, tmp_path, value):
    from radteach.errors import ConfigError
    from radteach.tasks.train import refit_count

    cfg = compose_train(roots, tmp_path)
    cfg.refit = value
    with pytest.raises(ConfigError, match="refit is"):
        refit_count(cfg)
