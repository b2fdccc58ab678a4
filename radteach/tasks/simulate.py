"""`radteach simulate env=<env> sim.duration_s=60 out=DIR [key=value ...]`: write a simulated session.

Hydra overrides select the environment (conf/env) and change any simulator knob (conf/sim), e.g.
``sim.seed=3 sim.num_people=[0,2] sim.camera.fps=30 sim.radar.cfg=my.cfg``.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from radteach.config import compose, to_settings
from radteach.errors import ConfigError
from radteach.sim.settings import EnvSettings, SimSettings


def simulate(cfg: DictConfig, progress: bool = True) -> Path:
    """The task function: composed config in, session folder out."""
    from radteach.sim.session_writer import simulate_session

    if cfg.get("out") in (None, "???") or str(cfg.out).strip() == "":
        raise ConfigError("out is missing, expected out=DIR (the new session folder)")
    sim = to_settings(SimSettings, cfg.sim, "sim")
    env = to_settings(EnvSettings, cfg.env, "env")
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  disable=not progress) as bar:
        tasks = {name: bar.add_task(f"simulate {name}", total=None) for name in ("radar", "camera")}

        def report(name: str, done: int, total: int) -> None:
            bar.update(tasks[name], completed=done, total=total)

        out = simulate_session(sim, env, Path(str(cfg.out)), report)
    return out


def main(argv: list[str]) -> int:
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__.strip())
        print("\nenvironments: indoor_normal, indoor_lowlight, indoor_dark, outdoor_near, outdoor_far")
        return 0
    cfg = compose("simulate", argv)
    if cfg.get("out") is None:
        raise ConfigError("out is missing, expected out=DIR (the new session folder)")
    out = simulate(cfg)
    print(f"session -> {out}")
    return 0
