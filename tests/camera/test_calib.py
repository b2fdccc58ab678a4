"""Camera geometry: foot points, ground projection against hand-computed rays, checkerboard intrinsics."""

from __future__ import annotations

import math

import checkerboard as cb
import cv2
import numpy as np
import pytest

from radteach.camera.calib import (
    ANKLE_HEIGHT_M,
    LEFT_ANKLE,
    RIGHT_ANKLE,
    board_points,
    calibrate_intrinsics,
    camera_centre_world,
    foot_points,
    ground_positions,
    person_ground_positions,
)
from radteach.errors import ConfigError, DataFormatError
from radteach.io.session import CameraCalibration, RadarPose

F, CX, CY = 100.0, 320.0, 240.0
# Camera mounted squarely on the radar, looking the same way (data_schema/session/README.md).
SQUARE = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]


def calibration(
    height=1.0, yaw=0.0, pitch=0.0, roll=0.0, t=(0.0, 0.0, 0.0), dist=(0.0,) * 5, K=None, xy=(0.0, 0.0)
) -> CameraCalibration:
    K = [[F, 0.0, CX], [0.0, F, CY], [0.0, 0.0, 1.0]] if K is None else K
    pose = RadarPose([xy[0], xy[1], height], yaw, pitch, roll)
    return CameraCalibration(K=K, dist=dist, width=640, height=480, R=SQUARE, t=t, radar_pose=pose)


# ---------------------------------------------------------------------- ground projection


def test_horizontal_camera_sees_the_floor_at_height_over_depression():
    calib = calibration(height=1.0)
    uv = [
        [CX, CY + F],  # 45° down, straight ahead: the floor 1 m ahead
        [CX, CY + F / 2],  # tan(depression) = 1/2: 2 m ahead
        [CX + F / 2, CY + F],  # ray (0.5, 1, 1) in the camera: (0.5, 1) on the floor
        [CX - 2 * F, CY + F / 4],  # ray (-2, 0.25, 1): the floor at s = 4 → (-8, 4)
    ]
    np.testing.assert_allclose(ground_positions(calib, uv), [[0, 1], [0, 2], [0.5, 1], [-8, 4]], atol=1e-9)


def test_rays_at_or_above_the_horizon_give_nan_not_an_error():
    calib = calibration(height=1.0)
    xy = ground_positions(calib, [[CX, CY], [CX, CY - 30], [CX + 50, CY - 1], [np.nan, CY + F], [CX, CY + F]])
    assert xy.dtype == np.float64 and xy.shape == (5, 2)
    assert np.isnan(xy[:4]).all()
    np.testing.assert_allclose(xy[4], [0.0, 1.0], atol=1e-9)
    assert ground_positions(calib, np.zeros((0, 2))).shape == (0, 2)
    # A camera below the floor sees no floor in front of it.
    assert np.isnan(ground_positions(calibration(height=-0.5), [[CX, CY + F]])).all()


def test_pitched_and_yawed_camera_with_an_offset_from_the_radar():
    # Radar 1 m high, pitched 30° down; the camera 6 cm above it along the radar's up axis
    # (t = radar origin in camera coordinates, camera y down). Camera centre in the world:
    # (0, 0.06 sin 30°, 1 + 0.06 cos 30°) before the yaw.
    h = 1.0 + 0.06 * math.cos(math.radians(30))
    y0 = 0.06 * math.sin(math.radians(30))
    calib = calibration(height=1.0, pitch=-30.0, t=(0.0, 0.06, 0.0))
    np.testing.assert_allclose(camera_centre_world(calib), [0.0, y0, h], atol=1e-12)
    a = 0.4
    uv = [
        [CX, CY],  # the optical axis, 30° below the horizon
        [CX, CY + F * math.tan(math.radians(10))],  # 40° below
        [CX + F * a, CY],  # ray a·right + forward, forward·z = −sin 30°: s = h / sin 30°
    ]
    expected = np.array(
        [
            [0.0, y0 + h / math.tan(math.radians(30))],
            [0.0, y0 + h / math.tan(math.radians(40))],
            [a * h / 0.5, y0 + math.cos(math.radians(30)) * h / 0.5],
        ]
    )
    np.testing.assert_allclose(ground_positions(calib, uv), expected, atol=1e-9)
    # Yaw 90°: the boresight turns from +y to −x, so the world rotates by +90° about z: (x, y) → (−y, x).
    yawed = calibration(height=1.0, pitch=-30.0, yaw=90.0, t=(0.0, 0.06, 0.0), xy=(2.0, 3.0))
    rotated = np.stack([-expected[:, 1], expected[:, 0]], axis=1) + [2.0, 3.0]
    np.testing.assert_allclose(ground_positions(yawed, uv), rotated, atol=1e-9)


