"""`train +exp=fusion_det`: camera-only detectors against camera + radar fusion ones on simulated sessions:
YOLOX against RV-YOLOX (default), Faster R-CNN against the RCF-style detector (``students=[faster_rcnn,rcf]``).

1. Per environment of ``fusion_det.envs``: simulate (or reuse from the cache) train, validation and
   test sessions, each its own seed (``sessions.first_seed`` .. in that order): a test session is
   never a window of a training recording.
2. Per session (cached): every radar frame's point cloud from the radar front end
   (`tasks.prepare_points`).
3. Per session: camera frames (every ``frame_stride``-th) with the radar pseudo-image of the nearest
   radar frame, that frame's radar clusters as image boxes (``fusion_det.radar_proposals``, DBSCAN with
   ``radar.cluster``: the RCF-style detector's radar proposals, `data.radar_proposals`) and the
   ground-truth person boxes (`eval.camera_truth`: the training targets and the measure; nothing at
   inference reads them). Validation and test frames never flip. With ``fusion_det.labels=teacher`` the
   training and validation targets are the camera teacher's confirmed tracks instead (the test targets stay
   the truth), and ``fusion_det.train_envs`` may name other environments for training and validation than
   ``envs`` for testing (e.g. daylight scenes taught by the camera, a dark one to test).
4. Train every student of ``fusion_det.students`` (default yolox, rv_yolox) on the same frames with
   the same trainer, optimiser, schedule, size, seed and augmentation draws, and test each once on the test sessions
   (YOLOX-family students with the SimOTA loss, the Faster R-CNN family with torchvision's losses).
5. ``fusion_det.figure``: ``detections.png`` in the run folder, test frames of the darkest group with every
   student's boxes (`radteach.eval.detection_figure`); ``python -m radteach.tasks.fusion_det RUN_DIR`` redraws
   it from the best checkpoints. ``fusion_tables.md`` in the run folder: the tables of
   `radteach.eval.detection_table` (``python -m radteach.eval.detection_table RUN_DIR/metrics.json`` prints them).

With ``fusion_det.folders`` (``{train: [DIR, ...], val: [...], test: [...]}``) steps 1–3 read real
camera–radar detection data instead (`radteach.io.fusion_folder`: images, YOLO or COCO boxes, one radar
point file per image); results are grouped by folder name and the class set is the folders'.

metrics.json: ``<student>/test/AP``, ``AP50``, ``AP75``, ``APs``, ``APm``, ``APl``, ``AR1``, ``AR10``,
``AR100`` over all test sessions and ``<student>/test/<env>/...`` per environment; with two students
``delta/test/[<env>/]<metric>`` = second − first (rv_yolox − yolox, rcf − faster_rcnn);
``<student>/train/seconds`` and ``seconds_per_step``; the data's counts ``data/<split>/<count>``
(`FusionSession.stats`, the radar proposals' ``clusters``, ``clusters_behind``, ``clusters_outside`` among them).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from omegaconf import DictConfig, OmegaConf

from radteach.config import config_dir, to_settings
from radteach.tasks.common import simulated_sessions
from radteach.tasks.train import (
    best_checkpoint_metrics,
    callback_nodes,
    loader_for_test,
    run_folder,
    scheduler_from_config,
    seed_run,
)

if TYPE_CHECKING:
    from radteach.data.radar_proposals import RadarProposalSettings

SPLITS = ("train", "val", "test")
LABEL_SOURCES = ("truth", "teacher")
COUNTS = ("teacher_boxes", "true_boxes", "teacher_matched")  # teacher_box_counts' keys


def session_seeds(first_seed: int, counts: dict[str, int]) -> dict[str, list[int]]:
    """The seeds of each split: consecutive from ``first_seed``, train then val then test (disjoint), then
    ``empty``: those of the extra training scenes with nobody in them (``counts["empty"]``, default 0)."""
    out, seed = {}, int(first_seed)
    for split in (*SPLITS, "empty"):
        n = int(counts.get(split, 0))
        out[split] = list(range(seed, seed + n))
        seed += n
    return out


def proposal_settings(cfg: DictConfig) -> RadarProposalSettings:
    """`RadarProposalSettings` from ``fusion_det.radar_proposals`` with the radar front end's ``radar.cluster``."""
    from radteach.data.radar_proposals import RadarProposalSettings

    node = OmegaConf.to_container(cfg.fusion_det.get("radar_proposals") or {}, resolve=True)
    node["cluster"] = OmegaConf.to_container(cfg.radar.cluster, resolve=True) if cfg.get("radar") else {}
    return to_settings(RadarProposalSettings, node, "fusion_det.radar_proposals")


