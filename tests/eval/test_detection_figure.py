"""The detection figure: frames of the darkest group, one panel per detector plus the radar image; the
fusion experiment writes it and redraws it from a finished run's checkpoints."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torch import nn

from radteach.data.fusion_frames import FusionFrames, FusionSession
from radteach.data.radar_image import RadarImager, RadarImageSettings
from radteach.errors import ConfigError
from radteach.eval.detection_figure import darkest_group, detection_figure, pick_frames, save_detection_figure

W, H = 64, 48


def _session(name: str, group: str, level: int, n: int = 5) -> FusionSession:
    imager = RadarImager(
        [[50.0, 0, W / 2], [0, 50.0, H / 2], [0, 0, 1]], np.zeros(5), np.eye(3), np.zeros(3), W, H, RadarImageSettings()
    )
    proj = imager.project(
        np.array([(0.0, 0.0, 3.0, 1.0, 20.0)], dtype=[(f, "f8") for f in ("x", "y", "z", "velocity", "snr_db")])
    )
    box = np.array([[20.0, 10.0, 40.0, 40.0]], np.float32)
    return FusionSession(
        name=name,
        group=group,
        frames=np.full((n, H, W, 3), level, np.uint8),
        camera_frame=np.arange(n) * 2,
        radar=[proj] * n,
        boxes=[box if i % 2 == 0 else box[:0] for i in range(n)],
        labels=[np.zeros(1 if i % 2 == 0 else 0, np.int64) for i in range(n)],
        ignore=[np.zeros(1 if i % 2 == 0 else 0, bool) for i in range(n)],
        imager=imager,
    )


class FixedDetector(nn.Module):
    """Returns one box at a fixed place with a fixed score for every image."""

    def __init__(self, score: float):
        super().__init__()
        self.w = nn.Parameter(torch.zeros(1))
        self.score = score

    def detections(self, batch):
        n = len(batch["image"])
        box = torch.tensor([[22.0, 12.0, 38.0, 38.0]])
        return [{"boxes": box, "scores": torch.tensor([self.score]), "labels": torch.zeros(1, dtype=torch.long)}] * n


def test_the_darkest_group_is_picked_and_only_frames_with_boxes():
    data = FusionFrames([_session("a", "bright", 200), _session("b", "dark", 10)])
    assert darkest_group(data) == "dark"
    group, idx = pick_frames(data, frames=2)
    assert group == "dark" and len(idx) == 2
    assert all(data.index[n][0] == 1 and data.index[n][1] % 2 == 0 for n in idx)
    with pytest.raises(ConfigError, match="not in the data"):
        pick_frames(data, "fog")


def test_figure_has_a_row_per_frame_and_a_panel_per_detector_plus_radar(tmp_path):
    data = FusionFrames([_session("b", "dark", 10)])
    dets = [{"boxes": np.array([[22.0, 12.0, 38.0, 38.0]]), "scores": np.array([0.9])}]
    img = detection_figure(data, [0, 2], {"yolox": dets * 2, "rv_yolox": dets * 2}, gain=10.0)
    assert img.shape == (2 * H + 2, 3 * W, 3) and img.dtype == np.uint8
    with pytest.raises(ConfigError, match="no frames"):
        detection_figure(data, [], {"yolox": []})
    info = save_detection_figure(
        {"cam": FixedDetector(0.9), "fus": FixedDetector(0.1)}, data, tmp_path / "f.png", frames=2, min_score=0.5
    )
    written = cv2.imread(str(tmp_path / "f.png"))
    assert written.shape == (2 * H + 2, 3 * W, 3)
    assert info["group"] == "dark" and info["gain"] == pytest.approx(23.0)
    # the camera panel shows the 0.9 box (red), the fusion panel none of the 0.1 box (below min_score)
    red = (written[..., 2] > 200) & (written[..., 1] < 80) & (written[..., 0] < 80)
    assert red[:H, :W].any() and not red[:H, W : 2 * W].any()


def test_fusion_det_writes_the_figure_and_redraws_it_from_the_checkpoints(tmp_path):
    from fusion_folder_example import make_folder

    from radteach.config import compose
    from radteach.tasks.fusion_det import figure_from_run
    from radteach.tasks.train import train

    dirs = {s: make_folder(tmp_path / f"site_{s}", labels="yolo") for s in ("train", "val", "test")}
    run = tmp_path / "run"
    cfg = compose(
        "train",
        [
            "+exp=fusion_det",
            "fusion_det.folders={" + ", ".join(f"{s}: [{d}]" for s, d in dirs.items()) + "}",
            "fusion_det.batch_size=2",
            "fusion_det.students=[yolox,rv_yolox]",
            "fusion_det.figure.frames=2",
            "fusion_det.figure.min_score=0.0",
            "trainer.max_epochs=1",
            "callbacks.progress=null",
            f"out={run}",
            "logger=csv",
            "threads=1",
        ],
    )
    train(cfg)
    first = cv2.imread(str(run / "detections.png"))
    assert first is not None and first.shape[1] == 3 * W  # two detectors and the radar image
    Path(run / "detections.png").unlink()
    figure_from_run(run)
    again = cv2.imread(str(run / "detections.png"))
    assert np.array_equal(first, again)  # the best checkpoints are the weights the run tested


def test_redraw_command_rejects_an_extra_student_without_its_run_and_name(tmp_path):
    """`python -m radteach.tasks.fusion_det RUN LABEL=DIR:STUDENT`: a malformed extra is a one-line error, exit 2."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "radteach.tasks.fusion_det", str(tmp_path), "threads=1"],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert "argument 'threads=1': expected LABEL=OTHER_RUN_DIR:STUDENT" in done.stderr