def test_plane_height_and_max_distance():
    calib = calibration(height=1.0)
    # 45° down meets z = 0.5 after 0.5 m; a per-row height is accepted.
    np.testing.assert_allclose(ground_positions(calib, [[CX, CY + F]], 0.5), [[0.0, 0.5]], atol=1e-9)
    xy = ground_positions(calib, [[CX, CY + F]] * 2, np.array([0.0, 0.75]))
    np.testing.assert_allclose(xy, [[0.0, 1.0], [0.0, 0.25]], atol=1e-9)
    far = ground_positions(calib, [[CX, CY + F], [CX, CY + F / 20]], max_distance_m=5.0)  # 1 m and 20 m
    np.testing.assert_allclose(far[0], [0.0, 1.0], atol=1e-9)
    assert np.isnan(far[1]).all()


def test_distorted_pixels_are_recovered_on_the_floor():
    dist = (-0.28, 0.09, 0.0015, -0.0009, -0.012)
    K = [[610.0, 0.0, 330.0], [0.0, 605.0, 245.0], [0.0, 0.0, 1.0]]
    calib = calibration(height=1.3, pitch=-25.0, yaw=20.0, roll=3.0, t=(0.02, 0.05, -0.01), dist=dist, K=K)
    rng = np.random.default_rng(1)
    cam = calib.world_to_camera(np.c_[rng.uniform(-1.5, 1.5, (40, 1)), rng.uniform(1.5, 5.0, (40, 1)), np.zeros(40)])
    cam = cam[np.abs(cam[:, :2] / cam[:, 2:]).max(axis=1) < 0.5]  # keep inside the image
    uv, _ = cv2.projectPoints(cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), np.array(K), np.array(dist))
    uv = uv.reshape(-1, 2)
    assert len(uv) > 20 and np.abs(uv - calib.project(cam)).max() < 1e-6
    world = calib.camera_to_world(cam)
    np.testing.assert_allclose(ground_positions(calib, uv), world[:, :2], atol=1e-6)
    # Without undistortion the same pixels land elsewhere (the test is sensitive to it).
    plain = calibration(height=1.3, pitch=-25.0, yaw=20.0, roll=3.0, t=(0.02, 0.05, -0.01), K=K)
    assert np.nanmax(np.abs(ground_positions(plain, uv) - world[:, :2])) > 0.05


def test_skewed_camera_matrix():
    K = [[600.0, 4.0, 320.0], [0.0, 590.0, 240.0], [0.0, 0.0, 1.0]]
    calib = calibration(height=1.2, pitch=-20.0, dist=(-0.1, 0.01, 0.0, 0.0, 0.0), K=K)
    world = np.array([[0.3, 2.0, 0.0], [-0.8, 3.5, 0.0], [1.0, 4.0, 0.0]])
    uv = calib.project(calib.world_to_camera(world))
    np.testing.assert_allclose(ground_positions(calib, uv), world[:, :2], atol=1e-6)


# ---------------------------------------------------------------------- foot points


def _keypoints(n: int) -> np.ndarray:
    kp = np.zeros((n, 17, 3), np.float32)
    kp[..., 2] = 0.9
    return kp


def test_foot_points_box_bottom_centre_or_confident_ankles():
    boxes = np.array([[100, 50, 140, 250], [300, 80, 360, 300], [10, 10, 30, 90]], np.float32)
    np.testing.assert_allclose(foot_points(boxes), [[120, 250], [330, 300], [20, 90]])
    kp = _keypoints(3)
    kp[:, LEFT_ANKLE, :2] = [[110, 240], [320, 290], [15, 85]]
    kp[:, RIGHT_ANKLE, :2] = [[126, 244], [340, 296], [25, 87]]
    kp[1, RIGHT_ANKLE, 2] = 0.2  # not confident: the box is used
    np.testing.assert_allclose(foot_points(boxes, kp), [[118, 242], [330, 300], [20, 86]])
    np.testing.assert_allclose(foot_points(boxes, kp, min_score=0.1), [[118, 242], [330, 293], [20, 86]])
    np.testing.assert_allclose(foot_points(boxes, kp, method="box"), foot_points(boxes))
    assert foot_points(np.zeros((0, 4)), np.zeros((0, 17, 3))).shape == (0, 2)
    with pytest.raises(ConfigError, match="method"):
        foot_points(boxes, kp, method="feet")
    with pytest.raises(DataFormatError, match=r"\[n, 17, 3\]"):
        foot_points(boxes, np.zeros((3, 16, 3)))


