"""`train +exp=teacher_synth`: train radteach's default camera teacher on simulator renders.

Simulates (or reuses from the cache) training and validation sessions in the normal-light
environments of ``teacher_synth.envs``, then trains the three synthetic networks one after the
other: the person detector (`TinyCenterNet`), the pose network (`TinyPoseNet`) and the activity
network (``teacher_synth.detector_weights`` / ``pose_weights`` give a network instead of training it).
The activity network learns from the people's true poses (rendered and renderless sessions, with
synthetic pose noise) and, where ``teacher_synth.track_sessions_per_env`` > 0, from the detector's and
pose network's own tracks of further rendered sessions they were not trained on, each frame labelled
from the truth of the person its box matches: so it also learns the errors it will see at inference
(bad boxes, poor poses of small distant people, broken and switched tracks). The renders' ground
truth is the training target here, as COCO's annotations are for a pretrained detector; evaluation
sessions (`evaluate-teacher`, seeds from 9000) and the experiments' sessions (seeds from 0) are never
among them. Writes ``weights/teacher_detector.pt``, ``weights/teacher_pose.pt`` and
``weights/teacher_activity.pt`` into the run folder (copy them into ``radteach/weights/`` to make them
the shipped default) and ``metrics.json`` with each network's validation figures.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from radteach.config import config_dir, to_settings
from radteach.tasks.common import simulated_sessions
from radteach.tasks.train import run_folder


def _frames(path, render: bool = True) -> tuple[np.ndarray | None, object, object]:
    """(camera frames [N, H, W, 3] or None when not ``render``, camera truth, session) of a simulated session."""
    from radteach.eval.camera_truth import camera_truth
    from radteach.io.session import load_ground_truth, load_session

    session = load_session(path)
    frames = np.stack([img for _, _, img in session.iter_camera_frames()]) if render else None
    return frames, camera_truth(session, load_ground_truth(session)), session


class _NoActivity:
    """A placeholder activity model: the teacher's tracks are wanted before its activity network exists."""

    def __init__(self, classes: tuple[str, ...]) -> None:
        self.classes = classes

    def classify(self, keypoints: np.ndarray, boxes: np.ndarray, ground: np.ndarray, times: np.ndarray) -> np.ndarray:
        return np.full((len(keypoints), len(self.classes)), 1.0 / len(self.classes), np.float32)


def _track_sequences(cfg: DictConfig, weights: Path) -> list:
    """`sequences_from_tracks` of the new detector and pose network on ``track_sessions_per_env`` rendered
    sessions of each of ``teacher_synth.envs`` (seeds ``first_seed + track_seed_offset + 100 * env index ..``)."""
    from rich.progress import track

    from radteach.camera.activity import CLASSES
    from radteach.camera.detect import SyntheticDetector
    from radteach.camera.pose import SyntheticPose
    from radteach.camera.teacher import Teacher, TeacherSettings
    from radteach.eval.activity_data import sequences_from_tracks

    ts = cfg.teacher_synth
    count = int(ts.track_sessions_per_env)
    if count <= 0:
        return []
    teacher = Teacher(
        SyntheticDetector(weights / "teacher_detector.pt"),
        SyntheticPose(weights / "teacher_pose.pt"),
        _NoActivity(CLASSES),
        TeacherSettings(),
    )
    paths = []
    for i, env_name in enumerate(ts.envs):
        first = int(ts.first_seed) + int(ts.track_seed_offset) + 100 * i
        env = OmegaConf.load(config_dir() / "env" / f"{env_name}.yaml")
        paths += simulated_sessions(cfg, list(range(first, first + count)), env=env)
    out = []
    for path in track(paths, description="teacher tracks for the activity network"):
        _, truth, session = _frames(path, render=False)
        out += sequences_from_tracks(teacher.run(session), truth, session.name)
    return out


