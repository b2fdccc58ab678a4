"""Composing Hydra configs outside `@hydra.main` and turning config nodes into typed settings.

Only `cli.py` and task functions use this module; library code takes plain dataclasses.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from radteach.errors import ConfigError

T = TypeVar("T")

# ${default:${out},outputs/...}: the first argument unless it is null (oc.select keeps nulls).
if not OmegaConf.has_resolver("default"):
    OmegaConf.register_new_resolver("default", lambda value, fallback: fallback if value is None else value)


def config_dir() -> Path:
    """The `conf/` folder: top level of a source checkout, or packaged inside radteach."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "conf", here / "conf"):
        if (candidate / "dsp.yaml").is_file():
            return candidate
    raise ConfigError(f"no conf/ folder found next to {here}, expected the radteach configs")


def compose(config_name: str, overrides: list[str] | None = None) -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with Hydra-style ``key=value`` overrides."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException

    try:
        with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
            return hydra_compose(config_name=config_name, overrides=list(overrides or []))
    except (HydraException, OmegaConfBaseException) as exc:
        text = str(exc).strip() or str(exc.__cause__ or type(exc).__name__).strip()
        first = text.splitlines()[0] if text else type(exc).__name__
        raise ConfigError(f"config '{config_name}' with overrides {overrides or []}: {first}") from None


def to_settings(schema: type[T], node: DictConfig | dict | None, prefix: str) -> T:
    """Validate ``node`` against the dataclass ``schema`` and build it.

    Unknown keys and wrong types raise ConfigError naming the full key, e.g. ``radar.cfar.pfa``.
    """
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node or {})
        return OmegaConf.to_object(merged)  # type: ignore[return-value]
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None)
        first = str(exc).strip().splitlines()[0]
        where = f"{prefix}.{key}" if key else prefix
        raise ConfigError(f"{where}: {first}") from None


def run_hydra_task(config_name: str, task: Callable[[DictConfig], object], argv: list[str]) -> int:
    """Run ``task`` under ``@hydra.main`` with ``argv`` as the overrides (``--multirun`` sweeps work).

    A `RadteachError` (or a full disk) inside the task prints ``radteach: error: <message>`` and exits 2, as every
    other task does.
    """
    import hydra

    from radteach.errors import RadteachError, user_error_message

    def wrapped(cfg: DictConfig) -> None:
        try:
            task(cfg)
        except (RadteachError, OSError) as exc:
            message = user_error_message(exc)
            if message is None:
                raise
            print(f"radteach: error: {message}", file=sys.stderr)
            raise SystemExit(2) from None

    saved = sys.argv
    # The program stays argv[0]: Lightning starts further DDP processes with it (`radteach`, or python -m radteach)
    sys.argv = [saved[0], *argv]
    try:
        hydra.main(config_path=str(config_dir()), config_name=config_name, version_base="1.3")(wrapped)()
    finally:
        sys.argv = saved
    return 0
