"""Cached simulated sessions: reused when the settings are equal, simulated anew when any changes."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import pytest

from radteach.config import compose, to_settings
from radteach.errors import ConfigError
from radteach.sim.cache import cached_sessions, session_key
from radteach.sim.settings import EnvSettings, SimSettings


def settings(*overrides: str) -> tuple[SimSettings, EnvSettings]:
    cfg = compose("simulate", ["out=unused", "sim.duration_s=0.6", "sim.num_people=1", *overrides])
    return to_settings(SimSettings, cfg.sim, "sim"), to_settings(EnvSettings, cfg.env, "env")


def test_same_settings_reuse_the_session_and_a_change_makes_a_new_one(tmp_path):
    sim, env = settings()
    seen = []
    first = cached_sessions(sim, env, [3], tmp_path, on_done=lambda p, cached: seen.append(cached))
    assert (first[0] / "session.json").is_file() and seen == [False]
    stamp = (first[0] / "session.json").stat().st_mtime_ns
    again = cached_sessions(sim, env, [3], tmp_path, on_done=lambda p, cached: seen.append(cached))
    assert again == first and seen == [False, True]
    assert (first[0] / "session.json").stat().st_mtime_ns == stamp  # not rewritten
    other = cached_sessions(dataclasses.replace(sim, duration_s=0.7), env, [3], tmp_path)
    assert other[0] != first[0]
    assert not any(p.name.startswith(".partial") for p in tmp_path.iterdir())


def test_key_depends_on_seed_and_environment():
    sim, env = settings()
    _, far = settings("env=outdoor_far")
    assert session_key(sim, env) != session_key(dataclasses.replace(sim, seed=1), env)
    assert session_key(sim, env) != session_key(sim, far)
    assert session_key(sim, env) == session_key(*settings())


def test_a_camera_only_session_has_its_own_key_and_full_sessions_keep_theirs():

    from radteach.sim.cache import SIMULATOR_VERSION

    sim, env = settings()
    camera_only = dataclasses.replace(sim, radar=dataclasses.replace(sim.radar, capture=False))
    assert session_key(camera_only, env) != session_key(sim, env)
    # With a capture the key is that of the settings without the option, as before it existed.
    before = dataclasses.asdict(sim)
    del before["radar"]["capture"]
    blob = json.dumps({"sim": before, "env": dataclasses.asdict(env), "version": SIMULATOR_VERSION},
                      sort_keys=True, default=str)
    assert session_key(sim, env) == hashlib.sha256(blob.encode()).hexdigest()[:12]


def test_cache_keys_leave_out_only_the_entries_at_their_neutral_value():
    from radteach.cache_key import settings_key, without_neutral

    neutral = {"sim": {"radar": {"capture": True}}, "rd": False}
    settings = {"sim": {"radar": {"capture": True, "fps": 20}, "seed": 1}, "rd": False, "version": 3}
    assert without_neutral(settings, neutral) == {"sim": {"radar": {"fps": 20}, "seed": 1}, "version": 3}
    changed = {**settings, "sim": {"radar": {"capture": False, "fps": 20}, "seed": 1}}
    assert without_neutral(changed, neutral)["sim"]["radar"] == {"capture": False, "fps": 20}
    kept = {"sim": {"radar": {"fps": 20}, "seed": 1}, "version": 3}  # the hash of what is kept, computed here
    assert settings_key(settings, neutral) == hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()[:12]
    assert settings_key(changed, neutral) != settings_key(settings, neutral)


def test_a_simulation_that_fails_leaves_nothing_in_the_cache(tmp_path, monkeypatch):
    import radteach.sim.session_writer as writer

    def half_then_fail(sim, env, folder):
        folder.mkdir(parents=True)
        (folder / "radar.bin").write_bytes(b"half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(writer, "simulate_session", half_then_fail)
    with pytest.raises(OSError, match="No space left"):
        cached_sessions(*settings(), [3], tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("workers", [1, 2])
def test_sessions_that_would_not_fit_on_the_disk_are_refused_after_the_first(tmp_path, monkeypatch, workers):
    from types import SimpleNamespace

    import radteach.sim.cache as cache

    first_size = {}

    def little_room(path):
        # room for one more session of the first one's size, not for the two still to simulate
        done = [p for p in tmp_path.iterdir() if not p.name.startswith(".")]
        first_size.setdefault("b", sum(f.stat().st_size for f in done[0].rglob("*") if f.is_file()))
        return SimpleNamespace(total=10**12, used=10**12, free=int(1.5 * first_size["b"]))

    monkeypatch.setattr(cache.shutil, "disk_usage", little_room)
    with pytest.raises(ConfigError, match=r"GB free, expected about .* GB for the 2 sessions still to simulate"):
        cached_sessions(*settings(), [3, 4, 5], tmp_path, workers=workers)
    kept = [p for p in tmp_path.iterdir() if (p / "session.json").is_file()]
    assert len(kept) >= 1 and not any(p.name.startswith(".partial") for p in tmp_path.iterdir())
    assert len(cached_sessions(*settings(), [3], tmp_path)) == 1  # what was simulated stays usable
