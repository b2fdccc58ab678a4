"""train_detector / train_pose in smoke mode on hand-drawn frames: they train, write weights that the
teacher's wrappers load, report metrics, and never overwrite a file."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.camera.detect import SyntheticDetector
from radteach.camera.pose import SyntheticPose
from radteach.camera.train_synthetic import DetectorTrainSettings, PoseTrainSettings, train_detector, train_pose
from radteach.data.teacher_frames import FrameTargets


def drawn(n: int = 6):
    rng = np.random.default_rng(0)
    frames = np.full((n, 240, 320, 3), 200, np.uint8)
    boxes, kps = [], []
    for k in range(n):
        x = int(rng.integers(20, 260))
        frames[k, 60:200, x : x + 40] = 40
        boxes.append([x, 60, x + 40, 200])
        kp = np.zeros((17, 3), np.float32)
        kp[:, 0] = np.linspace(x + 5, x + 35, 17)
        kp[:, 1] = np.linspace(65, 195, 17)
        kp[:, 2] = 2
        kps.append(kp)
    return frames, FrameTargets(np.arange(n), boxes, kps, np.zeros(n, bool))


def test_train_both_in_smoke_mode(tmp_path):
    frames, t = drawn()
    session = np.zeros(len(frames), np.int64)
    det = DetectorTrainSettings(width=8, head_width=16, epochs=1, batch_size=3, num_workers=0)
    m = train_detector(frames, t, tmp_path / "det.pt", det, val=(frames, t), frame_session=session)
    assert m["train/epochs"] == 1 and np.isfinite(m["train/loss"]) and 0 <= m["val/det_ap50"] <= 1
    assert len(SyntheticDetector(weights=str(tmp_path / "det.pt")).detect([frames[0]])) == 1
    pose = PoseTrainSettings(width=8, decoder_width=16, epochs=1, batch_size=3, num_workers=0)
    m = train_pose(frames, t, tmp_path / "pose.pt", pose, val=(frames, t), frame_session=session)
    assert np.isfinite(m["train/loss"]) and 0 <= m["val/pose_pck"] <= 1
    est = SyntheticPose(weights=str(tmp_path / "pose.pt"))
    assert est.margin == pose.margin  # stored in the file's meta
    with pytest.raises(FileExistsError):
        train_pose(frames, t, tmp_path / "pose.pt", pose)
