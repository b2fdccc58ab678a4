"""Per session, every radar frame's point cloud (`radar.frame_points`), computed once and cached.

``<cache_dir>/<session name>_<key>/frame_points.npz``; the key hashes the session folder's name (which
carries the simulator's settings hash for simulated sessions) and the radar DSP config, so a changed
setting recomputes; ``keep_rd`` (every frame's range-Doppler map kept too) is a cache entry of its own.
Written into a private folder and renamed when complete, like `prepare_sessions`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from radteach.cache_key import settings_key
from radteach.tasks.session_cache import compute_missing, writing

VERSION = 1


def points_key(session: Path, radar_cfg: dict, keep_rd: bool = False) -> str:
    """12 hex digits of the SHA-256 of the session folder's name, the radar config, `VERSION` and ``keep_rd``."""
    key = {"session": Path(session).name, "radar": radar_cfg, "version": VERSION, "rd": keep_rd}
    return settings_key(key, {"rd": False})  # without the range-Doppler maps: the key from before the option


def prepare_points_one(session_path: str, job: dict, out_path: str) -> str:
    """Run the radar front end over one session's capture into the new folder ``out_path``
    (``job``: ``radar``, the DSP config, and ``keep_rd``)."""
    from radteach.config import to_settings
    from radteach.io.session import load_session
    from radteach.radar.frame_points import capture_points
    from radteach.radar.pipeline import RadarSettings

    out = Path(out_path)
    with writing(out) as partial:
        session = load_session(session_path)
        settings = to_settings(RadarSettings, job["radar"], "radar")
        points = capture_points(
            session.radar_cfg, session.radar_frames(), session.radar_times, settings, keep_rd=bool(job["keep_rd"])
        )
        points.save(partial / "frame_points.npz")
    return out_path


def prepare_points(
    sessions: Sequence[Path],
    radar_cfg: dict,
    cache_dir: Path,
    workers: int = 1,
    on_done: Callable[[Path], None] | None = None,
    keep_rd: bool = False,
) -> list[Path]:
    """``frame_points.npz`` paths for ``sessions`` (in order), computing the missing ones in ``workers`` processes."""
    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    outs = [cache_dir / f"{Path(s).name}_{points_key(Path(s), radar_cfg, keep_rd)}" for s in sessions]
    job = {"radar": radar_cfg, "keep_rd": keep_rd}
    compute_missing(prepare_points_one, sessions, job, outs, "frame_points.npz", workers, on_done)
    return [o / "frame_points.npz" for o in outs]
