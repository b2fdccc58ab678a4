"""`radteach bench sim`: simulator throughput on one core.

Radar: ADC frames/s for 3 walking people (15 body-segment scatterers each, positions updated per
chirp) at the IWR6843ISK profile (64 loops × 256 samples × 12 virtual channels), including the
body RCS, the link budget, thermal noise and the static clutter cube. Camera: rendered and exposed
frames/s at 320×240 with the same 3 people, at office light (400 lx) and in the dark (2 lx).
"""

from __future__ import annotations

import argparse
import platform
import time

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from radteach.bench import parse_args, write_json
from radteach.config import compose, to_settings
from radteach.io import ti_cfg
from radteach.profiles import DEFAULT_PROFILE
from radteach.sim.camera import Renderer, SensorSettings
from radteach.sim.humans import ActivitySegment, Person
from radteach.sim.scene import SimPerson
from radteach.sim.session_writer import RadarScene, auto_exposure, camera_model, make_calibration, room_look
from radteach.sim.settings import EnvSettings, SimSettings


def three_walkers() -> list[SimPerson]:
    starts = [((-1.5, 2.0), 0.6, 1.2), ((1.0, 5.0), -2.5, 1.5), ((0.0, 3.5), 1.6, 1.0)]
    clothing = {"shirt": (0.7, 0.2, 0.1), "trousers": (0.1, 0.1, 0.3), "shoes": (0.05,) * 3, "skin": (0.8, 0.6, 0.5)}
    people = []
    for pid, (xy, heading, speed) in enumerate(starts, start=1):
        seg = ActivitySegment("walking", 0.0, 1000.0, xy, heading, speed)
        people.append(SimPerson(Person(pid, 1.75, [seg]), clothing))
    return people


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="radteach bench sim", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=100, help="timed frames per measurement")
    parser.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = parse_args(parser, argv)

    composed = compose("simulate", ["out=unused"])
    sim = to_settings(SimSettings, composed.sim, "sim")
    env = to_settings(EnvSettings, composed.env, "env")
    cfg = ti_cfg.load(DEFAULT_PROFILE)
    calib = make_calibration(sim)
    people = three_walkers()
    rng = np.random.default_rng(0)
    result: dict = {"machine": {"platform": platform.platform(), "python": platform.python_version(),
                                "numpy": np.__version__, "opencv": cv2.__version__, "threads": 1}}
    cv2.setNumThreads(1)
    with threadpool_limits(1):
        scene = RadarScene(sim, env, cfg, calib, people, rng)
        times = np.arange(args.frames + 1) * cfg.frame_period_s
        j0, j1 = scene.joints(times[:1])
        scene.frame(j0[0], j1[0], rng)
        start = time.perf_counter()
        j0, j1 = scene.joints(times[1:])  # the motion model, vectorised over frames as `simulate` does
        for k in range(args.frames):
            scene.frame(j0[k], j1[k], rng)
        radar_s = (time.perf_counter() - start) / args.frames
        result["radar"] = {"cube_shape": list(cfg.cube_shape), "people": 3, "ms_per_frame": radar_s * 1e3,
                           "frames_per_s": 1 / radar_s}
        clothing = [p.clothing for p in people]
        for lux in (400.0, 2.0):
            sensor = auto_exposure(SensorSettings(), lux)
            renderer = Renderer(camera_model(calib), room_look(env, 0), sensor, lux, 0)
            joints = [np.stack([p.person.joints(np.array([t]))[0] for p in people]) for t in times]
            renderer.render(list(joints[0]), clothing, rng)
            start = time.perf_counter()
            for j in joints[1:]:
                renderer.render(list(j), clothing, rng)
            cam_s = (time.perf_counter() - start) / args.frames
            result[f"camera_{int(lux)}lx"] = {"size": [sim.camera.width, sim.camera.height], "people": 3,
                                              "ms_per_frame": cam_s * 1e3, "frames_per_s": 1 / cam_s}
    print(f"radteach bench sim (one thread), {args.frames} frames each")
    for name, r in result.items():
        if name != "machine":
            print(f"  {name:<14} {r['ms_per_frame']:8.2f} ms/frame  {r['frames_per_s']:8.1f} frames/s")
    write_json(args.json, result)
    return 0