def _load_folders(cfg: DictConfig) -> tuple[dict[str, list], tuple[str, ...]]:
    """The `FusionSession` of every fusion folder of ``fusion_det.folders`` per split, and the class names."""
    from radteach.data.fusion_frames import load_fusion_folder
    from radteach.data.radar_image import RadarImageSettings
    from radteach.errors import ConfigError
    from radteach.io.fusion_folder import read_fusion_folder

    folders = OmegaConf.to_container(cfg.fusion_det.folders, resolve=True)
    unknown = set(folders) - set(SPLITS)
    if unknown or not folders.get("train") or not folders.get("test"):
        raise ConfigError(
            f"fusion_det.folders has {sorted(folders)}, expected train and test lists of folders (and optional val)"
        )
    settings = to_settings(RadarImageSettings, cfg.fusion_det.radar_image, "fusion_det.radar_image")
    proposals = proposal_settings(cfg)
    out: dict[str, list] = {s: [] for s in SPLITS}
    classes: tuple[str, ...] | None = None
    for split in SPLITS:
        for path in folders.get(split) or []:
            folder = read_fusion_folder(Path(str(path)).expanduser())
            if classes is not None and folder.classes != classes:
                raise ConfigError(f"{path}: classes {list(folder.classes)}, expected {list(classes)} like the others")
            classes = folder.classes
            out[split].append(load_fusion_folder(folder, settings, proposals=proposals))
    return out, classes or ()


def label_source(fd: DictConfig) -> str:
    """``fusion_det.labels``: where the training and validation boxes come from (truth or teacher)."""
    from radteach.errors import ConfigError

    source = str(fd.get("labels") or "truth")
    if source not in LABEL_SOURCES:
        raise ConfigError(f"fusion_det.labels is '{source}', expected one of {', '.join(LABEL_SOURCES)}")
    return source


def teacher_box_counts(tracks, truth) -> dict[str, float]:
    """Measuring only: the teacher's track boxes against the true ones (`teacher_eval.match_tracks`, IoU >= 0.5
    per frame), as counts ``teacher_boxes``, ``true_boxes`` and ``teacher_matched``."""
    from radteach.eval.teacher_eval import match_tracks

    return {
        "teacher_boxes": len(tracks.frame),
        "true_boxes": int((~truth.ignore).sum()),
        "teacher_matched": len(match_tracks(tracks, truth)),
    }


