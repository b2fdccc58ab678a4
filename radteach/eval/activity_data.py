"""Per-person activity sequences from the simulator's ground truth, and the activity model's accuracy.

Only the synthetic teacher's training (on its own training seeds) and evaluation use this: the
teacher itself never sees ground truth. `CameraTruth` rows are grouped by person into runs of
consecutive frames (`sequences_from_truth`). Keypoint scores stand in for a pose network's: 0.95
visible, 0.5 hidden behind someone, 0.05 outside the image. The floor positions are what the teacher
computes (`radteach.camera.calib.person_ground_positions`: the mid-ankle point or the box's bottom
centre through the calibration), not the true pelvis, so the training sees the same foot-point
errors as inference.

`sequences_from_tracks` takes the teacher's own camera tracks instead (its detector's boxes, its pose
network's keypoints and scores, its tracker's floor positions and track breaks), each frame labelled with
the true activity of the person its box matches (IoU ≥ 0.5; −1 where none does): what the activity
network sees at inference, with the errors of the stages before it, which clean poses with synthetic
noise do not reproduce (small, distant people above all).

`simulated_sequences` builds the same truth for simulator seeds without rendering the video or
synthesising the radar (plan the people, the camera clock, the calibration, then `camera_truth`), about
0.5 s a 20 s session; its people are exactly those of `simulate_session` with the same settings.
`synthetic_activity_data` gives the training and validation sequences of the shipped activity weights
(`TRAIN_SEEDS`, `VAL_SEEDS`). `evaluate_activity` runs an activity model per sequence, optionally on
corrupted keypoints.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from radteach.camera.calib import person_ground_positions
from radteach.camera.types import CameraTracks
from radteach.data.activity_windows import ActivitySequence, AugmentSettings, corrupt_sequence
from radteach.eval.camera_truth import CameraTruth, camera_truth
from radteach.eval.teacher_eval import match_tracks
from radteach.io.session import CameraCalibration, GroundTruth, load_ground_truth, load_session
from radteach.sim.scene import plan_people
from radteach.sim.session_writer import camera_times, make_calibration
from radteach.sim.settings import EnvSettings, SimSettings
from radteach.sim.skeleton import ACTIVITIES, JOINT_NAMES

VISIBILITY_SCORE = np.array([0.05, 0.5, 0.95], dtype=np.float32)  # COCO visibility 0 / 1 / 2 → score


def scored_keypoints(keypoints: np.ndarray) -> np.ndarray:
    """A copy of true keypoints [..., 17, 3] with the COCO visibility replaced by a pose network's score."""
    kp = np.array(keypoints, dtype=np.float32)
    kp[..., 2] = VISIBILITY_SCORE[np.clip(kp[..., 2].astype(np.int64), 0, 2)]
    return kp


def sequences_from_truth(
    truth: CameraTruth,
    calib: CameraCalibration | None,
    name: str = "",
    max_gap: int = 3,
    min_frames: int = 4,
    drop_ignored: bool = True,
) -> list[ActivitySequence]:
    """One `ActivitySequence` per person and run of frames with gaps of at most ``max_gap`` frames.

    calib: for the floor positions (None: no ground). drop_ignored: leave out rows a detector is not
    expected to find (``truth.ignore``), as the teacher's tracks would. Runs shorter than
    ``min_frames`` are dropped.
    """
    keep = ~truth.ignore if drop_ignored else np.ones(len(truth), bool)
    out: list[ActivitySequence] = []
    for pid in np.unique(truth.person_id[keep]):
        rows = np.flatnonzero(keep & (truth.person_id == pid))
        rows = rows[np.argsort(truth.frame[rows], kind="stable")]
        breaks = np.flatnonzero(np.diff(truth.frame[rows]) > max_gap + 1) + 1
        for run in np.split(rows, breaks):
            if len(run) < min_frames:
                continue
            kp = scored_keypoints(truth.keypoints[run])
            box = truth.box[run]
            ground = None if calib is None else person_ground_positions(calib, box, kp)
            out.append(ActivitySequence(kp, box, truth.t[run], truth.activity[run], ground,
                                        f"{name}:person{pid}:frame{truth.frame[run[0]]}"))  # fmt: skip
    return out


