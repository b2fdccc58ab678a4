"""The fusion detection experiment in smoke mode: both students, per-environment COCO metrics, deltas."""

from __future__ import annotations

import json

import pytest

from radteach.config import compose
from radteach.errors import ConfigError
from radteach.tasks.fusion_det import _load_sessions, session_seeds
from radteach.tasks.train import train

NAMES = ("AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100")


def test_split_seeds_are_disjoint_sessions():
    seeds = session_seeds(5, {"train": 3, "val": 1, "test": 2})
    assert seeds == {"train": [5, 6, 7], "val": [8], "test": [9, 10], "empty": []}
    assert session_seeds(5, {"train": 1, "test": 1, "empty": 2})["empty"] == [7, 8]


def smoke(tmp_path, *overrides: str):
    return compose(
        "train",
        [
            "+exp=fusion_det",
            "+debug=fast",
            "fusion_det.envs=[indoor_normal,indoor_lowlight]",
            "fusion_det.sessions.train=1",
            "fusion_det.sessions.val=0",
            "fusion_det.sessions.test=1",
            "fusion_det.sessions.first_seed=9800",
            "fusion_det.frame_stride=4",
            "fusion_det.batch_size=2",
            "sim.duration_s=2",
            "sim.num_people=1",
            "trainer.limit_train_batches=2",
            "trainer.limit_test_batches=null",
            f"cache_dir={tmp_path / 'cache'}",
            f"out={tmp_path / 'run'}",
            "logger=csv",
            "workers=1",
            *overrides,
        ],
    )


def test_fusion_det_runs_end_to_end_in_smoke_mode(tmp_path):
    metrics = train(smoke(tmp_path))
    for student in ("yolox", "rv_yolox"):
        for env in ("", "indoor_normal/", "indoor_lowlight/"):
            for name in NAMES:
                value = metrics[f"{student}/test/{env}{name}"]
                assert value == -1 or 0.0 <= value <= 1.0, (student, env, name)
        assert metrics[f"{student}/train/steps"] == 2 and metrics[f"{student}/train/seconds_per_step"] > 0
    assert metrics["rv_yolox/params"] > metrics["yolox/params"]
    assert metrics["sessions/train"] == metrics["sessions/test"] == 2 and metrics["sessions/val"] == 0
    assert metrics["data/test/frames"] + metrics["data/test/frames_without_radar"] == metrics["data/test/camera_frames"]
    if metrics["yolox/test/AP50"] >= 0 and metrics["rv_yolox/test/AP50"] >= 0:
        assert metrics["delta/test/AP50"] == pytest.approx(metrics["rv_yolox/test/AP50"] - metrics["yolox/test/AP50"])
    saved = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert saved == pytest.approx(metrics)
    tables = (tmp_path / "run" / "fusion_tables.md").read_text()
    assert "### indoor_lowlight" in tables and "### targets (issue 8): yolox vs rv_yolox" in tables
    assert "| RV-YOLOX (waterways, YOLOX-X → RV-YOLOX-X) | AP | 0.649 | 0.734 | +0.085 |" in tables
    assert "(detections.png)" in tables and (tmp_path / "run" / "detections.png").is_file()


def test_empty_scenes_join_the_training_split_without_boxes(tmp_path):
    cfg = smoke(tmp_path, "fusion_det.sessions.empty=1", "fusion_det.envs=[indoor_normal]")
    sessions, _ = _load_sessions(cfg)
    boxes = {s.name: sum(len(b) for b in s.boxes) for s in sessions["train"]}
    assert len(boxes) == 2 and len(sessions["test"]) == 1
    assert boxes.pop(next(n for n in boxes if "seed9802_" in n)) == 0  # seed after the test's 9801: nobody there
    assert list(boxes.values())[0] > 0  # the drawn scene of one person