def _load_sessions(cfg: DictConfig, splits: tuple[str, ...] = SPLITS) -> tuple[dict[str, list], dict[str, float]]:
    """The `FusionSession` lists of each split of ``splits`` (others left empty): the training and validation
    sessions of every environment of ``train_envs`` (default ``envs``), the test sessions of every one of
    ``envs``; and, with teacher labels, `teacher_box_counts` summed per split (``labels/<split>/<count>``)."""
    from radteach.data.fusion_frames import DetectionTargets, load_fusion_session
    from radteach.data.radar_image import RadarImageSettings
    from radteach.errors import ConfigError
    from radteach.eval.camera_truth import camera_truth
    from radteach.io.session import load_ground_truth, load_session
    from radteach.radar.frame_points import FramePoints
    from radteach.radar.pipeline import RadarSettings
    from radteach.tasks.common import build_teacher
    from radteach.tasks.prepare_points import prepare_points

    fd = cfg.fusion_det
    counts = OmegaConf.to_container(fd.sessions, resolve=True)
    if int(counts.get("train", 0)) < 1 or int(counts.get("test", 0)) < 1:
        raise ConfigError(f"fusion_det.sessions is {counts}, expected train >= 1 and test >= 1 sessions per env")
    fits = any(split != "test" for split in splits)
    keep_rd = doppler_frames(cfg) > 0
    teacher = build_teacher(cfg.teacher) if label_source(fd) == "teacher" and fits else None
    test_envs = [str(e) for e in fd.envs]
    fit_envs = [str(e) for e in fd.get("train_envs") or test_envs]
    label_counts: dict[str, float] = {}
    seeds = session_seeds(int(counts.get("first_seed", 0)), counts)
    settings = to_settings(RadarImageSettings, fd.radar_image, "fusion_det.radar_image")
    proposals = proposal_settings(cfg)
    radar_cfg = OmegaConf.to_container(cfg.radar, resolve=True)
    to_settings(RadarSettings, radar_cfg, "radar")  # a wrong radar setting fails now, not after the simulation
    cache = Path(str(cfg.cache_dir)).expanduser()
    out: dict[str, list] = {s: [] for s in SPLITS}
    for env_name in dict.fromkeys([*fit_envs, *test_envs]):
        env = OmegaConf.load(config_dir() / "env" / f"{env_name}.yaml")
        env_splits = [s for s in splits if env_name in (test_envs if s == "test" else fit_envs)]
        scenes = [split for split in env_splits for _ in seeds[split]]
        paths = simulated_sessions(cfg, [s for split in env_splits for s in seeds[split]], env=env)
        if "train" in env_splits and seeds["empty"]:  # rooms with nobody in them: "no person" is learnt too
            scenes += ["train"] * len(seeds["empty"])
            paths += simulated_sessions(OmegaConf.merge(cfg, {"sim": {"num_people": 0}}), seeds["empty"], env=env)
        points = prepare_points(paths, radar_cfg, cache / "frame_points", workers=int(cfg.workers), keep_rd=keep_rd)
        for split, path, frame_points in zip(scenes, paths, points, strict=True):
            session = load_session(path)
            truth = camera_truth(session, load_ground_truth(session))
            targets = DetectionTargets.from_truth(truth)
            if teacher is not None and split != "test":  # the test boxes are always the truth
                tracks = teacher.run(session)
                targets = DetectionTargets.from_camera_tracks(tracks)
                for k, v in teacher_box_counts(tracks, truth).items():
                    label_counts[f"labels/{split}/{k}"] = label_counts.get(f"labels/{split}/{k}", 0.0) + v
            out[split].append(
                load_fusion_session(
                    session,
                    FramePoints.load(frame_points),
                    targets,
                    settings,
                    frame_stride=int(fd.frame_stride),
                    group=str(env.name),
                    proposals=proposals,
                )
            )
    for split in ("train", "val"):
        n = {k: label_counts.get(f"labels/{split}/{k}", 0.0) for k in COUNTS}
        if n["teacher_boxes"] or n["true_boxes"]:
            label_counts[f"labels/{split}/teacher_precision"] = n["teacher_matched"] / max(n["teacher_boxes"], 1.0)
            label_counts[f"labels/{split}/teacher_recall"] = n["teacher_matched"] / max(n["true_boxes"], 1.0)
    return out, label_counts


def doppler_frames(cfg: DictConfig) -> int:
    """The most radar frames of range-Doppler maps any of ``fusion_det.students`` reads per item (0: none, and
    always with ``fusion_det.folders``: real fusion folders carry radar points only)."""
    if cfg.fusion_det.get("folders"):
        return 0
    nodes = [OmegaConf.load(config_dir() / "student" / f"{n}.yaml") for n in cfg.fusion_det.students]
    return int(max((node.get("radar_doppler_frames") or 0 for node in nodes), default=0))


def _student(cfg: DictConfig, name: str, num_classes: int):
    from hydra.utils import instantiate

    node = OmegaConf.load(config_dir() / "student" / f"{name}.yaml")
    fd = cfg.fusion_det
    overrides = {k: fd[k] for k in ("size", "depth", "width") if fd.get(k) is not None}
    if fd.get("folders") and node.get("radar_doppler_frames"):
        print(f"{name}: fusion folders carry no range-Doppler maps, so its micro-Doppler patch is off")
        overrides["radar_doppler_frames"] = 0
    return instantiate(OmegaConf.merge(node, overrides), num_classes=num_classes)