def teacher_synth(cfg: DictConfig) -> dict[str, float]:
    """The job function named by ``exp/teacher_synth.yaml`` (called by `tasks.train.train`)."""
    from radteach.camera.train_activity import ActivityTrainSettings, train_activity
    from radteach.camera.train_synthetic import DetectorTrainSettings, PoseTrainSettings, train_detector, train_pose
    from radteach.data.teacher_frames import stack_sessions
    from radteach.eval.activity_data import sequences_from_truth, simulated_sequences
    from radteach.models.weights import require_file
    from radteach.sim.settings import EnvSettings, SimSettings

    out = run_folder(cfg)
    weights = out / "weights"
    weights.mkdir(parents=True, exist_ok=True)
    ts = cfg.teacher_synth
    train_paths, val_paths = [], []
    for env_name in ts.envs:
        env = OmegaConf.load(config_dir() / "env" / f"{env_name}.yaml")
        first = int(ts.first_seed)
        seeds = list(range(first, first + int(ts.train_sessions_per_env) + int(ts.val_sessions_per_env)))
        paths = simulated_sessions(cfg, seeds, env=env)
        train_paths += paths[: int(ts.train_sessions_per_env)]
        val_paths += paths[int(ts.train_sessions_per_env) :]
    reuse = {name: ts.get(f"{name}_weights") for name in ("detector", "pose")}
    render = not all(reuse.values())  # the frames are only needed to train a network
    train_items = [_frames(p, render) for p in train_paths]
    val_items = [_frames(p, render) for p in val_paths]
    metrics: dict[str, float] = {}
    if render:
        frames, targets, frame_session = stack_sessions([(f, t) for f, t, _ in train_items])
        val = stack_sessions([(f, t) for f, t, _ in val_items])[:2] if val_items else None
    stages = (("detector", DetectorTrainSettings, train_detector), ("pose", PoseTrainSettings, train_pose))
    for name, settings_type, train_network in stages:
        target = weights / f"teacher_{name}.pt"
        if reuse[name]:  # a network given: copied, so the run folder holds the whole teacher
            given = require_file(reuse[name], f"teacher_synth.{name}_weights", "give a weights file, or null to train")
            shutil.copyfile(given, target)
            continue
        settings = to_settings(settings_type, ts[name], f"teacher_synth.{name}")
        result = train_network(frames, targets, target, settings, val=val, frame_session=frame_session)
        metrics.update({f"{name}/{k}": v for k, v in result.items()})
    if render:
        del frames

    def sequences(items) -> list:
        return [s for _, truth, sess in items for s in sequences_from_truth(truth, sess.calibration, sess.name)]

    # The activity network needs far more people than the rendered sessions hold: the same simulator's
    # motion and camera geometry without rendering (`kinematic_truth`) gives them in a fraction of the time.
    sim = to_settings(SimSettings, cfg.sim, "sim")
    extra = []
    for i, env_name in enumerate(ts.kinematic_envs):
        env = to_settings(EnvSettings, OmegaConf.load(config_dir() / "env" / f"{env_name}.yaml"), "env")
        first = int(ts.first_seed) + int(ts.kinematic_seed_offset) * (i + 1)
        extra += simulated_sequences(sim, [env], range(first, first + int(ts.kinematic_sessions_per_env)))
    tracked = _track_sequences(cfg, weights)
    extra += tracked
    act = to_settings(ActivityTrainSettings, ts.activity, "teacher_synth.activity")
    result = train_activity(
        sequences(train_items) + extra, sequences(val_items) or None, weights / "teacher_activity.pt", act
    )
    metrics.update({k: float(v) for k, v in result.items() if isinstance(v, int | float)})
    metrics["sessions/train"] = float(len(train_paths))
    metrics["sessions/val"] = float(len(val_paths))
    metrics["activity/teacher_track_frames"] = float(sum(int((q.labels >= 0).sum()) for q in tracked))
    for k, v in sorted(metrics.items()):
        print(f"{k:36s} {v:.4f}")
    print(f"weights -> {weights} (copy into radteach/weights/ to ship them)")
    return metrics
