"""End-to-end DSP on analytic point targets built from DESIGN.md's signal model (tests/signal_model.py)."""

from __future__ import annotations

import numpy as np
import pytest
from signal_model import FS, ISK_ALPHA, ISK_CFG, LAMBDA, RANGE_BIN, SLOPE, TC, V_RES, C, noise, target_signal

from radteach.errors import ConfigError
from radteach.io import ti_cfg
from radteach.radar.angle import AngleSettings
from radteach.radar.pipeline import RadarPipeline, RadarSettings

CFG = ti_cfg.parse(ISK_CFG, "test.cfg")


def _frame(targets, snr_db: float, seed: int = 0) -> np.ndarray:
    """Targets of unit amplitude with per-sample noise `snr_db` below them."""
    rng = np.random.default_rng(seed)
    cube = sum(target_signal(*t) for t in targets)
    cube = cube + noise(cube.shape, 10 ** (-snr_db / 10), rng)
    return cube.astype(np.complex64)


def _strongest(points):
    return points[np.argmax(points["snr_db"])]


@pytest.mark.parametrize("method", ["fft", "capon"])
@pytest.mark.parametrize(
    "r0, v, az_deg, el_deg",
    [(4.0, 1.3, 20.0, 8.0), (9.7, -2.2, -35.0, -5.0), (2.3, 0.65, 0.0, 0.0), (15.0, 3.0, 50.0, 10.0)],
)
def test_single_target_found_within_a_cell_and_two_degrees(method, r0, v, az_deg, el_deg):
    settings = RadarSettings(angle=AngleSettings(method=method, capon_el_deg=(-40.0, 40.0, 1.0)))
    pipe = RadarPipeline(CFG, settings)
    cube = _frame([(r0, v, np.deg2rad(az_deg), np.deg2rad(el_deg))], snr_db=20.0)
    result = pipe.process(cube)
    assert len(result.points) >= 1
    p = _strongest(result.points)
    assert abs(p["range"] - r0) <= RANGE_BIN
    assert abs(p["velocity"] - v) <= V_RES
    assert abs(np.rad2deg(p["azimuth"]) - az_deg) <= 2.0
    assert abs(np.rad2deg(p["elevation"]) - el_deg) <= 2.0
    # Cartesian position agrees with the spherical one (x right, y forward, z up).
    ux = np.sin(np.deg2rad(az_deg)) * np.cos(np.deg2rad(el_deg))
    assert abs(p["x"] - r0 * ux) < RANGE_BIN + r0 * np.deg2rad(2.5)
    assert p["y"] > 0


def test_two_targets_three_range_bins_apart_are_both_found():
    r1 = 5.0
    r2 = r1 + 3 * RANGE_BIN
    cube = _frame([(r1, 1.0, 0.2, 0.0), (r2, 1.0, -0.3, 0.0)], snr_db=20.0, seed=1)
    result = RadarPipeline(CFG).process(cube)
    ranges = result.points["range"]
    assert np.any(np.abs(ranges - r1) <= RANGE_BIN / 2 + 1e-6)
    assert np.any(np.abs(ranges - r2) <= RANGE_BIN / 2 + 1e-6)


def test_static_target_is_removed_by_clutter_removal():
    cube = _frame([(3.0, 0.0, 0.0, 0.0), (6.0, 1.5, 0.3, 0.0)], snr_db=20.0, seed=2)
    points = RadarPipeline(CFG).process(cube).points
    assert not np.any(np.abs(points["range"] - 3.0) < RANGE_BIN)
    assert np.any(np.abs(points["range"] - 6.0) < RANGE_BIN)
    kept = RadarPipeline(CFG, RadarSettings(clutter_removal=False)).process(cube).points
    assert np.any(np.abs(kept["range"] - 3.0) < RANGE_BIN)


