"""Pieces the Hydra tasks share: the teacher built from its config group, cached simulated sessions."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from radteach.config import to_settings

MODEL_KEYS = ("detector", "pose", "activity")


def build_teacher(node: DictConfig):
    """`radteach.camera.teacher.Teacher` from the ``teacher`` config group (models via ``_target_``)."""
    from radteach.camera.teacher import Teacher, TeacherSettings

    models = {k: instantiate(node[k]) for k in MODEL_KEYS}
    rest = {k: v for k, v in OmegaConf.to_container(node, resolve=True).items() if k not in MODEL_KEYS}
    return Teacher(**models, settings=to_settings(TeacherSettings, rest, "teacher"))


def simulated_sessions(
    cfg: DictConfig, seeds: Sequence[int], env: DictConfig | None = None, progress: bool = True
) -> list[Path]:
    """Sessions of ``cfg.sim`` in ``env`` (default ``cfg.env``) with each seed, from ``cfg.cache_dir``
    (simulated in ``cfg.workers`` processes where missing)."""
    from rich.progress import Progress

    from radteach.sim.cache import cached_sessions
    from radteach.sim.settings import EnvSettings, SimSettings

    sim = to_settings(SimSettings, cfg.sim, "sim")
    env_settings = to_settings(EnvSettings, env if env is not None else cfg.env, "env")
    with Progress(disable=not progress) as bar:
        task = bar.add_task(f"sessions {env_settings.name}", total=len(seeds))
        return cached_sessions(
            sim,
            env_settings,
            list(seeds),
            Path(str(cfg.cache_dir)).expanduser(),
            workers=int(cfg.get("workers") or 1),
            on_done=lambda _p, _cached: bar.advance(task),
        )
