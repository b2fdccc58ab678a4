"""Simulate a whole session and write it in the session format a real recording uses.

radar/: the chirp cfg, a DCA1000 .bin synthesised from body-segment and clutter scatterers, frame
times; camera/: rendered video on the camera's own (offset, jittered) clock, frame times;
calibration.json; session.json; ground_truth/ (joints and activities, for measuring only).
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from radteach.io import dca1000, ti_cfg
from radteach.io.folders import new_folder
from radteach.io.session import (
    CameraCalibration,
    GroundTruth,
    RadarPose,
    write_calibration,
    write_ground_truth,
    write_session_json,
    write_timestamps,
)
from radteach.profiles import DEFAULT_PROFILE
from radteach.radar.arrays import virtual_array
from radteach.sim.camera import CameraModel, Renderer, RoomLook, SensorSettings, Wall
from radteach.sim.radar import AdcSynthesizer, cis
from radteach.sim.scatterers import body_rcs, clutter_scatterers, segment_frames
from radteach.sim.scene import SimPerson, plan_people, static_scene
from radteach.sim.settings import EnvSettings, SimSettings
from radteach.sim.skeleton import ACTIVITIES, JOINT_NAMES, NUM_JOINTS

# Images of the camera axes in radar axes: camera x = radar x, camera y = −radar z, camera z = radar y.
RADAR_TO_CAMERA_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
CREATED = "2000-01-01T00:00:00Z"  # fixed, so that the same seed gives the same bytes
CLUTTER_CHUNK = 64
JOINT_CHUNK = 200  # frames whose joints are evaluated at once


def _rot(axis: str, deg: float) -> np.ndarray:
    c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
    return {
        "x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def make_calibration(sim: SimSettings) -> CameraCalibration:
    """Camera intrinsics and the radar→camera transform implied by the mounting settings."""
    cam = sim.camera
    fx = (cam.width / 2) / np.tan(np.deg2rad(cam.hfov_deg) / 2)
    K = np.array([[fx, 0.0, (cam.width - 1) / 2], [0.0, fx, (cam.height - 1) / 2], [0.0, 0.0, 1.0]])
    # Misalignment applied in the camera frame: yaw about camera y (down), pitch about x, roll about z.
    misalign = _rot("y", cam.yaw_deg) @ _rot("x", -cam.pitch_deg) @ _rot("z", cam.roll_deg)
    R = misalign @ RADAR_TO_CAMERA_AXES
    t = -R @ np.asarray(cam.offset_m, dtype=float)
    r = sim.radar
    pose = RadarPose(tuple(r.position_m), r.yaw_deg, r.pitch_deg, r.roll_deg)
    return CameraCalibration(K=K, dist=tuple(cam.dist), width=cam.width, height=cam.height, R=R, t=t, radar_pose=pose)


def camera_model(calib: CameraCalibration) -> CameraModel:
    """The renderer's world→camera model of a calibration."""
    R_wr = calib.R_world_radar
    pos = np.asarray(calib.radar_pose.position, dtype=float)
    R_wc = calib.R @ R_wr.T
    t_wc = calib.t - R_wc @ pos
    K = calib.K
    return CameraModel(
        width=calib.width,
        height=calib.height,
        fx=K[0, 0],
        fy=K[1, 1],
        cx=K[0, 2],
        cy=K[1, 2],
        dist=tuple(calib.dist),
        R_wc=R_wc,
        t_wc=t_wc,
    )


def room_look(env: EnvSettings, seed: int) -> RoomLook:
    """The camera's view of the environment's room or yard, from its settings."""
    room = env.room
    floor = np.full(3, room.floor_reflectance) * np.array([1.0, 0.96, 0.9])
    wall_rgb = tuple(np.full(3, room.wall_reflectance) * np.array([1.0, 0.97, 0.92]))
    half = room.width_m / 2
    walls = [
        Wall(
            (0.0, room.depth_m, 0.0),
            (0.0, -1.0, 0.0),
            room.width_m,
            room.height_m,
            wall_rgb,
            "facade" if room.outdoor else "plain",
        )
    ]
    if not room.outdoor:
        walls += [
            Wall((0.0, -0.3, 0.0), (0.0, 1.0, 0.0), room.width_m, room.height_m, wall_rgb, "plain"),
            Wall(
                (-half, room.depth_m / 2, 0.0),
                (1.0, 0.0, 0.0),
                room.depth_m + 0.6,
                room.height_m,
                tuple(np.array(wall_rgb) * 0.95),
                "plain",
            ),
            Wall(
                (half, room.depth_m / 2, 0.0),
                (-1.0, 0.0, 0.0),
                room.depth_m + 0.6,
                room.height_m,
                tuple(np.array(wall_rgb) * 0.95),
                "plain",
            ),
        ]
    for x, y, w, d, h, _ in room.furniture:
        walls.append(Wall((x, y - d / 2, 0.0), (0.0, -1.0, 0.0), w, h, (0.35, 0.25, 0.18), "wood"))
    return RoomLook(
        floor_texture=room.floor,
        floor_rgb=tuple(floor),
        floor_rgb2=tuple(floor * 0.7),
        walls=walls,
        ceiling_height_m=None if room.outdoor else room.height_m,
        haze_m=60.0 if room.outdoor else None,
        seed=seed,
    )