def fit_and_test_detector(
    cfg: DictConfig, name: str, datamodule, out: Path, num_classes: int = 1
) -> tuple[dict[str, float], Any]:
    """Train student ``name`` (conf/student/<name>.yaml at ``fusion_det``'s size) and test it once."""
    import lightning as L
    from hydra.utils import instantiate

    from radteach.systems.fusion_detection import FusionDetectionSystem

    seed_run(cfg)  # every student starts from cfg.seed
    model = _student(cfg, name, num_classes)
    trainer_cfg = OmegaConf.to_container(cfg.trainer, resolve=True)
    if not datamodule.has_val:
        trainer_cfg["limit_val_batches"] = 0
    scheduler = scheduler_from_config(cfg, datamodule, trainer_cfg)
    system = FusionDetectionSystem(
        model=model,
        optimizer=instantiate(cfg.optimizer),
        scheduler=scheduler,
        scheduler_interval="step" if scheduler is not None and "total_steps" in cfg.scheduler else "epoch",
        **OmegaConf.to_container(cfg.fusion_det.system, resolve=True),
    )
    run_dir = out / name
    callbacks = []
    for c in callback_nodes(cfg):
        if not datamodule.has_val and "monitor" in c:
            continue  # nothing to monitor without validation sessions
        extra = {"dirpath": str(run_dir / "checkpoints")} if "ModelCheckpoint" in c._target_ else {}
        callbacks.append(instantiate(c, **extra))
    logger = instantiate(cfg.logger, save_dir=str(run_dir)) if cfg.get("logger") else False
    trainer = instantiate(
        OmegaConf.create(trainer_cfg), callbacks=callbacks, logger=logger, default_root_dir=str(run_dir)
    )
    start = time.perf_counter()
    trainer.fit(system, datamodule=datamodule)
    seconds = time.perf_counter() - start
    checkpoint = next((c for c in callbacks if isinstance(c, L.pytorch.callbacks.ModelCheckpoint)), None)
    ckpt = checkpoint.best_model_path if checkpoint is not None and checkpoint.best_model_path else None
    loader = loader_for_test(trainer, datamodule)  # in a DDP run every test frame once
    trainer.test(system, dataloaders=loader, ckpt_path=ckpt, weights_only=False, verbose=False)
    metrics = {f"test/{k}": v for k, v in system.last_metrics["test"].items()}
    metrics["train/seconds"] = seconds
    metrics["train/steps"] = float(trainer.global_step)
    metrics["train/seconds_per_step"] = seconds / max(trainer.global_step, 1)
    metrics["params"] = float(sum(p.numel() for p in model.parameters()))
    metrics.update(best_checkpoint_metrics(checkpoint))
    return {f"{name}/{k}": float(v) for k, v in metrics.items()}, system


def fusion_det(cfg: DictConfig) -> dict[str, float]:
    """The job function named by ``exp/fusion_det.yaml`` (called by `tasks.train.train`)."""
    from radteach.data.fusion_frames import FusionDataModule

    out = run_folder(cfg)
    fd = cfg.fusion_det
    label_counts: dict[str, float] = {}
    if fd.get("folders"):
        sessions, classes = _load_folders(cfg)
        envs = sorted({s.group for split in SPLITS for s in sessions[split]})
    else:
        (sessions, label_counts), classes, envs = _load_sessions(cfg), ("person",), [str(e) for e in fd.envs]
    datamodule = FusionDataModule(
        sessions["train"],
        sessions["val"],
        sessions["test"],
        batch_size=int(fd.batch_size),
        num_workers=int(fd.get("num_workers") or 0),
        seed=int(cfg.seed),
        camera_dropout=float(fd.get("camera_dropout") or 0.0),
        radar_dropout=float(fd.get("radar_dropout") or 0.0),
        doppler_frames=doppler_frames(cfg),
        person_radar_dropout=float(fd.get("person_radar_dropout") or 0.0),
    )
    metrics: dict[str, float] = dict(label_counts)
    for split in SPLITS:
        metrics[f"sessions/{split}"] = float(len(sessions[split]))
        for s in sessions[split]:
            for k, v in s.stats.items():
                metrics[f"data/{split}/{k}"] = metrics.get(f"data/{split}/{k}", 0.0) + float(v)
    students = list(fd.students)
    systems = {}
    for name in students:
        result, systems[name] = fit_and_test_detector(cfg, name, datamodule, out, num_classes=max(1, len(classes)))
        metrics.update(result)
    figure = str(fd.figure.get("name") or "detections.png") if fd.get("figure") and datamodule.has_test else None
    if figure:
        save_figure(systems, datamodule.test_set, out, fd.figure)
    if len(students) == 2:
        a, b = students
        for key in [k for k in metrics if k.startswith(f"{a}/test/")]:
            other = f"{b}/{key[len(a) + 1 :]}"
            if other in metrics and metrics[key] >= 0 and metrics[other] >= 0:  # COCO's −1: not defined
                metrics[f"delta/{key[len(a) + 1 :]}"] = metrics[other] - metrics[key]
    print_table(metrics, students, envs)
    write_tables(metrics, students, out, figure=figure)
    return metrics


