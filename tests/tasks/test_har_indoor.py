"""The camera-labeled radar experiment: session splits, and the whole job in a tiny smoke mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from radteach.config import compose
from radteach.errors import ConfigError
from radteach.tasks.har_indoor import split_sessions, train_envs
from radteach.tasks.train import train

KEYS = (
    "test/camera_acc",
    "test/radar_acc",
    "test/radar_gt_acc",
    "test/similarity",
    "camera/test/f1/walking",
    "radar/test/f1/walking",
    "label/assoc_precision",
    "label/assoc_recall",
    "label/label_acc",
    "label/coverage",
    "label_paper/label_acc",
)


def test_split_is_by_session_disjoint_and_60_20_20():
    train_i, val_i, test_i = split_sessions(10, [0.6, 0.2, 0.2], seed=0)
    assert (len(train_i), len(val_i), len(test_i)) == (6, 2, 2)
    assert sorted(np.concatenate([train_i, val_i, test_i]).tolist()) == list(range(10))
    other = split_sessions(10, [0.6, 0.2, 0.2], seed=1)
    assert any(not np.array_equal(a, b) for a, b in zip((train_i, val_i, test_i), other, strict=True))
    assert all(len(part) >= 1 for part in split_sessions(3, [0.6, 0.2, 0.2], seed=0))
    with pytest.raises(ConfigError, match="sessions.count"):
        split_sessions(2, [0.6, 0.2, 0.2], seed=0)


def smoke(tmp_path, *overrides: str):
    return compose(
        "train",
        [
            "+exp=har_indoor",
            "+debug=fast",
            "sessions.count=3",
            "sim.duration_s=4",
            f"cache_dir={tmp_path / 'cache'}",
            f"out={tmp_path / 'run'}",
            "logger=csv",
            "workers=1",
            *overrides,
        ],
    )


@pytest.mark.slow
def test_har_indoor_runs_end_to_end_in_smoke_mode(tmp_path):
    metrics = train(smoke(tmp_path, "learning_curve=[1]", "system.target=soft"))
    for key in KEYS:
        assert key in metrics and 0.0 <= metrics[key] <= 1.0, key
    assert metrics["test/similarity"] == pytest.approx(1 - abs(metrics["test/camera_acc"] - metrics["test/radar_acc"]))
    assert metrics["test/radar_minus_camera"] == pytest.approx(metrics["test/radar_acc"] - metrics["test/camera_acc"])
    for who in ("camera", "radar", "radar_gt"):  # the confusion counts give the accuracy
        counts = {k: v for k, v in metrics.items() if k.startswith(f"{who}/test/confusion/")}
        right = sum(v for k, v in counts.items() if k.split("/")[3] == k.split("/")[4])
        assert len(counts) == 16 and right / sum(counts.values()) == pytest.approx(metrics[f"{who}/test/acc"])
    saved = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert saved["sessions/train"] + saved["sessions/val"] + saved["sessions/test"] == 3
    assert (tmp_path / "run" / "confusion_radar_test.png").is_file()
    assert len(list((tmp_path / "cache" / "prepared").iterdir())) == 3
    assert 0.0 <= metrics["curve/1/test/acc"] <= 1.0
    assert (tmp_path / "run" / "learning_curve.png").is_file()


@pytest.mark.slow
def test_train_env_takes_training_sessions_from_the_other_environments(tmp_path):
    metrics = train(smoke(tmp_path, "env=indoor_lowlight", "sessions.train_env=[indoor_normal,outdoor_near]"))
    assert 0.0 <= metrics["test/radar_acc"] <= 1.0
    assert (metrics["sessions/train"], metrics["sessions/val"], metrics["sessions/test"]) == (2, 2, 1)
    prepared = sorted(p.name.split("_seed")[0] for p in (tmp_path / "cache" / "prepared").iterdir())
    # all 3 dark sessions (the test one is used, the teacher's metrics need them) + each env's train and val
    assert prepared == ["indoor_lowlight"] * 3 + ["indoor_normal"] * 2 + ["outdoor_near"] * 2


def test_train_env_is_a_name_or_a_list_of_names():
    assert train_envs(None) == [] and train_envs("indoor_normal") == ["indoor_normal"]
    assert train_envs(["indoor_normal", "outdoor_near"]) == ["indoor_normal", "outdoor_near"]
    with pytest.raises(ConfigError, match="sessions.train_env"):
        train_envs([])


@pytest.mark.parametrize(
    "override, message",
    [
        ("sessions.count=abc", "sessions.count: Value 'abc' of type 'str' could not be converted to Integer"),
        ("sessions.split=[0.5,0.5]", r"sessions.split is \[0.5, 0.5\], expected 3 fractions"),
        ("sessions.split=[0.6,0.3,0.2]", "summing to 1"),
        ("+sessions.colour=3", "sessions.colour: Key 'colour' not in 'SessionSettings'"),
        ("label.assign=greedy", r"label.assign is 'greedy', expected one of \['hungarian', 'paper'\]"),
        ("radar.cfar.pfa=abc", "radar.cfar.pfa: Value 'abc' of type 'str' could not be converted to Float"),
        ("teacher.tracker.process_noise=x", "teacher.tracker.process_noise: Value 'x'"),
    ],
)
def test_bad_settings_are_refused_before_any_simulation(tmp_path, override, message):
    with pytest.raises(ConfigError, match=message):
        train(smoke(tmp_path, override))
    assert not (tmp_path / "cache").exists()


def test_learning_curve_larger_than_the_training_sessions_is_refused_before_any_work(tmp_path):
    with pytest.raises(ConfigError, match=r"learning_curve is \[1, 9\], expected sizes in 1 .. 6"):
        train(smoke(tmp_path, "sessions.count=10", "learning_curve=[1,9]"))
    assert not (tmp_path / "cache").exists()


def run_env_sweep_smoke(tmp_path, *overrides: str):
    """`train +exp=env_sweep` in smoke mode in a subprocess; returns the sweep folder."""
    import subprocess
    import sys

    sweep = tmp_path / "sweep"
    cmd = [
        sys.executable,
        "-m",
        "radteach",
        "train",
        "+exp=env_sweep",
        "+debug=fast",
        "sessions.count=3",
        "sim.duration_s=3",
        f"cache_dir={tmp_path / 'cache'}",
        "logger=csv",
        "workers=1",
        f"hydra.sweep.dir={sweep}",
        *overrides,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return sweep


@pytest.mark.slow
def test_env_sweep_multirun_smoke_writes_the_table(tmp_path):
    sweep = run_env_sweep_smoke(
        tmp_path, "hydra.sweeper.params.sweep_case='outdoor_near,cross_env'", "hydra.sweeper.params.seed=0"
    )
    table = (sweep / "paper_tables.md").read_text()
    assert "| outdoor_near | 1 |" in table
    assert "| indoor_lowlight, trained on indoor_normal + outdoor_near + outdoor_far | 1 |" in table
    assert (sweep / "figure8.png").is_file()


@pytest.mark.slow
def test_env_sweep_through_the_submitit_launcher_shares_one_cache_between_parallel_jobs(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    # Two seeds of one environment run at once (submitit's local executor: one process a job), so both
    # jobs simulate and prepare the same three sessions into the same cache at the same time.
    sweep = run_env_sweep_smoke(
        tmp_path,
        "hydra/launcher=submitit_local",
        "hydra.launcher.timeout_min=15",
        "hydra.sweeper.params.sweep_case=indoor_normal",
        "hydra.sweeper.params.seed='0,1'",
    )
    assert "| indoor_normal | 2 |" in (sweep / "paper_tables.md").read_text()
    assert all((sweep / job / "metrics.json").is_file() for job in ("0", "1"))
    cache = tmp_path / "cache"
    assert len(list(cache.glob("indoor_normal_seed*"))) == 3
    assert len(list((cache / "prepared").iterdir())) == 3
    assert not list(cache.rglob(".partial-*"))  # the job that lost a race to publish removed its copy


def test_prepare_key_leaves_out_later_options_at_their_neutral_value_only(tmp_path):
    from radteach.tasks.prepare_sessions import prepare_key

    cfg = {"radar": {"window": "hann"}, "teacher": {}, "label": {"window": 15}}
    session = tmp_path / "indoor_normal_seed0_abc"
    before = prepare_key(session, cfg)  # a config from before label.extend_s existed
    off = {**cfg, "label": {"window": 15, "extend_s": 0.0}}
    on = {**cfg, "label": {"window": 15, "extend_s": 1.0}}
    assert prepare_key(session, off) == before
    assert prepare_key(session, on) != before
    assert prepare_key(session, {**cfg, "label": {"window": 16}}) != before
