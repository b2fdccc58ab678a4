"""Radar proposals for the RCF-style detector (`models.rcf`): each radar cluster of a frame as an image box.

A frame's points (radar frame) are grouped with DBSCAN under the radar front end's own cluster settings
(`radar.cluster.cluster_points`, config ``radar.cluster``). Each cluster's 3D extent is the axis-aligned
box of its points in the radar frame, widened about its centre to at least ``min_extent_m`` along x, y, z
(a few points of a person span less than the person) and then by ``margin_m`` on every side. Its 8
corners go to the camera frame (``p_cam = R · p + t``) and through the pinhole model with OpenCV's
distortion (`CameraCalibration.project`); the proposal is the pixel box around the projected corners,
clipped to the image.

Dropped and counted, never proposed: a cluster with a corner at or behind the camera plane (depth ≤
``min_depth_m``: "behind"), and one whose box has less than 1 px of width or height inside the image
("outside"). As for the radar pseudo-image's points (`data.radar_image`), "outside" is judged on both the
distorted box and the undistorted (pinhole) one, which must reach into the image enlarged by
``border_margin`` on each side: OpenCV's polynomial folds corners far outside the view back into it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from radteach.data.radar_image import point_columns
from radteach.errors import ConfigError
from radteach.io.points import POINT_DTYPE
from radteach.io.session import CameraCalibration
from radteach.radar.cluster import ClusterSettings, cluster_points


@dataclass
class RadarProposalSettings:
    """How radar clusters become proposal boxes (config ``fusion_det.radar_proposals``).

    margin_m: added to every side of a cluster's 3D box (m, >= 0). min_extent_m: [x, y, z] the smallest
    3D box (m, >= 0), centred on the cluster's. cluster: DBSCAN settings (the task passes ``radar.cluster``).
    """

    margin_m: float = 0.05
    min_extent_m: list[float] = field(default_factory=lambda: [0.4, 0.3, 1.4])
    cluster: ClusterSettings = field(default_factory=ClusterSettings)

    def __post_init__(self) -> None:
        if not np.isfinite(self.margin_m) or self.margin_m < 0:
            raise ConfigError(f"radar_proposals.margin_m is {self.margin_m}, expected a number >= 0 (m)")
        extent = np.asarray(self.min_extent_m, dtype=np.float64)
        if extent.shape != (3,) or not np.isfinite(extent).all() or (extent < 0).any():
            raise ConfigError(f"radar_proposals.min_extent_m is {self.min_extent_m}, expected [x, y, z] >= 0 (m)")
        self.min_extent_m = [float(v) for v in extent]


@dataclass
class RadarProposals:
    """One frame's proposals: boxes float32 [k, 4] (x0, y0, x1, y1 px, in the image), one per kept cluster;
    clusters: how many DBSCAN found; behind, outside: how many of them were dropped for each reason."""

    boxes: np.ndarray
    clusters: int = 0
    behind: int = 0
    outside: int = 0

    def __len__(self) -> int:
        return len(self.boxes)


def _as_points(points: Any) -> np.ndarray:
    """A `POINT_DTYPE` array of any structured array with x, y, z, velocity and snr_db (frame and t zero)."""
    if getattr(points, "dtype", None) == POINT_DTYPE:
        return np.asarray(points).reshape(-1)
    cols = point_columns(points)
    out = np.zeros(len(cols["x"]), POINT_DTYPE)
    for name, values in cols.items():
        out[name] = values
    return out


def cluster_extents(points: Any, settings: RadarProposalSettings) -> tuple[np.ndarray, np.ndarray]:
    """The 3D boxes of the frame's clusters (radar frame, m): ``lo``, ``hi`` float64 [k, 3], already widened
    to ``min_extent_m`` and grown by ``margin_m`` (module docstring). Points with a non-finite x, y, z or
    velocity take no part (the pseudo-image drops them too)."""
    pts = _as_points(points)
    pts = pts[np.isfinite(np.column_stack([pts[f] for f in ("x", "y", "z", "velocity")])).all(axis=1)]
    _, labels = cluster_points(pts, settings.cluster)
    k = int(labels.max()) + 1 if len(labels) else 0
    xyz = np.column_stack([pts["x"], pts["y"], pts["z"]]).astype(np.float64)
    lo, hi = np.zeros((k, 3)), np.zeros((k, 3))
    for c in range(k):
        member = xyz[labels == c]
        lo[c], hi[c] = member.min(axis=0), member.max(axis=0)
    centre, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, np.asarray(settings.min_extent_m) / 2)
    return centre - half - settings.margin_m, centre + half + settings.margin_m


def extent_boxes(
    lo: np.ndarray, hi: np.ndarray, calib: CameraCalibration, min_depth_m: float = 0.05, border_margin: float = 0.25
) -> RadarProposals:
    """Pixel boxes of 3D boxes ``lo``..``hi`` [k, 3] (radar frame, m) through ``calib``; those behind the camera
    or outside the image dropped and counted (module docstring)."""
    k = len(lo)
    if k == 0:
        return RadarProposals(np.zeros((0, 4), np.float32))
    pick = np.array([[i, j, m] for i in (0, 1) for j in (0, 1) for m in (0, 1)])  # the 8 corners
    corners = np.stack([lo, hi], axis=1)  # [k, 2, 3]
    xyz = np.stack([corners[:, pick[:, a], a] for a in range(3)], axis=-1)  # [k, 8, 3]
    cam = calib.radar_to_camera(xyz)
    front = (cam[..., 2] > min_depth_m).all(axis=1)
    W, H = calib.width, calib.height
    boxes = np.zeros((k, 4))
    inside = np.zeros(k, dtype=bool)
    if front.any():
        uv = calib.project(cam[front])  # [f, 8, 2]
        f, c = np.diag(calib.K)[:2], calib.K[:2, 2]
        pin = cam[front, :, :2] / cam[front, :, 2:3] * f + c  # undistorted pixels [f, 8, 2]
        box = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
        pin_box = np.concatenate([pin.min(axis=1), pin.max(axis=1)], axis=1)
        mu, mv = border_margin * W, border_margin * H
        reaches = (pin_box[:, 2] >= -mu) & (pin_box[:, 0] <= W + mu)
        reaches &= (pin_box[:, 3] >= -mv) & (pin_box[:, 1] <= H + mv)
        box[:, 0::2] = box[:, 0::2].clip(0, W)
        box[:, 1::2] = box[:, 1::2].clip(0, H)
        ok = reaches & ((box[:, 2] - box[:, 0]) >= 1) & ((box[:, 3] - box[:, 1]) >= 1)
        boxes[front], inside[front] = box, ok
    return RadarProposals(
        boxes=boxes[inside].astype(np.float32),
        clusters=k,
        behind=int(np.count_nonzero(~front)),
        outside=int(np.count_nonzero(front & ~inside)),
    )


def radar_proposals(
    points: Any,
    calib: CameraCalibration,
    settings: RadarProposalSettings | None = None,
    min_depth_m: float = 0.05,
    border_margin: float = 0.25,
) -> RadarProposals:
    """One frame's proposal boxes from its radar points (radar frame; any structured array with x, y, z,
    velocity and snr_db): `cluster_extents` then `extent_boxes`."""
    settings = settings or RadarProposalSettings()
    lo, hi = cluster_extents(points, settings)
    return extent_boxes(lo, hi, calib, min_depth_m, border_margin)
