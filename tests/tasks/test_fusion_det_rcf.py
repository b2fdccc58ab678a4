"""The fusion detection experiment with the Faster R-CNN family in smoke mode: faster_rcnn and rcf get the same
metrics.json keys as yolox / rv_yolox, per environment, and the radar clusters' boxes are counted."""

from __future__ import annotations

import pytest
from test_fusion_det import NAMES, smoke

from radteach.tasks.train import train


def test_faster_rcnn_and_rcf_run_end_to_end_in_smoke_mode(tmp_path):
    metrics = train(smoke(tmp_path, "fusion_det.students=[faster_rcnn,rcf]", "fusion_det.envs=[indoor_lowlight]"))
    for student in ("faster_rcnn", "rcf"):
        for env in ("", "indoor_lowlight/"):
            for name in NAMES:
                value = metrics[f"{student}/test/{env}{name}"]
                assert value == -1 or 0.0 <= value <= 1.0, (student, env, name)
        assert metrics[f"{student}/train/steps"] == 2 and metrics[f"{student}/train/seconds_per_step"] > 0
    assert metrics["rcf/params"] > metrics["faster_rcnn/params"]
    assert metrics["data/train/clusters"] > 0  # radar proposals reached the rcf student
    if metrics["faster_rcnn/test/AP50"] >= 0 and metrics["rcf/test/AP50"] >= 0:
        assert metrics["delta/test/AP50"] == pytest.approx(metrics["rcf/test/AP50"] - metrics["faster_rcnn/test/AP50"])
