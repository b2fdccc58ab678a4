"""Simulated sessions end to end: radar tracks against ground truth, micro-Doppler, camera geometry,
schema validity, determinism, empty scenes and non-default settings."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from radteach.config import compose
from radteach.errors import DataFormatError
from radteach.io.session import load_ground_truth, load_session, validate_session
from radteach.radar.capture import process_capture
from radteach.radar.microdoppler import MicroDopplerSettings, gated_slow_time, spectrogram
from radteach.radar.pipeline import RadarPipeline
from radteach.sim.skeleton import JOINT
from radteach.tasks.simulate import simulate

ONLY_WALKING = ["sim.activity_mix.running=0", "sim.activity_mix.falling=0", "sim.activity_mix.unknown=0"]
ONLY_FALLING = ["sim.activity_mix.walking=0", "sim.activity_mix.running=0", "sim.activity_mix.unknown=0"]


def make_session(tmp: Path, name: str, *overrides: str) -> Path:
    cfg = compose("simulate", [f"out={tmp / name}", *overrides])
    return simulate(cfg, progress=False)


def torso_radar(session, gt) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth torso centre of person 0 in the radar frame ``[T, 3]`` and its times."""
    torso = 0.5 * (gt.joints[:, 0, JOINT["pelvis"]] + gt.joints[:, 0, JOINT["neck"]])
    return gt.t, session.calibration.world_to_radar(torso.astype(np.float64))


