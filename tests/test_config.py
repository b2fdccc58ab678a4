"""Hydra configs: they compose, match the dataclass defaults, and every option builds and runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from signal_model import ISK_CFG, noise, target_signal

from radteach.config import compose, to_settings
from radteach.errors import ConfigError
from radteach.io import ti_cfg
from radteach.radar.pipeline import RadarPipeline, RadarSettings
from radteach.radar.track import Tracker


def test_radar_yaml_equals_the_dataclass_defaults():
    settings = to_settings(RadarSettings, compose("dsp").radar, "radar")
    assert dataclasses.asdict(settings) == dataclasses.asdict(RadarSettings())


@pytest.mark.parametrize(
    "overrides",
    [
        ["radar.cfar.method=CA"],
        ["radar.cfar.method=CASO"],
        ["radar.cfar.method=CAGO"],
        ["radar.cfar.method=OS"],
        ["radar.cfar.pfa=null", "radar.cfar.offset_db=15"],
        ["radar.cfar.peak_grouping=true"],
        ["radar.angle.method=capon"],
        ["radar.tracker.dim=3"],
        ["radar.board=iwr6843aop"],
        ["radar.board=iwr6843ods"],
        ["radar.range_window=blackmanharris", "radar.doppler_window=rect", "radar.clutter_removal=false"],
    ],
)
def test_every_option_builds_and_processes_a_frame(overrides):
    settings = to_settings(RadarSettings, compose("dsp", overrides).radar, "radar")
    # Without antGeometry lines the board table applies.
    text = "\n".join(line for line in ISK_CFG.splitlines() if not line.startswith("ant"))
    cfg = ti_cfg.parse(text)
    pipe = RadarPipeline(cfg, settings)
    tracker = Tracker(settings.tracker)
    rng = np.random.default_rng(0)
    for f in range(3):
        cube = target_signal(3.0 + 0.05 * f, 1.0, 0.1, 0.0)
        cube = (cube + noise(cube.shape, 0.01, rng)).astype(np.complex64)
        result = pipe.process(cube, f, 0.05 * f)
        tracker.update(result.clusters, 0.05 * f)
        assert len(result.points) >= 1


@pytest.mark.parametrize(
    "override, key",
    [
        ("radar.cfar.method=XX", "radar.cfar.method"),
        ("radar.cfar.guard=[-1,2]", "radar.cfar.guard"),
        ("radar.angle.az_fft=60", "radar.angle.az_fft"),
        ("radar.cluster.eps=-1", "radar.cluster.eps"),
        ("radar.tracker.birth_hits=0", "radar.tracker.birth_hits"),
        ("radar.board=iwr9999", "radar.board"),
        ("radar.min_range_m=abc", "radar.min_range_m"),
        ("+radar.unknown_key=1", "unknown_key"),
    ],
)
def test_bad_settings_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        settings = to_settings(RadarSettings, compose("dsp", [override]).radar, "radar")
        RadarPipeline(ti_cfg.parse(ISK_CFG), settings)


def test_sim_yaml_equals_the_dataclass_defaults():
    from radteach.sim.settings import EnvSettings, SimSettings

    cfg = compose("simulate", ["out=x"])
    assert dataclasses.asdict(to_settings(SimSettings, cfg.sim, "sim")) == dataclasses.asdict(SimSettings())
    to_settings(EnvSettings, cfg.env, "env")  # the default environment is a complete, valid EnvSettings


@pytest.mark.parametrize("env", ["indoor_normal", "indoor_lowlight", "indoor_dark", "outdoor_near", "outdoor_far"])
def test_every_environment_composes(env):
    from radteach.sim.scene import plan_people, static_scene
    from radteach.sim.settings import EnvSettings, SimSettings

    cfg = compose("simulate", [f"env={env}", "out=x", "sim.num_people=2"])
    settings = to_settings(EnvSettings, cfg.env, "env")
    sim = to_settings(SimSettings, cfg.sim, "sim")
    assert settings.name == env
    people = plan_people(sim, settings, np.random.default_rng(0))
    assert len(people) == 2
    assert static_scene(settings).planes


@pytest.mark.parametrize(
    "override, key",
    [
        ("sim.num_people=[3,1]", "sim.num_people"),
        ("sim.camera.fps=0", "sim.camera.fps"),
        ("sim.duration_s=-1", "sim.duration_s"),
        ("+sim.activity_mix.dancing=1", "sim.activity_mix"),
        ("env.region_y_m=[5,2]", "env.region_y_m"),
        ("sim.camera.jitter_s=-0.1", "sim.camera.jitter_s"),
    ],
)
def test_bad_sim_settings_name_the_key(override, key):
    from radteach.sim.settings import EnvSettings, SimSettings

    cfg = compose("simulate", ["out=x", override])
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        to_settings(SimSettings, cfg.sim, "sim")
        to_settings(EnvSettings, cfg.env, "env")
