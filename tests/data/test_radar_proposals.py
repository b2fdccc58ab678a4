"""Radar proposals: a hand-made cluster at a known 3D position gives the pixel box computed by hand through a
hand-built calibration; clusters behind the camera or outside the image are dropped and counted; the boxes
flip with the frame."""

from __future__ import annotations

import numpy as np
import pytest

from radteach.data.fusion_frames import FusionFrames, FusionSession
from radteach.data.radar_image import RadarImager, RadarImageSettings
from radteach.data.radar_proposals import RadarProposalSettings, radar_proposals
from radteach.errors import ConfigError
from radteach.io.points import POINT_DTYPE
from radteach.io.session import CameraCalibration, RadarPose

F, CX, CY, W, H = 200.0, 160.0, 120.0, 320, 240
# Radar x right, y forward, z up → camera x right, y down, z forward; the radar 0.1 m below the camera.
R = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
T = np.array([0.0, 0.1, 0.0])
CALIB = CameraCalibration(
    np.array([[F, 0, CX], [0, F, CY], [0, 0, 1]]), np.zeros(5), W, H, R, T, RadarPose(np.zeros(3))
)


def _points(*xyz: tuple[float, float, float]) -> np.ndarray:
    out = np.zeros(len(xyz), POINT_DTYPE)
    for name, values in zip(("x", "y", "z"), np.asarray(xyz).T, strict=True):
        out[name] = values
    out["velocity"], out["snr_db"] = 1.0, 20.0
    return out


def _column(x: float, y: float) -> list[tuple[float, float, float]]:
    """Six points of a person-like column: x ± 0.1 m, depth y, heights 0.6, 1.0, 1.4 m (one DBSCAN cluster)."""
    return [(x + dx, y, z) for dx in (-0.1, 0.1) for z in (0.6, 1.0, 1.4)]


def test_a_cluster_at_a_known_position_gives_the_box_computed_by_hand():
    settings = RadarProposalSettings(margin_m=0.1, min_extent_m=[0.4, 0.2, 0.5])
    got = radar_proposals(_points(*_column(0.0, 4.0)), CALIB, settings)
    assert (got.clusters, got.behind, got.outside, len(got)) == (1, 0, 0, 1)
    # Extent x −0.1..0.1 widened to 0.4 m → −0.2..0.2, y 4..4 widened to 3.9..4.1, z 0.6..1.4 kept; then 0.1 m
    # on every side: x −0.3..0.3, y 3.8..4.2, z 0.5..1.5. Pixel u = F·x/y + CX, v = F·(0.1 − z)/y + CY: the
    # widest and the top edge come from the near face (y 3.8), the bottom edge (z 0.5, above the camera's
    # axis) from the far one (y 4.2).
    u0, u1 = CX - F * 0.3 / 3.8, CX + F * 0.3 / 3.8
    v0, v1 = CY + F * (0.1 - 1.5) / 3.8, CY + F * (0.1 - 0.5) / 4.2
    np.testing.assert_allclose(got.boxes[0], [u0, v0, u1, v1], rtol=1e-6)
    assert got.boxes.dtype == np.float32


def test_clusters_behind_the_camera_or_outside_the_image_are_dropped_and_counted():
    points = _points(
        *_column(0.0, 4.0),  # kept
        *_column(0.0, -3.0),  # behind the camera
        *_column(12.0, 3.0),  # far to the right: u ≈ 960 px, outside the 320 px image
        (0.0, 8.0, 3.0),  # a lone point: DBSCAN noise, no cluster
    )
    got = radar_proposals(points, CALIB)
    assert (got.clusters, got.behind, got.outside, len(got)) == (3, 1, 1, 1)
    assert 0 <= got.boxes[0, 0] < got.boxes[0, 2] <= W and 0 <= got.boxes[0, 1] < got.boxes[0, 3] <= H
    points["x"][-1] = np.nan  # a broken point takes no part
    assert len(radar_proposals(points, CALIB)) == 1
    empty = radar_proposals(np.zeros(0, POINT_DTYPE), CALIB)
    assert empty.boxes.shape == (0, 4) and empty.clusters == 0


def test_a_cluster_straddling_the_image_edge_is_clipped():
    # The column at x = 3.3 m, y = 4 m (box x 3.0..3.6 m, y 3.75..4.25 m): u from 160 + 200·3.0/4.25 ≈ 301 px
    # (the far face) to 160 + 200·3.6/3.75 = 352 px, past the right edge.
    got = radar_proposals(_points(*_column(3.3, 4.0)), CALIB, RadarProposalSettings(margin_m=0.1))
    assert len(got) == 1 and got.boxes[0, 2] == W and got.boxes[0, 0] == pytest.approx(CX + F * 3.0 / 4.25)


def test_bad_settings_are_config_errors():
    with pytest.raises(ConfigError, match="margin_m"):
        RadarProposalSettings(margin_m=-0.1)
    with pytest.raises(ConfigError, match="min_extent_m"):
        RadarProposalSettings(min_extent_m=[0.4, 0.3])


def test_radar_boxes_flip_with_the_frame():
    imager = RadarImager(CALIB.K, np.zeros(5), R, T, W, H, RadarImageSettings())
    box = np.array([[100.0, 50.0, 140.0, 200.0]], np.float32)
    session = FusionSession(
        name="s",
        group="g",
        frames=np.zeros((1, H, W, 3), np.uint8),
        camera_frame=np.zeros(1, np.int64),
        radar=[imager.project(_points(*_column(0.0, 4.0)))],
        boxes=[box],
        labels=[np.zeros(1, np.int64)],
        ignore=[np.zeros(1, bool)],
        imager=imager,
        radar_boxes=[box + 5],
    )
    plain = FusionFrames([session])[0]
    np.testing.assert_array_equal(plain["radar_boxes"].numpy(), box + 5)
    flipped = next(
        it
        for it in (FusionFrames([session], augment=True, seed=s)[0] for s in range(20))
        if it["boxes"][0, 0] != box[0, 0]
    )
    np.testing.assert_allclose(flipped["radar_boxes"].numpy(), [[W - 145.0, 55.0, W - 105.0, 205.0]])
