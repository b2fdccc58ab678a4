"""The shipped synthetic detector and pose weights on a freshly simulated short session (seed 4711,
never used for training): the person is found with IoU > 0.5 to its truth box and most keypoints
land near the truth."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.camera.detect import SyntheticDetector
from radteach.camera.pose import SyntheticPose
from radteach.config import compose
from radteach.eval.camera_truth import camera_truth
from radteach.eval.teacher_metrics import box_iou, pose_pck
from radteach.io.session import load_ground_truth, load_session
from radteach.models.weights import PACKAGE_WEIGHTS
from radteach.tasks.simulate import simulate

pytestmark = pytest.mark.skipif(
    not (PACKAGE_WEIGHTS / "teacher_detector.pt").is_file() or not (PACKAGE_WEIGHTS / "teacher_pose.pt").is_file(),
    reason="shipped weights radteach/weights/teacher_{detector,pose}.pt missing: train +exp=teacher_synth",
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    out = tmp_path_factory.mktemp("teacher") / "session"
    cfg = compose(
        "simulate",
        [
            f"out={out}",
            "sim.seed=4711",
            "sim.duration_s=2.5",
            "sim.num_people=1",
            "sim.activity_mix.running=0",
            "sim.activity_mix.falling=0",
        ],
    )
    path = simulate(cfg, progress=False)
    session = load_session(path)
    truth = camera_truth(session, load_ground_truth(path))
    frames = [img for _, _, img in session.iter_camera_frames()]
    return frames, truth


def test_shipped_detector_and_pose_find_the_person(rendered):
    frames, truth = rendered
    rows = np.flatnonzero(~truth.ignore)
    assert len(rows) >= 20
    rows = rows[:: max(1, len(rows) // 12)][:12]  # a dozen frames across the session
    images = [frames[truth.frame[r]] for r in rows]
    dets = SyntheticDetector().detect(images)
    kps = SyntheticPose().estimate(images, dets)
    hits, pred, true = 0, [], []
    for r, d, kp in zip(rows, dets, kps, strict=True):
        if not len(d):
            continue
        iou = box_iou(d.boxes, truth.box[r][None])[:, 0]
        best = int(np.argmax(iou))
        if iou[best] > 0.5:
            hits += 1
            pred.append(kp[best])
            true.append(truth.keypoints[r])
    assert hits >= len(rows) - 1
    assert pose_pck(np.array(pred), np.array(true)) > 0.7