def test_range_doppler_map_peak_matches_numpy_reference():
    """The pipeline's map equals a plain numpy range/Doppler FFT of the same cube."""
    cube = _frame([(7.0, -1.9, 0.1, 0.0)], snr_db=30.0, seed=3)
    rd = RadarPipeline(CFG, RadarSettings(clutter_removal=False)).process(cube, return_rd=True).rd_map
    w_r = np.hanning(257)[:-1]
    w_d = np.hanning(65)[:-1]
    spec = np.fft.fft(cube * w_r, axis=-1)
    spec = np.fft.fftshift(np.fft.fft(spec * w_d[:, None, None, None], axis=0), axes=0)
    ref = 10 * np.log10((np.abs(spec) ** 2).sum(axis=(1, 2)))
    np.testing.assert_allclose(rd, ref, atol=0.05)
    d, r = np.unravel_index(np.argmax(ref), ref.shape)
    assert abs(r * RANGE_BIN - 7.0) <= RANGE_BIN
    assert abs((d - 32) * V_RES + 1.9) <= V_RES


@pytest.mark.parametrize("order", ["IIQQ", "QQII", "IQIQ"])
def test_target_survives_a_dca1000_file_in_each_lvds_order(tmp_path, order):
    """Write int16 LVDS words by hand (not with radteach's writer), read back, detect."""
    from radteach.io import dca1000

    r0, v, az, el = 6.2, -1.1, np.deg2rad(-25.0), np.deg2rad(6.0)
    cube = _frame([(r0, v, az, el)], snr_db=20.0, seed=4) * 200.0  # ADC counts
    flat = cube.reshape(-1, 2)  # pairs of consecutive samples of one RX
    i, q = np.rint(flat.real).astype("<i2"), np.rint(flat.imag).astype("<i2")
    words = {
        "IIQQ": np.stack([i[:, 0], i[:, 1], q[:, 0], q[:, 1]], axis=1),
        "QQII": np.stack([q[:, 0], q[:, 1], i[:, 0], i[:, 1]], axis=1),
        "IQIQ": np.stack([i[:, 0], q[:, 0], i[:, 1], q[:, 1]], axis=1),
    }[order]
    path = tmp_path / "adc.bin"
    np.concatenate([words.ravel()] * 2).tofile(path)  # two identical frames
    frames = np.concatenate(list(dca1000.read_frames(path, CFG, order=order)))
    assert frames.shape == (2, *CFG.cube_shape)
    p = _strongest(RadarPipeline(CFG).process(frames[1]).points)
    assert abs(p["range"] - r0) <= RANGE_BIN and abs(p["velocity"] - v) <= V_RES
    assert abs(np.rad2deg(p["azimuth"]) + 25.0) <= 2.0 and abs(np.rad2deg(p["elevation"]) - 6.0) <= 2.0
    # Reading with I and Q swapped mirrors the range spectrum: the target moves to the mirrored bin.
    wrong = {"IIQQ": "QQII", "QQII": "IIQQ", "IQIQ": "IIQQ"}[order]
    mirrored = next(dca1000.read_frames(path, CFG, order=wrong))[0]
    if order != "IQIQ":
        q_wrong = _strongest(RadarPipeline(CFG).process(mirrored).points)
        assert abs(q_wrong["range"] - (256 * RANGE_BIN - r0)) <= RANGE_BIN


def test_pure_noise_false_alarms_near_the_designed_probability():
    rng = np.random.default_rng(5)
    pfa = 1e-3
    settings = RadarSettings(clutter_removal=False, min_range_m=0.0)
    settings.cfar.pfa = pfa
    pipe = RadarPipeline(CFG, settings)
    frames = 12
    count = 0
    for _ in range(frames):
        cube = noise(CFG.cube_shape, 1.0, rng).astype(np.complex64)
        count += len(pipe.process(cube).points)
    cells = frames * 64 * 256
    assert pfa / 2 <= count / cells <= 2 * pfa


