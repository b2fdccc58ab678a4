"""`trainer=ddp`: the camera-labeled radar job in two CPU processes (gloo) gives every test window once, and
leaves only the first process's files; DDP inside a local multirun is refused before any work."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SMOKE = ["+exp=har_indoor", "+debug=fast", "sessions.count=3", "sim.duration_s=4", "windows.stride=4",
         "logger=csv", "workers=1"]  # fmt: skip
DDP = ["trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2", "trainer.sync_batchnorm=false"]


def run(*args: str, script: bool = False) -> subprocess.CompletedProcess:
    """`python -m radteach train ARGS`, or the installed `radteach` script (Lightning restarts each the same way)."""
    program = [str(Path(sys.executable).with_name("radteach"))] if script else [sys.executable, "-m", "radteach"]
    return subprocess.run([*program, "train", *args], capture_output=True, text=True, timeout=900)


def windows_per_class(metrics: dict[str, float], student: str) -> dict[str, float]:
    """Test windows of each true class: the confusion matrix's row sums."""
    rows: dict[str, float] = {}
    for key, count in metrics.items():
        if key.startswith(f"{student}/test/confusion/"):
            true = key.split("/")[3]
            rows[true] = rows.get(true, 0.0) + count
    return rows


@pytest.mark.slow
def test_ddp_tests_every_window_once_and_writes_only_the_first_process_files(tmp_path):
    cache = f"cache_dir={tmp_path / 'cache'}"
    alone = run(*SMOKE, cache, f"out={tmp_path / 'alone'}")
    assert alone.returncode == 0, alone.stderr[-2000:]
    ddp = run(*SMOKE, *DDP, cache, f"out={tmp_path / 'ddp'}")
    assert ddp.returncode == 0, ddp.stderr[-2000:]
    one = json.loads((tmp_path / "alone" / "metrics.json").read_text())
    two = json.loads((tmp_path / "ddp" / "metrics.json").read_text())
    for student in ("radar", "radar_gt"):
        counts = windows_per_class(one, student)
        # an odd number of windows: a sampler that evens out the two shares would test one of them twice
        assert sum(counts.values()) % 2 == 1
        assert windows_per_class(two, student) == counts
    assert two["camera/test/acc"] == one["camera/test/acc"]  # the teacher's figure does not depend on the trainer
    assert ddp.stdout.count("test/radar_acc") == 1  # the further process prints no table of its own
    files = {run: {str(f.relative_to(tmp_path / run)) for f in (tmp_path / run).rglob("*")} for run in ("alone", "ddp")}
    # the same files as one process writes (its private folder is gone), and Lightning's log of the further process
    assert files["ddp"] - files["alone"] == {"train_ddp_process_1.log"} and files["alone"] <= files["ddp"]


def test_ddp_inside_a_local_multirun_is_refused_before_any_work(tmp_path):
    done = run("+exp=env_sweep", *DDP, f"cache_dir={tmp_path / 'cache'}", f"hydra.sweep.dir={tmp_path / 'sweep'}",
               "hydra.sweeper.params.sweep_case=outdoor_near", "hydra.sweeper.params.seed=0")  # fmt: skip
    assert done.returncode == 2
    assert "radteach: error: trainer.strategy is ddp in a multirun on this machine" in done.stderr
    assert not (tmp_path / "cache").exists()


@pytest.mark.slow
def test_fusion_det_trains_both_detectors_in_two_ddp_processes_started_by_the_installed_script(tmp_path):
    done = run("+exp=fusion_det", "+debug=fast", "fusion_det.envs=[indoor_normal]", "fusion_det.sessions.train=1",
               "fusion_det.sessions.val=1", "fusion_det.sessions.test=1", "fusion_det.sessions.first_seed=9800",
               "fusion_det.frame_stride=4", "fusion_det.batch_size=2", "sim.duration_s=2", "sim.num_people=1",
               "trainer.limit_train_batches=2", "trainer.limit_test_batches=null", "logger=csv", "workers=1", *DDP,
               f"cache_dir={tmp_path / 'cache'}", f"out={tmp_path / 'run'}", script=True)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    for student in ("yolox", "rv_yolox"):
        assert -1.0 <= metrics[f"{student}/test/AP50"] <= 1.0
    assert not list((tmp_path / "run").glob(".rank*"))


def test_ddp_on_cpus_with_synchronised_batchnorm_is_refused_before_any_work(tmp_path):
    done = run(*SMOKE, "trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2", f"cache_dir={tmp_path / 'c'}",
               f"out={tmp_path / 'run'}")  # fmt: skip
    assert done.returncode == 2 and "radteach: error: trainer.sync_batchnorm is true on CPUs" in done.stderr
    assert not (tmp_path / "c").exists()