def auto_exposure(
    sensor: SensorSettings,
    lux: float,
    target_dn: float = 128.0,
    max_exposure_s: float = 0.033,
    min_exposure_s: float = 1e-4,
    max_analog_gain: float = 16.0,
) -> SensorSettings:
    """A webcam's automatic exposure: the sensor with the exposure and gain that put a mid-grey
    (ρ = 0.3) surface at `target_dn` (half scale) under ``lux``.

    Exposure first, at the unity gain (8-bit range = full well), between `min_exposure_s` and
    `max_exposure_s` (the longest exposure that does not blur a walking person); only when the
    longest exposure is still too dark does the analog gain rise, up to `max_analog_gain` times unity.
    Daylight therefore gets a short exposure instead of a saturated frame, and a dark room comes out
    amplified and noisy, as a real camera's does, from the light level alone.
    """
    base = (2**sensor.bits - 1) / sensor.full_well_e
    at_max = dataclasses.replace(sensor, exposure_s=max_exposure_s)
    electrons_per_s = sensor.quantum_efficiency * 0.3 * at_max.photons_per_reflectance(lux) / max_exposure_s
    exposure = float(np.clip(target_dn / max(base * electrons_per_s, 1e-9), min_exposure_s, max_exposure_s))
    wanted = target_dn / max(electrons_per_s * exposure, 1e-9)
    return dataclasses.replace(sensor, exposure_s=exposure, gain=float(np.clip(wanted, base, base * max_analog_gain)))


def _people_joints(people: list[SimPerson], t: np.ndarray) -> np.ndarray:
    """World joints ``[T, P, J, 3]`` (NaN where absent)."""
    if not people:
        return np.zeros((len(t), 0, NUM_JOINTS, 3), dtype=np.float32)
    return np.stack([p.person.joints(t) for p in people], axis=1)