@pytest.mark.parametrize("az_deg", [-40.0, -20.0, 5.0, 30.0])
def test_bpm_pair_decodes_into_two_tx(az_deg):
    """2 chirps both on TX0+TX2 with BPM (A = TX0 + TX2, B = TX0 − TX2): an 8-element azimuth array."""
    text = """\
channelCfg 15 5 0
adcbufCfg -1 0 1 1 1
profileCfg 0 60.25 7 6 33 0 0 60 1 256 10000 0 0 30
chirpCfg 0 0 0 0 0 0 0 5
chirpCfg 1 1 0 0 0 0 0 5
frameCfg 0 1 64 0 50 1 0
bpmCfg -1 1 0 1
"""
    cfg = ti_cfg.parse(text, "bpm.cfg")
    r0, v, az = 4.0, 0.8, np.deg2rad(az_deg)
    l = np.arange(64)[:, None, None, None]
    c = np.arange(2)[None, :, None, None]  # chirp A, chirp B
    k = np.arange(4)[None, None, :, None]
    n = np.arange(256)[None, None, None, :]
    r = r0 + v * (l * 2 * TC + c * TC)
    common = np.exp(2j * np.pi * (2 * SLOPE * r / C) * n / FS) * np.exp(4j * np.pi * r / LAMBDA)
    tx0 = common * np.exp(-1j * np.pi * ISK_ALPHA[k] * np.sin(az))  # TX0: alpha 0..-3
    tx2 = common * np.exp(-1j * np.pi * ISK_ALPHA[8 + k] * np.sin(az))  # TX2: alpha -4..-7
    cube = np.where(c == 0, tx0 + tx2, tx0 - tx2)
    points = RadarPipeline(cfg).process(cube.astype(np.complex64)).points
    p = _strongest(points)
    assert abs(p["range"] - r0) <= RANGE_BIN
    assert abs(np.rad2deg(p["azimuth"]) - az_deg) <= 2.0
    assert abs(p["velocity"] - v) <= cfg.velocity_resolution_mps


@pytest.mark.parametrize("method", ["fft", "capon"])
def test_a_frame_without_detections_gives_empty_tables(method):
    pipe = RadarPipeline(CFG, RadarSettings(angle=AngleSettings(method=method)))
    result = pipe.process(np.zeros(CFG.cube_shape, dtype=np.complex64), return_rd=True)
    assert len(result.points) == 0 and len(result.clusters) == 0
    assert result.rd_map.shape == (64, 256)


def test_static_map_removes_a_fixed_wall_and_keeps_a_person_who_just_stopped():
    """clutter_map_s: a wall there from the start vanishes; a person standing still since 0.5 s is kept while
    the map is young (t − 0.5 s << tau) and fades as exp(−t / tau) in amplitude: 5 tau later by 43 dB."""
    settings = RadarSettings(clutter_removal=False, clutter_map_s=1.0)
    pipe = RadarPipeline(CFG, settings)
    rng = np.random.default_rng(4)
    wall, person = target_signal(3.0, 0.0, 0.0, 0.0), target_signal(6.0, 0.0, 0.3, 0.0)
    found, person_snr = {}, {}
    for k in range(111):
        cube = wall + (person if k >= 10 else 0) + noise(wall.shape, 10 ** (-20 / 10), rng)
        points = pipe.process(cube.astype(np.complex64), k, 0.05 * k).points
        found[k] = {r: np.abs(points["range"] - r) < RANGE_BIN for r in (3.0, 6.0)}
        person_snr[k] = points["snr_db"][found[k][6.0]].max(initial=-np.inf)
    assert not any(found[k][3.0].any() for k in range(1, 111))
    assert all(found[k][6.0].any() for k in (10, 11, 12, 13))
    assert person_snr[10] - person_snr[110] > 35.0
    cube = wall + person + noise(wall.shape, 10 ** (-20 / 10), rng)
    removed = RadarPipeline(CFG).process(cube.astype(np.complex64)).points
    assert not np.any(np.abs(removed["range"] - 6.0) < RANGE_BIN)  # the mean over loops takes it at once


def test_static_map_needs_clutter_removal_off_and_a_positive_time_constant():
    with pytest.raises(ConfigError, match="clutter_removal"):
        RadarSettings(clutter_map_s=5.0)
    with pytest.raises(ConfigError, match="clutter_map_s"):
        RadarSettings(clutter_removal=False, clutter_map_s=0.0)
