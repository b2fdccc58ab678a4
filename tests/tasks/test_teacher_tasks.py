"""The teacher's tasks in smoke mode: evaluate-teacher, train +exp=teacher_synth, and label."""

from __future__ import annotations

import json

import pytest

from radteach.config import compose
from radteach.errors import ConfigError, MissingWeightsError
from radteach.models.weights import load_weights
from radteach.tasks.evaluate_teacher import evaluate_teacher
from radteach.tasks.label import label_session
from radteach.tasks.simulate import simulate
from radteach.tasks.train import train


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher") / "s"
    return simulate(
        compose("simulate", [f"out={out}", "sim.seed=9500", "sim.duration_s=3", "sim.num_people=2"]), progress=False
    )


def test_evaluate_teacher_smoke(tmp_path):
    cfg = compose(
        "evaluate_teacher",
        [
            f"out={tmp_path / 'run'}",
            f"cache_dir={tmp_path / 'cache'}",
            "seeds=[9001]",
            "sim.duration_s=2",
            "workers=1",
            "examples=1",
        ],
    )
    metrics = evaluate_teacher(cfg, progress=False)
    for key in ("teacher/det_ap50", "teacher/pose_pck", "teacher/act_acc", "teacher/coverage"):
        assert 0.0 <= metrics[key] <= 1.0, key
    assert (tmp_path / "run" / "confusion_activity.png").is_file()
    assert (tmp_path / "run" / "example_0.png").is_file()
    assert json.loads((tmp_path / "run" / "metrics.json").read_text()) == pytest.approx(metrics, nan_ok=True)


def _teacher_synth_smoke(tmp_path, run: str, *extra: str) -> dict:
    cfg = compose(
        "train",
        [
            "+exp=teacher_synth",
            f"out={tmp_path / run}",
            f"cache_dir={tmp_path / 'cache'}",
            "workers=1",
            "teacher_synth.envs=[indoor_normal]",
            "teacher_synth.train_sessions_per_env=1",
            "teacher_synth.val_sessions_per_env=1",
            "sim.duration_s=2",
            "+teacher_synth.detector.epochs=1",
            "+teacher_synth.detector.samples_per_epoch=8",
            "++teacher_synth.pose.epochs=1",
            "+teacher_synth.pose.samples_per_epoch=16",
            "+teacher_synth.activity.epochs=1",
            "+teacher_synth.activity.epoch_windows=64",
            "+teacher_synth.activity.workers=0",
            "teacher_synth.kinematic_envs=[indoor_normal]",
            "teacher_synth.kinematic_sessions_per_env=1",
            "teacher_synth.track_sessions_per_env=1",
            *extra,
        ],
    )
    return train(cfg)


@pytest.mark.slow
def test_teacher_synth_smoke_writes_loadable_weights_and_can_reuse_given_networks(tmp_path):
    metrics = _teacher_synth_smoke(tmp_path, "run")
    assert metrics["sessions/train"] == 1
    assert "activity/teacher_track_frames" in metrics  # the teacher ran on its track session (it may find nobody)
    first = tmp_path / "run" / "weights"
    for name in ("teacher_detector", "teacher_pose", "teacher_activity"):
        model, _ = load_weights(first / f"{name}.pt", name, "made by the test")
        assert sum(p.numel() for p in model.parameters()) > 0
    # Given detector and pose weights, only the activity network trains; the given files are copied.
    given = [f"teacher_synth.detector_weights={first / 'teacher_detector.pt'}",
             f"teacher_synth.pose_weights={first / 'teacher_pose.pt'}"]  # fmt: skip
    metrics = _teacher_synth_smoke(tmp_path, "again", *given)
    assert not any(k.startswith(("detector/", "pose/")) for k in metrics)
    for name in ("teacher_detector", "teacher_pose"):
        assert (tmp_path / "again" / "weights" / f"{name}.pt").read_bytes() == (first / f"{name}.pt").read_bytes()
    assert (tmp_path / "again" / "weights" / "teacher_activity.pt").is_file()
    with pytest.raises(MissingWeightsError, match="teacher_synth.pose_weights"):
        _teacher_synth_smoke(tmp_path, "missing", "teacher_synth.pose_weights=no_such_file.pt")


def test_label_task_writes_the_labeled_folder_and_refuses_to_overwrite(session, tmp_path):
    cfg = compose("label_session", [f"session={session}", f"out={tmp_path / 'lab'}"])
    result = label_session(cfg, progress=False)
    for name in (
        "track_frames.npz",
        "camera_tracks.npz",
        "labels.npz",
        "associations.npz",
        "summary.json",
        "association.png",
        "metrics.json",
    ):
        assert (tmp_path / "lab" / name).is_file(), name
    summary = json.loads((tmp_path / "lab" / "summary.json").read_text())
    assert 0 < summary["labeled_rows"] == result["labeled_rows"] <= summary["radar_track_frames"]
    assert (tmp_path / "lab" / "alignment.png").is_file()  # the longest association's alignment
    assert "label/offset_s" not in result
    with pytest.raises(ConfigError, match="not empty"):
        label_session(cfg, progress=False)
    # The simulated clocks agree once session.json's offsets are applied: the residual found is under a camera frame.
    est = tmp_path / "est"
    found = label_session(compose("label_session", [f"session={session}", f"out={est}", "label.estimate_offset=true"]),
                          progress=False)["label/offset_s"]  # fmt: skip
    assert abs(found) < 1 / 15 and json.loads((est / "metrics.json").read_text())["label/offset_s"] == found


def test_all_scenes_teacher_builds_from_its_shipped_weights_and_its_recipe_composes(session):
    from radteach.io.session import load_session
    from radteach.tasks.common import build_teacher

    teacher = build_teacher(compose("evaluate_teacher", ["teacher=all_scenes"]).teacher)
    tracks = teacher.run(load_session(session), stop=10)
    assert tracks.activity_prob.shape[1] == len(tracks.classes)
    recipe = compose("train", ["+exp=teacher_synth_all"]).teacher_synth
    assert list(recipe.envs) == ["indoor_normal", "outdoor_near", "outdoor_far"]