class RadarScene:
    """Per-frame scatterers of the people (and their optional ghosts) plus the static clutter cube."""

    def __init__(
        self,
        sim: SimSettings,
        env: EnvSettings,
        cfg: ti_cfg.RadarConfig,
        calib: CameraCalibration,
        people: list[SimPerson],
        rng: np.random.Generator,
    ):
        self.sim, self.env, self.cfg, self.calib, self.people = sim, env, cfg, calib, people
        self.link = sim.radar.link
        self.backoff_db = cfg.profile.tx_backoff_db(0)
        self.radar_world = np.asarray(calib.radar_pose.position, dtype=float)
        self.synth = AdcSynthesizer(cfg, virtual_array(cfg, sim.radar.board))
        self.dt = cfg.num_loops * cfg.loop_time_s  # active frame time: velocities over the frame
        self.phases = rng.uniform(0, 2 * np.pi, (len(people), 15))  # fixed surface phase of each segment
        self.static_cube = self._static_cube(rng)

    def _amplitudes(self, rcs: np.ndarray, pos_radar: np.ndarray) -> np.ndarray:
        return self.link.amplitude(rcs, pos_radar, self.cfg.wavelength_m, self.cfg.sample_rate_hz, self.backoff_db)

    def _static_cube(self, rng: np.random.Generator) -> np.ndarray:
        """The clutter does not move: its ADC contribution is the same every frame, computed once."""
        pos_w, rcs = clutter_scatterers(static_scene(self.env), self.radar_world, self.sim.radar.clutter, rng)
        pos = self.calib.world_to_radar(pos_w)
        amp = self._amplitudes(rcs, pos) * cis(rng.uniform(0, 2 * np.pi, len(rcs)))
        cube = np.zeros(self.cfg.cube_shape, dtype=np.complex64)
        for i in range(0, len(pos), CLUTTER_CHUNK):
            sl = slice(i, i + CLUTTER_CHUNK)
            cube += self.synth.frame(pos[sl], np.zeros_like(pos[sl]), amp[sl])
        return cube

    def joints(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World joints ``[T, P, J, 3]`` at the start and at the end of each frame starting at ``times``."""
        both = _people_joints(self.people, np.concatenate([times, times + self.dt]))
        return both[: len(times)], both[len(times) :]

    def scatterers(self, j0: np.ndarray, j1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Radar-frame positions, velocities ``[S, 3]`` and complex amplitudes ``[S]`` of the body
        segments, from the people's joints ``[P, J, 3]`` at the start and end of the frame."""
        pos, vel, amp = [], [], []
        for p in range(j0.shape[0]):
            a, b = j0[p].astype(np.float64), j1[p].astype(np.float64)
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                continue
            c0, c1 = segment_frames(a)[0], segment_frames(b)[0]
            v_world = (c1 - c0) / self.dt
            sqrt_rcs = np.sqrt(body_rcs(a, self.radar_world)) * cis(self.phases[p])
            pos.append(c0), vel.append(v_world), amp.append(sqrt_rcs)
            if self.sim.radar.ghost and not self.env.room.outdoor:
                wall_x = np.sign(c0[:, 0].mean() or 1.0) * self.env.room.width_m / 2
                mirror = np.array([-1.0, 1.0, 1.0])
                pos.append(c0 * mirror + [2 * wall_x, 0, 0]), vel.append(v_world * mirror)
                amp.append(sqrt_rcs * self.env.room.wall_reflection)
        if not pos:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=np.complex64)
        pos_r = self.calib.world_to_radar(np.concatenate(pos))
        vel_r = np.concatenate(vel) @ self.calib.R_world_radar  # rotate only
        sqrt_rcs = np.concatenate(amp)
        magnitude = np.abs(sqrt_rcs)
        unit = sqrt_rcs / np.maximum(magnitude, 1e-30)
        return pos_r, vel_r, self._amplitudes(magnitude**2, pos_r) * unit

    def frame(self, j0: np.ndarray, j1: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One ADC frame from the people's joints at the frame's start and end (``[P, J, 3]`` each)."""
        cube = self.synth.frame(*self.scatterers(j0, j1), self.link.adc_noise_power, rng)
        cube += self.static_cube
        return cube


def camera_times(sim: SimSettings, rng: np.random.Generator) -> np.ndarray:
    """Frame times on the camera's own clock (nominal 1/fps steps plus jitter, increasing), keeping the
    frames whose reference time ``t + clock_offset_s`` falls inside the session."""
    cam = sim.camera
    n = int(np.ceil((sim.duration_s + abs(cam.clock_offset_s)) * cam.fps)) + 1
    jitter = np.clip(rng.normal(0.0, cam.jitter_s, n), -0.4 / cam.fps, 0.4 / cam.fps)
    t = np.arange(n) / cam.fps + jitter
    ref = t + cam.clock_offset_s
    return t[(ref >= 0.0) & (ref < sim.duration_s)]


def simulate_session(
    sim: SimSettings, env: EnvSettings, out: Path, on_progress: Callable[[str, int, int], None] | None = None
) -> Path:
    """Write one simulated session into the new folder ``out``; returns ``out``."""
    out = new_folder(out, label="out=")
    seeds = np.random.SeedSequence(sim.seed).spawn(5)
    plan_rng, clutter_rng, radar_rng, camera_rng, clock_rng = (np.random.default_rng(s) for s in seeds)
    cfg_path = Path(sim.radar.cfg) if sim.radar.cfg else DEFAULT_PROFILE
    cfg = ti_cfg.load(cfg_path)
    calib = make_calibration(sim)
    people = plan_people(sim, env, plan_rng)

    for sub in ("radar", "camera"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    shutil.copyfile(cfg_path, out / "radar" / "radar.cfg")

    # Radar (its frame times also in a camera-only session: the radar clock is the session's time base).
    n_radar = int(np.floor(sim.duration_s / cfg.frame_period_s))
    radar_t = dca1000.frame_timestamps(cfg, n_radar)
    scene = RadarScene(sim, env, cfg, calib, people, clutter_rng) if sim.radar.capture else None
    adc_path = out / "radar" / "adc_data.bin"
    mode = "wb"
    for start in range(0, n_radar if scene is not None else 0, JOINT_CHUNK):
        j0, j1 = scene.joints(radar_t[start : start + JOINT_CHUNK])  # the motion model, vectorised over frames
        for k in range(len(j0)):
            dca1000.write_frames(
                adc_path, scene.frame(j0[k], j1[k], radar_rng)[None], order=cfg.default_lvds_order, mode=mode
            )
            mode = "ab"
            if on_progress:
                on_progress("radar", start + k + 1, n_radar)
    write_timestamps(out / "radar" / "frame_times.csv", radar_t)

    # Camera: its own clock; reference time = camera time + clock_offset_s.
    cam_t = camera_times(sim, clock_rng)
    ref_t = cam_t + sim.camera.clock_offset_s
    sensor = auto_exposure(SensorSettings(), env.lux)
    renderer = Renderer(camera_model(calib), room_look(env, sim.seed), sensor, env.lux, sim.seed)
    clothing = [p.clothing for p in people]
    if sim.camera.format == "video":
        frames_rel = "camera/video.avi"
        writer = cv2.VideoWriter(
            str(out / frames_rel),
            cv2.VideoWriter_fourcc(*"MJPG"),
            sim.camera.fps,
            (sim.camera.width, sim.camera.height),
        )
        writer.set(cv2.VIDEOWRITER_PROP_QUALITY, sim.camera.jpeg_quality)
    else:
        frames_rel = "camera/frames/"
        (out / frames_rel).mkdir()
    for k in range(len(ref_t)):
        if k % JOINT_CHUNK == 0:
            chunk = _people_joints(people, ref_t[k : k + JOINT_CHUNK])
        joints = chunk[k % JOINT_CHUNK]
        visible = [j for j in joints if np.all(np.isfinite(j))]
        image = renderer.render(
            visible, [c for c, j in zip(clothing, joints, strict=True) if np.all(np.isfinite(j))], camera_rng
        )
        if sim.camera.format == "video":
            writer.write(image)
        else:
            cv2.imwrite(str(out / frames_rel / f"{k:06d}.png"), image)
        if on_progress:
            on_progress("camera", k + 1, len(ref_t))
    if sim.camera.format == "video":
        writer.release()
    write_timestamps(out / "camera" / "frame_times.csv", cam_t)

    # Ground truth, on the reference clock.
    gt_t = np.arange(0.0, sim.duration_s, 1.0 / sim.gt_rate_hz)
    gt = GroundTruth(
        t=gt_t,
        person_id=np.array([p.person.id for p in people], dtype=np.int64),
        joints=_people_joints(people, gt_t).astype(np.float32),
        activity=(
            np.stack([p.person.activity_index(gt_t) for p in people], axis=1)
            if people
            else np.zeros((len(gt_t), 0), dtype=np.int64)
        ),
        joint_names=list(JOINT_NAMES),
        activities=list(ACTIVITIES),
        people=[
            {"id": p.person.id, "height_m": p.person.height_m, "clothing": {k: list(v) for k, v in p.clothing.items()}}
            for p in people
        ],
        rate_hz=sim.gt_rate_hz,
    )
    write_ground_truth(out, gt)
    write_calibration(out, calib)
    meta = {
        "schema_version": "1.0",
        "name": out.name,
        "created": CREATED,
        "duration_s": float(sim.duration_s),
        "reference_clock": "radar",
        "environment": {"tags": list(env.tags), "description": env.description},
        "sensors": {
            "radar": {
                "model": sim.radar.model,
                "cfg": "radar/radar.cfg",
                "adc": ["radar/adc_data.bin"] if sim.radar.capture else [],
                "lvds_order": None,
                "timestamps": "radar/frame_times.csv",
                "frame_rate_hz": 1.0 / cfg.frame_period_s,
                "clock_offset_s": 0.0,
            },
            "camera": {
                "model": "radteach simulated camera",
                "frames": frames_rel,
                "timestamps": "camera/frame_times.csv",
                "width": sim.camera.width,
                "height": sim.camera.height,
                "fps": float(sim.camera.fps),
                "clock_offset_s": float(sim.camera.clock_offset_s + sim.camera.offset_error_s),
            },
        },
        "simulated": True,
        "ground_truth": "ground_truth",
        "extra": {"sim": dataclasses.asdict(sim), "env": dataclasses.asdict(env)},
    }
    write_session_json(out, meta)
    return out