def sequences_from_tracks(
    tracks: CameraTracks, truth: CameraTruth, name: str = "", min_labelled: int = 4
) -> list[ActivitySequence]:
    """One `ActivitySequence` per camera track of the teacher, labelled from the truth row its box matches.

    Frames whose box matches no true person (`match_tracks`) keep their inputs but get label −1, so no
    window is centred on them; tracks with fewer than ``min_labelled`` labelled frames are dropped.
    """
    labels = np.full(len(tracks), -1, dtype=np.int64)
    pairs = match_tracks(tracks, truth)
    labels[pairs[:, 1]] = truth.activity[pairs[:, 0]]
    out: list[ActivitySequence] = []
    for tid in tracks.track_ids():
        rows = np.flatnonzero(tracks.track_id == tid)
        rows = rows[np.argsort(tracks.t[rows], kind="stable")]
        if (labels[rows] >= 0).sum() < min_labelled:
            continue
        out.append(ActivitySequence(tracks.keypoints[rows], tracks.box[rows], tracks.t[rows], labels[rows],
                                    tracks.ground[rows], f"{name}:track{tid}"))  # fmt: skip
    return out


def sequences_from_sessions(paths: Iterable[str | Path], **kwargs: object) -> list[ActivitySequence]:
    """`sequences_from_truth` of every simulated session folder in ``paths`` (with its ground truth)."""
    out: list[ActivitySequence] = []
    for p in paths:
        session = load_session(p)
        truth = camera_truth(session, load_ground_truth(p))
        out += sequences_from_truth(truth, session.calibration, session.name, **kwargs)  # type: ignore[arg-type]
    return out


def kinematic_truth(sim: SimSettings, env: EnvSettings) -> tuple[CameraTruth, CameraCalibration]:
    """The `CameraTruth` of the session `simulate_session(sim, env, ...)` would write, without writing it."""
    seeds = np.random.SeedSequence(sim.seed).spawn(5)
    plan_rng, clock_rng = np.random.default_rng(seeds[0]), np.random.default_rng(seeds[4])
    calib = make_calibration(sim)
    people = plan_people(sim, env, plan_rng)
    cam_t = camera_times(sim, clock_rng) + sim.camera.clock_offset_s + sim.camera.offset_error_s
    gt_t = np.arange(0.0, sim.duration_s, 1.0 / sim.gt_rate_hz)
    if people:
        joints = np.stack([p.person.joints(gt_t) for p in people], axis=1)
        activity = np.stack([p.person.activity_index(gt_t) for p in people], axis=1)
    else:
        joints = np.zeros((len(gt_t), 0, len(JOINT_NAMES), 3), np.float32)
        activity = np.zeros((len(gt_t), 0), np.int64)
    gt = GroundTruth(t=gt_t, person_id=np.array([p.person.id for p in people], dtype=np.int64),
                     joints=joints.astype(np.float32), activity=activity, joint_names=tuple(JOINT_NAMES),
                     activities=tuple(ACTIVITIES), people=(), rate_hz=sim.gt_rate_hz)  # fmt: skip
    session = SimpleNamespace(calibration=calib, camera_size=(calib.width, calib.height),
                              num_camera_frames=len(cam_t), camera_times=cam_t)  # fmt: skip
    return camera_truth(session, gt), calib  # type: ignore[arg-type]


def simulated_sequences(
    sim: SimSettings,
    envs: Sequence[EnvSettings],
    seeds: Sequence[int],
    on_done: Callable[[int], None] | None = None,
    **kwargs: object,
) -> list[ActivitySequence]:
    """Sequences of every (environment, seed) without rendering: `kinematic_truth` + `sequences_from_truth`."""
    out: list[ActivitySequence] = []
    k = 0
    for env in envs:
        for seed in seeds:
            truth, calib = kinematic_truth(replace(sim, seed=int(seed)), env)
            out += sequences_from_truth(truth, calib, f"{env.name}_seed{seed}", **kwargs)  # type: ignore[arg-type]
            k += 1
            if on_done is not None:
                on_done(k)
    return out