def test_the_checkpoint_tested_is_chosen_by_validation_ap(tmp_path):
    cfg = smoke(
        tmp_path,
        "fusion_det.sessions.val=1",
        "fusion_det.students=[rv_yolox_ms]",  # (any student: the multi-scale one runs end to end here)
        "fusion_det.envs=[indoor_normal]",
        "callbacks=default",  # +debug=fast turns the callbacks off
        "callbacks.progress=null",
    )
    metrics = train(cfg)
    assert cfg.callbacks.checkpoint.monitor == "val/AP"
    assert -1.0 <= metrics["rv_yolox_ms/val/best_AP"] <= 1.0 and metrics["rv_yolox_ms/val/best_epoch"] == 0.0


def test_a_wrong_radar_setting_is_refused_before_any_simulation(tmp_path):
    with pytest.raises(ConfigError, match="radar.cfar.pfa: Value 'abc'"):
        train(smoke(tmp_path, "radar.cfar.pfa=abc"))
    assert not (tmp_path / "cache").exists()


def test_fusion_det_needs_train_and_test_sessions(tmp_path):
    with pytest.raises(ConfigError, match="fusion_det.sessions"):
        train(smoke(tmp_path, "fusion_det.sessions.test=0"))


def test_a_detector_student_in_a_classification_experiment_is_a_config_error(tmp_path):
    from radteach.tasks.train import fit_and_test

    cfg = compose("train", ["student=yolox", f"out={tmp_path}"])
    with pytest.raises(ConfigError, match="a detector; expected a classifier"):
        fit_and_test(cfg, datamodule=None, out=tmp_path)


def test_fusion_det_trains_on_fusion_folders_of_real_data(tmp_path):
    from fusion_folder_example import make_folder

    train_dir = make_folder(tmp_path / "site_a", labels="yolo")
    test_dir = make_folder(tmp_path / "site_b", labels="yolo")
    cfg = compose(
        "train",
        [
            "+exp=fusion_det",
            "+debug=fast",
            f"fusion_det.folders={{train: [{train_dir}], test: [{test_dir}]}}",
            "fusion_det.batch_size=2",
            "fusion_det.students=[yolox,rv_yolox_learned]",
            f"out={tmp_path / 'run'}",
            "logger=csv",
        ],
    )
    metrics = train(cfg)
    assert metrics["sessions/train"] == metrics["sessions/test"] == 1
    assert metrics["data/train/frames_without_radar"] == 1 and metrics["data/test/boxes_clipped"] == 1
    for student in ("yolox", "rv_yolox_learned"):
        value = metrics[f"{student}/test/site_b/AP50"]
        assert value == -1 or 0.0 <= value <= 1.0


def test_rcf_on_fusion_folders_has_its_micro_doppler_patch_off(tmp_path, capsys):
    from radteach.tasks.fusion_det import _student, doppler_frames

    cfg = compose("train", ["+exp=fusion_det", "fusion_det.students=[faster_rcnn,rcf]", f"out={tmp_path}"])
    assert doppler_frames(cfg) == 8 and _student(cfg, "rcf", 1).doppler_frames == 8
    cfg.fusion_det.folders = {"train": [str(tmp_path)], "test": [str(tmp_path)]}
    assert doppler_frames(cfg) == 0 and _student(cfg, "rcf", 1).doppler_frames == 0
    assert "no range-Doppler maps" in capsys.readouterr().out


def test_teacher_labels_train_on_normal_light_and_test_in_the_dark(tmp_path):
    metrics = train(
        smoke(
            tmp_path,
            "fusion_det.labels=teacher",
            "fusion_det.train_envs=[indoor_normal]",
            "fusion_det.envs=[indoor_lowlight]",
            "fusion_det.students=[yolox]",
            "fusion_det.figure=null",
        )
    )
    assert metrics["sessions/train"] == metrics["sessions/test"] == 1
    assert metrics["labels/train/true_boxes"] > 0  # one person in view for most of the 2 s
    assert metrics["labels/train/teacher_matched"] <= min(
        metrics["labels/train/teacher_boxes"], metrics["labels/train/true_boxes"]
    )
    assert 0.0 <= metrics["labels/train/teacher_recall"] <= 1.0
    assert "yolox/test/indoor_lowlight/AP50" in metrics and "yolox/test/indoor_normal/AP50" not in metrics
    with pytest.raises(ConfigError, match="fusion_det.labels"):
        train(smoke(tmp_path, "fusion_det.labels=camera"))