@pytest.fixture(scope="module")
def walker(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("walker")
    return make_session(tmp, "walker", "sim.seed=1", "sim.duration_s=6", "sim.num_people=1", *ONLY_WALKING)


def test_single_walker_is_tracked_near_the_torso_with_its_radial_velocity(walker):
    session = load_session(walker)
    gt = load_ground_truth(walker)
    result = process_capture(session.radar_cfg, session.radar_frames(), session.radar_times)
    t_gt, torso = torso_radar(session, gt)
    tracks = result.tracks
    assert len(tracks["t"]) > 60  # tracked for most of the 120 frames
    idx = np.searchsorted(t_gt, tracks["t"]).clip(0, len(t_gt) - 1)
    dist = np.hypot(tracks["x"] - torso[idx, 0], tracks["y"] - torso[idx, 1])
    assert np.median(dist) < 0.3
    # Radial velocity of the clusters on the person against the torso's true range rate.
    rng_gt = np.linalg.norm(torso, axis=1)
    range_rate = np.gradient(rng_gt, t_gt)
    c = result.clusters
    ci = np.searchsorted(t_gt, c["t"]).clip(0, len(t_gt) - 1)
    near = np.hypot(c["x"] - torso[ci, 0], c["y"] - torso[ci, 1]) < 0.5
    assert near.sum() > 60
    assert np.median(np.abs(c["velocity"][near] - range_rate[ci[near]])) < 0.2


def _spectrogram_at_truth(session, gt, person=0):
    """Micro-Doppler gated at the true torso range (the test may use ground truth; radteach may not)."""
    pipe = RadarPipeline(session.radar_cfg)
    t_gt, torso = torso_radar(session, gt)
    segments = []
    for chunk in session.radar_frames():
        for cube in chunk:
            i = len(segments)
            k = min(np.searchsorted(t_gt, session.radar_times[i]), len(t_gt) - 1)
            r = float(np.linalg.norm(torso[k]))
            segments.append(gated_slow_time(pipe.range_stage(cube), session.radar_cfg.range_bin_m, r,
                                            float(torso[k, 0] / r), 0.0, pipe.array, 0.4))
    cfg = session.radar_cfg
    return spectrogram(segments, session.radar_times, cfg.loop_time_s, cfg.wavelength_m, MicroDopplerSettings())


def _extent(velocities, power_db, below_peak_db=25.0):
    """Per column: the largest |v − v_peak| whose power is within `below_peak_db` of the column's peak."""
    peak = velocities[power_db.argmax(axis=1)]
    strong = power_db >= power_db.max(axis=1, keepdims=True) - below_peak_db
    return np.array([np.abs(velocities[s] - p).max() for s, p in zip(strong, peak, strict=True)])


def test_walking_micro_doppler_spreads_beyond_the_torso_line(walker):
    session, gt = load_session(walker), load_ground_truth(walker)
    times, velocities, power = _spectrogram_at_truth(session, gt)
    spread = _extent(velocities, power)
    # Swinging legs and arms reach well past the torso's velocity in most columns.
    assert np.median(spread) > 1.0


def test_a_fall_shows_a_doppler_burst(tmp_path):
    path = make_session(tmp_path, "fall", "sim.seed=4", "sim.duration_s=5", "sim.num_people=1", *ONLY_FALLING,
                        "sim.fall_s=[1.2,1.2]", "sim.lying_s=[2.0,2.0]")
    session, gt = load_session(path), load_ground_truth(path)
    times, velocities, power = _spectrogram_at_truth(session, gt)
    pelvis_z = gt.joints[:, 0, JOINT["pelvis"], 2]
    impact = gt.t[np.argmax(pelvis_z < 0.25)]
    burst = (times > impact - 0.6) & (times < impact)
    lying = (times > impact + 0.6) & (times < impact + 1.8)
    strength = power.max(axis=1)
    peak_speed = np.abs(velocities[power.argmax(axis=1)])
    assert peak_speed[burst].max() > 1.2  # the body drops faster than a walking torso moves
    assert np.median(strength[burst]) > np.median(strength[lying]) + 10  # lying still: the burst is over


def test_ground_truth_joints_project_onto_rendered_body_pixels(walker, tmp_path):
    """Project with calibration.json by OpenCV alone; compare with the same room rendered empty."""
    empty = make_session(tmp_path, "empty", "sim.seed=1", "sim.duration_s=6", "sim.num_people=0")
    session, gt = load_session(walker), load_ground_truth(walker)
    calib = json.loads((walker / "calibration.json").read_text())
    K, dist = np.array(calib["camera"]["K"]), np.array(calib["camera"]["dist"])
    R, t = np.array(calib["radar_to_camera"]["R"]), np.array(calib["radar_to_camera"]["t"])
    background = {i: img for i, _, img in load_session(empty).iter_camera_frames()}
    hits = total = 0
    for i, t_ref, image in session.iter_camera_frames(stop=80):
        if i % 8 or i not in background:
            continue
        k = int(np.argmin(np.abs(gt.t - t_ref)))
        joints_world = gt.joints[k, 0, [JOINT[n] for n in ("left_shoulder", "right_shoulder", "left_hip",
                                                            "right_hip", "nose")]].astype(np.float64)
        radar = session.calibration.world_to_radar(joints_world)
        uv, _ = cv2.projectPoints(radar, cv2.Rodrigues(R)[0], t, K, dist)
        diff = np.abs(image.astype(int) - background[i].astype(int)).sum(axis=2)
        for u, v in uv.reshape(-1, 2):
            if 2 <= u < image.shape[1] - 2 and 2 <= v < image.shape[0] - 2:
                total += 1
                hits += np.median(diff[int(v) - 1:int(v) + 2, int(u) - 1:int(u) + 2]) > 25
    assert total >= 20
    assert hits / total > 0.85


def test_session_validates_and_a_broken_one_names_the_field(walker, tmp_path):
    assert validate_session(walker) == []
    broken = tmp_path / "broken"
    broken.mkdir()
    for p in walker.rglob("*"):
        if p.is_file():
            dst = broken / p.relative_to(walker)
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_bytes(p.read_bytes())
    meta = json.loads((broken / "session.json").read_text())
    meta["sensors"]["camera"]["fps"] = -1
    (broken / "session.json").write_text(json.dumps(meta))
    problems = validate_session(broken)
    assert problems and "sensors.camera.fps" in problems[0]
    with pytest.raises(DataFormatError, match="sensors.camera.fps"):
        load_session(broken)


def _digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_same_seed_same_bytes(tmp_path):
    args = ("sim.duration_s=1.5", "sim.num_people=2")
    a = make_session(tmp_path, "a", "sim.seed=7", *args)
    b = make_session(tmp_path, "b", "sim.seed=7", *args)
    c = make_session(tmp_path, "c", "sim.seed=8", *args)
    da, db, dc = _digest(a), _digest(b), _digest(c)
    da.pop("session.json"), db.pop("session.json"), dc.pop("session.json")  # holds the folder name
    assert da == db
    assert da["radar/adc_data.bin"] != dc["radar/adc_data.bin"]


def test_zero_people_and_non_default_settings(tmp_path):
    cfg_text = (Path(__file__).parents[2] / "radteach" / "profiles" / "iwr6843isk_default.cfg").read_text()
    small = tmp_path / "small.cfg"
    small.write_text(cfg_text.replace("frameCfg 0 2 64 0 50 1 0", "frameCfg 0 2 32 0 40 1 0")
                     .replace("0 0 60 1 256 10000", "0 0 60 1 128 5000"))
    path = make_session(tmp_path, "odd", "sim.num_people=0", "sim.duration_s=2", "sim.camera.fps=25",
                        "sim.camera.clock_offset_s=-0.1", "sim.camera.jitter_s=0.01", f"sim.radar.cfg={small}",
                        "env=outdoor_far", "sim.camera.format=png")
    session = load_session(path)
    assert session.radar_cfg.cube_shape == (32, 3, 4, 128)
    assert session.num_radar_frames == 50 and session.num_camera_frames >= 45
    assert np.all(np.diff(session.camera_times) > 0) and session.camera_times[0] >= 0
    result = process_capture(session.radar_cfg, session.radar_frames(), session.radar_times)
    assert len(np.unique(result.tracks["track_id"])) == 0
    gt = load_ground_truth(path)
    assert gt.joints.shape[1] == 0


def test_multipath_ghost_appears_mirrored_in_the_side_wall(tmp_path):
    counts = {}
    for ghost in (False, True):
        path = make_session(tmp_path, f"ghost_{ghost}", "sim.seed=2", "sim.duration_s=3", "sim.num_people=1",
                            *ONLY_WALKING, f"sim.radar.ghost={str(ghost).lower()}")
        session, gt = load_session(path), load_ground_truth(path)
        result = process_capture(session.radar_cfg, session.radar_frames(), session.radar_times)
        t_gt, torso = torso_radar(session, gt)
        pts = result.points
        k = np.searchsorted(t_gt, pts["t"]).clip(0, len(t_gt) - 1)
        half_width = session.meta["extra"]["env"]["room"]["width_m"] / 2  # side walls at x = ±half_width
        wall_x = np.sign(torso[k, 0]) * half_width
        mirrored_x = 2 * wall_x - torso[k, 0]
        near = np.hypot(pts["x"] - mirrored_x, pts["y"] - torso[k, 1]) < 0.5
        counts[ghost] = int(near.sum())
    assert counts[False] <= 5 and counts[True] > 50


def test_a_camera_only_session_has_the_same_camera_and_truth_and_no_capture(tmp_path):
    args = ("sim.duration_s=1.5", "sim.num_people=2", "sim.seed=5")
    full = make_session(tmp_path, "full", *args)
    camera_only = make_session(tmp_path, "cam", *args, "sim.radar.capture=false")
    d_full, d_cam = _digest(full), _digest(camera_only)
    d_full.pop("session.json"), d_cam.pop("session.json")
    assert "radar/adc_data.bin" in d_full and "radar/adc_data.bin" not in d_cam
    d_full.pop("radar/adc_data.bin")
    assert d_cam == d_full  # video, camera and radar frame times, truth and calibration byte for byte
    session = load_session(camera_only)
    assert session.adc_paths == () and session.num_radar_frames == load_session(full).num_radar_frames
    with pytest.raises(DataFormatError, match="camera-only"):
        session.radar_frames()