# Kinematics-only seeds of the shipped activity weights: per training environment a seed range of its own
# (one seed gives every environment the same scripts), none among teacher_synth's rendered sessions
# (1000 ..), the evaluation sessions (9000 ..), the experiments' (0 ..) or VAL_SEEDS.
TRAIN_SEEDS: dict[str, range] = {
    "indoor_normal": range(1100, 1140),
    "outdoor_near": range(1200, 1220),
    "outdoor_far": range(1300, 1320),
}
VAL_SEEDS: dict[str, range] = {"indoor_normal": range(2000, 2020)}


def synthetic_activity_data(
    train_seeds: dict[str, Sequence[int]] | None = None,
    val_seeds: dict[str, Sequence[int]] | None = None,
    overrides: Sequence[str] = (),
) -> tuple[list[ActivitySequence], list[ActivitySequence]]:
    """(train, val) sequences of the simulator's default settings per environment (`simulated_sequences`).

    train_seeds / val_seeds: environment name → seeds (default `TRAIN_SEEDS` / `VAL_SEEDS`).
    overrides: Hydra overrides of the ``simulate`` config (e.g. ``sim.num_people=2``).
    """
    from radteach.config import compose, to_settings

    def build(seeds: dict[str, Sequence[int]]) -> list[ActivitySequence]:
        out: list[ActivitySequence] = []
        for env_name, env_seeds in seeds.items():
            cfg = compose("simulate", [f"env={env_name}", "out=unused", *overrides])
            sim = to_settings(SimSettings, cfg.sim, "sim")
            env = to_settings(EnvSettings, cfg.env, "env")
            out += simulated_sequences(sim, [env], list(env_seeds))
        return out

    return build(TRAIN_SEEDS if train_seeds is None else train_seeds), build(
        VAL_SEEDS if val_seeds is None else val_seeds
    )


@dataclass
class ActivityScores:
    """Per person-frame results of `evaluate_activity`.

    accuracy: fraction correct. confusion: int64 [C, C] (true, predicted). per_class: recall per class.
    frames: person-frames scored. seconds: time the model took.
    """

    accuracy: float
    confusion: np.ndarray
    per_class: dict[str, float]
    frames: int
    seconds: float

    def as_metrics(self, prefix: str = "activity") -> dict[str, float]:
        """Flat metrics: ``<prefix>/acc``, ``<prefix>/recall/<class>``."""
        out = {f"{prefix}/acc": self.accuracy, f"{prefix}/frames": float(self.frames)}
        out.update({f"{prefix}/recall/{k}": v for k, v in self.per_class.items()})
        return out


def evaluate_activity(
    model: object,
    sequences: Sequence[ActivitySequence],
    noise: AugmentSettings | None = None,
    seed: int = 0,
) -> ActivityScores:
    """Per-frame accuracy of ``model.classify`` (one call per sequence, as the teacher calls it per track).

    noise: pose-network errors applied to each sequence first (`corrupt_sequence`), None for clean
    ground-truth keypoints. The same seed gives the same noise.
    """
    import time

    classes = tuple(model.classes)  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    confusion = np.zeros((len(classes), len(classes)), dtype=np.int64)
    seconds = 0.0
    for seq in sequences:
        s = seq if noise is None else corrupt_sequence(seq, noise, rng)
        t0 = time.perf_counter()
        prob = model.classify(s.keypoints, s.boxes, s.ground, s.times)  # type: ignore[attr-defined]
        seconds += time.perf_counter() - t0
        ok = s.labels >= 0
        np.add.at(confusion, (s.labels[ok], prob[ok].argmax(axis=1)), 1)
    frames = int(confusion.sum())
    acc = float(np.trace(confusion) / max(frames, 1))
    recall = {c: float(confusion[i, i] / max(confusion[i].sum(), 1)) for i, c in enumerate(classes)}
    return ActivityScores(acc, confusion, recall, frames, seconds)