def write_tables(metrics: dict[str, float], students: list[str], out: Path, figure: str | None = None) -> None:
    """``out/fusion_tables.md``: the run's tables (`eval.detection_table.markdown`) and its figure."""
    from radteach.eval.detection_table import markdown

    text = f"# Fusion detection run {out}\n\nCOCO box metrics on the test sessions (n/a: no such ground truth).\n\n"
    text += markdown(metrics, students)
    if figure:
        text += f"\n![test frames of the darkest scene with every student's boxes]({figure})\n"
    (out / "fusion_tables.md").write_text(text)


def save_figure(systems: dict[str, Any], test_set, out: Path, figure: DictConfig) -> None:
    """``out/<figure.name>``: test frames of ``figure.group`` (null: the darkest group) with every student's
    boxes (`radteach.eval.detection_figure`)."""
    from radteach.eval.detection_figure import save_detection_figure

    info = save_detection_figure(
        systems,
        test_set,
        out / str(figure.get("name") or "detections.png"),
        group=figure.get("group"),
        frames=int(figure.get("frames") or 4),
        min_score=float(figure.get("min_score") if figure.get("min_score") is not None else 0.3),
    )
    print(f"figure: {info['path']} ({info['group']}, display gain {info['gain']:.1f})")


def load_detector(run: Path, name: str, num_classes: int = 1, checkpoint: Path | None = None):
    """Student ``name`` of a finished run (its ``config.yaml`` and ``checkpoint``, default
    ``<name>/checkpoints/best.ckpt``) as a `FusionDetectionSystem`."""
    import torch

    from radteach.errors import ConfigError
    from radteach.systems.fusion_detection import FusionDetectionSystem

    run = Path(run)
    cfg = OmegaConf.load(run / "config.yaml")
    path = Path(checkpoint) if checkpoint is not None else run / name / "checkpoints" / "best.ckpt"
    if not path.is_file():
        raise ConfigError(f"{path}: no checkpoint, expected a run with validation data (the checkpoint callback)")
    system = FusionDetectionSystem(
        _student(cfg, name, num_classes), optimizer=None, **OmegaConf.to_container(cfg.fusion_det.system, resolve=True)
    )
    system.load_state_dict(torch.load(path, map_location="cpu", weights_only=False)["state_dict"])
    return system


def figure_from_run(run: Path, extra: list[tuple[str, Path, str]] = ()) -> None:
    """Redraw a finished run's figure from its ``config.yaml`` and best checkpoints on its test sessions;
    ``extra``: (label, run folder, student) of other runs' students drawn beside them (e.g. a camera-only
    baseline from a run with other radar settings: it reads the same camera frames).
    ``python -m radteach.tasks.fusion_det RUN_DIR [LABEL=OTHER_RUN_DIR:STUDENT ...]``."""
    from radteach.data.fusion_frames import FusionFrames

    run = Path(run)
    cfg = OmegaConf.load(run / "config.yaml")
    fd = cfg.fusion_det
    if fd.get("folders"):
        sessions, classes = _load_folders(cfg)
    else:
        sessions, classes = _load_sessions(cfg, ("test",))[0], ("person",)
    n = max(1, len(classes))
    systems = {label: load_detector(other, student, n) for label, other, student in extra}
    systems.update({name: load_detector(run, name, n) for name in fd.students})
    figure = fd.get("figure") or OmegaConf.create({"name": "detections.png"})
    save_figure(systems, FusionFrames(sessions["test"], doppler_frames=doppler_frames(cfg)), run, figure)


def print_table(metrics: dict[str, float], students: list[str], envs: list[str]) -> None:
    """AP50, AP, APs and AR100 per environment and student."""
    cols = ("AP50", "AP", "APs", "AR100")
    print(f"{'':18s} {'student':10s} " + " ".join(f"{c:>7s}" for c in cols))
    for env in ["", *envs]:
        for s in students:
            row = [metrics.get(f"{s}/test/{env + '/' if env else ''}{c}", float("nan")) for c in cols]
            print(f"{env or 'all':18s} {s:10s} " + " ".join(f"{v:7.3f}" for v in row))


if __name__ == "__main__":
    import sys

    extra = []
    for arg in sys.argv[2:]:
        label, _, where = arg.partition("=")
        run_dir, _, student = where.rpartition(":")
        if not (label and run_dir and student):
            print(f"radteach: error: argument {arg!r}: expected LABEL=OTHER_RUN_DIR:STUDENT", file=sys.stderr)
            sys.exit(2)
        extra.append((label, Path(run_dir), student))
    figure_from_run(Path(sys.argv[1]), extra)
