"""Simulated sessions cached by the hash of their settings, simulated in parallel worker processes.

The experiments (`teacher_synth`, `har_indoor`, `env_sweep`) need many sessions; simulating one
takes about half its duration on one core. A session's folder name carries the hash of everything
that decides its bytes (the simulator and environment settings with its seed, and the package's
simulator version), so a changed setting simulates anew and an unchanged one is reused. A session is
written under a temporary name and renamed when complete, so an interrupted run leaves no half
session that a later run would trust.
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from radteach.cache_key import partial_path, settings_key
from radteach.errors import ConfigError
from radteach.sim.settings import EnvSettings, SimSettings

# Bump when the simulator's output changes for the same settings, so that old caches are not reused.
SIMULATOR_VERSION = 2  # 2: automatic exposure (daylight no longer saturates)


# sim.radar.capture enters the key only when false (a camera-only session): the sessions with a capture keep
# the names they had before the option existed.
_NEUTRAL_LATER_OPTIONS = {"sim": {"radar": {"capture": True}}}


def session_key(sim: SimSettings, env: EnvSettings) -> str:
    """12 hex digits of the SHA-256 of the settings (seed included) and `SIMULATOR_VERSION`."""
    settings = {"sim": dataclasses.asdict(sim), "env": dataclasses.asdict(env), "version": SIMULATOR_VERSION}
    return settings_key(settings, _NEUTRAL_LATER_OPTIONS)


def session_path(cache_dir: Path, sim: SimSettings, env: EnvSettings) -> Path:
    """Where the session of these settings lives in the cache: ``<env>_seed<seed>_<key>``."""
    return Path(cache_dir) / f"{env.name}_seed{sim.seed}_{session_key(sim, env)}"


def _simulate_one(sim: SimSettings, env: EnvSettings, final: str) -> str:
    import cv2

    from radteach.sim.session_writer import simulate_session

    cv2.setNumThreads(1)
    final_path = Path(final)
    # Written inside a private folder under its final name (the session's name), then moved.
    scratch = partial_path(final_path)
    if scratch.exists():
        shutil.rmtree(scratch)
    try:
        simulate_session(sim, env, scratch / final_path.name)
    except BaseException:  # nothing half-written stays behind (a full disk, Ctrl-C, a bug)
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    try:
        (scratch / final_path.name).rename(final_path)
    except OSError:  # another process finished the same session first
        pass
    shutil.rmtree(scratch, ignore_errors=True)
    return final


def cached_sessions(
    sim: SimSettings,
    env: EnvSettings,
    seeds: Sequence[int],
    cache_dir: str | Path,
    workers: int = 1,
    on_done: Callable[[Path, bool], None] | None = None,
) -> list[Path]:
    """Session folders for ``sim`` with each seed in ``seeds``, simulating only the missing ones.

    workers: parallel processes (1 = in this process). on_done(path, was_cached) is called per session.
    Returns the folders in the order of ``seeds``.
    """
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    wanted = [dataclasses.replace(sim, seed=int(s)) for s in seeds]
    paths = [session_path(cache_dir, s, env) for s in wanted]
    missing = [(s, p) for s, p in zip(wanted, paths, strict=True) if not (p / "session.json").is_file()]
    for p in paths:
        if (p / "session.json").is_file() and on_done:
            on_done(p, True)
    if workers <= 1 or len(missing) <= 1:
        for k, (s, p) in enumerate(missing):
            _simulate_one(s, env, str(p))
            if k == 0:
                check_room(p, len(missing) - 1, cache_dir)
            if on_done:
                on_done(p, False)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(missing))) as pool:
            futures = [pool.submit(_simulate_one, s, env, str(p)) for s, p in missing]
            for k, f in enumerate(futures):
                done = Path(f.result())
                if k == 0:
                    try:
                        check_room(done, len(missing) - 1, cache_dir)
                    except ConfigError:
                        pool.shutdown(cancel_futures=True)
                        raise
                if on_done:
                    on_done(done, False)
    return paths


def check_room(first: Path, remaining: int, cache_dir: Path) -> None:
    """Refuse to go on when ``remaining`` more sessions of the size of the ``first`` one just simulated would not fit
    on ``cache_dir``'s disk (the first stays cached), rather than fail half-way with a full disk."""
    size = sum(f.stat().st_size for f in first.rglob("*") if f.is_file())
    free = shutil.disk_usage(cache_dir).free
    if remaining > 0 and size * remaining > free:
        raise ConfigError(
            f"cache_dir {cache_dir}: {free / 1e9:.1f} GB free, expected about {size * remaining / 1e9:.1f} GB for the "
            f"{remaining} sessions still to simulate ({size / 1e9:.2f} GB each): free some space, choose another "
            "cache_dir= or fewer sessions"
        )