def test_person_ground_positions_intersect_the_ankles_at_ankle_height():
    calib = calibration(height=1.2, pitch=-15.0)
    centre = np.array([[0.4, 3.0], [-1.0, 5.0]])
    ankles = np.stack(
        [
            np.c_[centre[:, 0] - 0.1, centre[:, 1] + 0.05, np.full(2, ANKLE_HEIGHT_M)],
            np.c_[centre[:, 0] + 0.1, centre[:, 1] - 0.05, np.full(2, ANKLE_HEIGHT_M)],
        ],
        axis=1,
    )  # [2 people, 2 ankles, 3]
    uv = calib.project(calib.world_to_camera(ankles))
    kp = _keypoints(2)
    kp[:, LEFT_ANKLE, :2], kp[:, RIGHT_ANKLE, :2] = uv[:, 0], uv[:, 1]
    # The box bottom sits on the floor at the people's centres (only used where the ankles are not).
    bottom = calib.project(calib.world_to_camera(np.c_[centre, np.zeros(2)]))
    boxes = np.c_[bottom[:, 0] - 20, bottom[:, 1] - 200, bottom[:, 0] + 20, bottom[:, 1]]
    # Mid-ankle pixel ≈ the projection of the mid-ankle point (the ankles are symmetric about it).
    xy = person_ground_positions(calib, boxes, kp)
    np.testing.assert_allclose(xy, centre, atol=0.01)
    # The same pixels intersected with the floor land beyond the person (by h·r / (H − h)).
    naive = ground_positions(calib, foot_points(boxes, kp))
    assert (np.hypot(*naive.T) > np.hypot(*centre.T) + 0.1).all()
    np.testing.assert_allclose(person_ground_positions(calib, boxes, kp, method="box"), centre, atol=1e-6)


# ---------------------------------------------------------------------- intrinsics


@pytest.fixture(scope="module")
def result():
    return calibrate_intrinsics(list(cb.views()), cb.PATTERN, cb.SQUARE_M)


def test_checkerboard_calibration_recovers_the_rendering_camera(result):
    assert result.image_size == (cb.WIDTH, cb.HEIGHT)
    assert len(result.views_used) == len(cb.POSES) >= 8 and result.views_failed == ()
    for i, j in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert result.K[i, j] == pytest.approx(cb.K[i, j], rel=0.01), (i, j)
    assert result.rms_px < 0.5
    # Every view has the same number of corners, so the overall RMS is the RMS of the views'.
    assert result.rms_px == pytest.approx(math.sqrt(np.mean(result.per_view_rms_px**2)), rel=1e-6)
    assert result.corners.shape == (len(cb.POSES), cb.PATTERN[0] * cb.PATTERN[1], 2)
    # The detected corners lie where the rendering camera projects the board's corners (either end first).
    obj = board_points(cb.PATTERN, cb.SQUARE_M).astype(np.float64)
    for pose, corners in zip(cb.POSES, result.corners, strict=True):
        R, t = cb.board_pose(*pose)
        uv, _ = cv2.projectPoints(obj, cv2.Rodrigues(R)[0], t, cb.K, cb.DIST)
        uv = uv.reshape(-1, 2)
        err = min(math.sqrt(np.mean(np.sum((uv - c) ** 2, axis=1))) for c in (corners, corners[::-1]))
        assert err < 0.35, pose
    block = result.camera_block()
    assert block["width"] == cb.WIDTH and block["height"] == cb.HEIGHT and len(block["dist"]) == 5


def test_calibration_errors_are_one_line_and_name_the_file(tmp_path):
    views = cb.views()
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(DataFormatError, match="broken.png: cannot be read as an image"):
        calibrate_intrinsics([views[0], bad], cb.PATTERN, cb.SQUARE_M)
    small = cv2.resize(views[1], (320, 240))
    with pytest.raises(DataFormatError, match=r"image 1: image is 320x240 px, expected 640x480 like image 0"):
        calibrate_intrinsics([views[0], small], cb.PATTERN, cb.SQUARE_M)
    blank = np.full_like(views[0], 128)
    with pytest.raises(DataFormatError, match=r"found in 2 of 4 images, expected at least 3; not found in: a, b") as e:
        calibrate_intrinsics([views[0], blank, views[1], blank], cb.PATTERN, cb.SQUARE_M, names=["x", "a", "y", "b"])
    assert "\n" not in str(e.value)
    with pytest.raises(DataFormatError, match="found in 0 of 3"):  # the wrong pattern finds nothing
        calibrate_intrinsics(views[:3], (8, 6), cb.SQUARE_M)
    with pytest.raises(DataFormatError, match=r"image 0: image is float64"):
        calibrate_intrinsics([np.zeros((48, 64))], cb.PATTERN, cb.SQUARE_M)
    with pytest.raises(ConfigError, match="pattern"):
        calibrate_intrinsics(views[:3], (9,), cb.SQUARE_M)
    with pytest.raises(ConfigError, match="square_m"):
        calibrate_intrinsics(views[:3], cb.PATTERN, 0.0)
