"""Radar pseudo-images: projection against a hand computation and OpenCV, drops counted, time alignment."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from radteach.data.radar_image import RadarImager, RadarImageSettings, align_frames
from radteach.errors import ConfigError, DataFormatError
from radteach.io.points import points_from_xyz

# Radar x right, y forward, z up → OpenCV camera x right, y down, z forward.
R_AXES = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
K = [[200.0, 0.0, 160.0], [0.0, 210.0, 120.0], [0.0, 0.0, 1.0]]


def imager(dist=(0.1, 0.0, 0.0, 0.0, 0.0), radius=2, **settings) -> RadarImager:
    s = RadarImageSettings(radius_px=radius, **settings)
    return RadarImager(K, list(dist), R_AXES, [0.1, 0.2, 0.0], 320, 240, s)


def test_a_point_lands_on_the_pixel_computed_by_hand():
    # Radar point (0.5, 4.0, -0.3) m → camera (0.5 + 0.1, 0.3 + 0.2, 4.0) = (0.6, 0.5, 4.0).
    # x = 0.6 / 4 = 0.15, y = 0.5 / 4 = 0.125; r² = 0.0225 + 0.015625 = 0.038125; k1 = 0.1:
    # radial = 1.0038125, u = 200 · 0.15 · 1.0038125 + 160 = 190.114, v = 210 · 0.125 · 1.0038125 + 120 = 146.350.
    u, v = 190, 146
    img, proj = imager().image(points_from_xyz([0.5], [4.0], [-0.3], 1.0, 20.0, 0, 0.0))
    assert img.shape == (3, 240, 320) and img.dtype == np.float32
    # depth 4 m of [0, 15] → 0.2667; velocity 1 m/s of [-5, 5] → 0.6; SNR 20 dB of [0, 40] → 0.5.
    np.testing.assert_allclose(img[:, v, u], [4.0 / 15.0, 0.6, 0.5], rtol=1e-6)
    assert (proj.col.tolist(), proj.row.tolist(), proj.behind, proj.outside) == ([u], [v], 0, 0)
    assert img[:, v, u + 2].all() and not img[:, v, u + 3].any()  # a filled circle of radius 2
    assert not img[:, v - 3, u].any()
    lit = np.argwhere(img[0] > 0)
    assert lit.min(axis=0).tolist() == [v - 2, u - 2] and lit.max(axis=0).tolist() == [v + 2, u + 2]


def test_a_point_lands_on_the_hand_computed_pixel_through_a_session_calibration_file(tmp_path):
    import json

    from radteach.io.session import load_session
    from radteach.sim.cache import cached_sessions
    from radteach.sim.settings import EnvSettings, SimSettings

    (path,) = cached_sessions(SimSettings(seed=9710, duration_s=1.0), EnvSettings(), [9710], tmp_path)
    calib_file = path / "calibration.json"
    calib = json.loads(calib_file.read_text())
    assert (calib["camera"]["width"], calib["camera"]["height"]) == (320, 240)
    calib["camera"].update(K=K, dist=[0.1, 0.0, 0.0, 0.0, 0.0])  # the hand example above, written as a user would
    calib["radar_to_camera"] = {"R": R_AXES, "t": [0.1, 0.2, 0.0]}
    calib_file.write_text(json.dumps(calib))
    imager = RadarImager.from_calibration(load_session(path).calibration, RadarImageSettings(radius_px=0))
    proj = imager.project(points_from_xyz([0.5], [4.0], [-0.3], 1.0, 20.0, 0, 0.0))
    assert (proj.col.tolist(), proj.row.tolist()) == ([190], [146])


def test_projection_matches_opencv_through_a_simulated_session_calibration():
    from radteach.sim.session_writer import make_calibration
    from radteach.sim.settings import SimSettings

    calib = make_calibration(SimSettings())
    rng = np.random.default_rng(0)
    xyz = np.column_stack([rng.uniform(-2, 2, 40), rng.uniform(2, 8, 40), rng.uniform(-0.9, 0.8, 40)])
    proj = RadarImager.from_calibration(calib, RadarImageSettings(radius_px=0)).project(
        points_from_xyz(*xyz.T, 0.0, 10.0, 0, 0.0)
    )
    rvec, _ = cv2.Rodrigues(np.asarray(calib.R))
    uv, _ = cv2.projectPoints(xyz, rvec, np.asarray(calib.t), np.asarray(calib.K), np.asarray(calib.dist))
    uv = uv.reshape(-1, 2)
    inside = (uv[:, 0] >= -0.5) & (uv[:, 0] < 319.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] < 239.5)
    assert len(proj) == inside.sum() > 20 and proj.outside == (~inside).sum()
    got = sorted(zip(proj.col.tolist(), proj.row.tolist(), strict=True))
    assert got == sorted(
        zip(np.rint(uv[inside, 0]).astype(int).tolist(), np.rint(uv[inside, 1]).astype(int).tolist(), strict=True)
    )


def test_empty_frame_gives_zeros_and_drops_are_counted():
    im = imager()
    img, proj = im.image(points_from_xyz([], [], [], 0.0, 0.0, 0, 0.0))
    assert img.shape == (3, 240, 320) and not img.any() and len(proj) == 0
    # behind the camera; far right outside the image; 72° off axis, which k1 = −0.1 folds back into the image.
    pts = points_from_xyz([0.0, 4.0, 3.0], [-1.0, 2.0, 1.0], [0.0, 0.0, -0.2], 0.0, 10.0, 0, 0.0)
    img, proj = imager(dist=(-0.1, 0, 0, 0, 0)).image(pts)
    assert (len(proj), proj.behind, proj.outside) == (0, 1, 2) and not img.any()


def test_nearest_point_is_drawn_on_top_and_values_are_clipped_above_zero():
    pts = points_from_xyz([0.0, 0.0], [2.0, 6.0], [-0.2, -0.6], [-9.0, 9.0], [-5.0, 99.0], 0, 0.0)
    img, proj = imager(radius=4).image(pts)  # both land on about the same pixel
    near = (proj.col[-1], proj.row[-1])
    np.testing.assert_allclose(img[:, near[1], near[0]], [2.0 / 15.0, 0.02, 0.02], rtol=1e-6)


def test_bad_calibration_and_settings_give_clear_errors():
    with pytest.raises(DataFormatError, match=r"radar_to_camera.R has shape \[3, 4\], expected \[3, 3\]"):
        RadarImager(K, [0] * 5, np.zeros((3, 4)), [0, 0, 0], 320, 240)
    with pytest.raises(DataFormatError, match=r"cal.json: camera.K has shape \[2, 3\]"):
        RadarImager.from_dict(
            {
                "camera": {"K": np.eye(3)[:2].tolist(), "dist": [0] * 5, "width": 320, "height": 240},
                "radar_to_camera": {"R": R_AXES, "t": [0, 0, 0]},
            },
            where="cal.json",
        )
    with pytest.raises(DataFormatError, match="radar_to_camera"):
        RadarImager.from_dict({"camera": {}}, where="cal.json")
    with pytest.raises(DataFormatError, match="snr_db"):
        imager().project(np.zeros(3, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("velocity", "f4")]))
    with pytest.raises(ConfigError, match="radar_image.depth_m"):
        RadarImageSettings(depth_m=[5.0, 1.0])


def test_camera_frames_take_the_nearest_radar_frame_within_the_tolerance():
    radar = np.arange(10) * 0.05  # 20 Hz, 0 .. 0.45 s
    camera = np.array([-0.2, -0.04, 0.0, 0.12, 0.13, 0.47, 0.51, 2.0])
    assert align_frames(camera, radar, 0.05).tolist() == [-1, 0, 0, 2, 3, 9, -1, -1]
    assert align_frames(camera, radar[:1], 0.05).tolist() == [-1, 0, 0, -1, -1, -1, -1, -1]
    assert align_frames(camera, [], 0.05).tolist() == [-1] * 8
    with pytest.raises(DataFormatError, match="not increasing"):
        align_frames(camera, [0.0, 0.1, 0.1], 0.05)
