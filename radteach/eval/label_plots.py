"""Figures of the labeler: camera and radar tracks from above with the association, and one alignment."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from radteach.camera.types import CameraTracks  # noqa: E402
from radteach.label.align import RadarTracks, align_track  # noqa: E402


def plot_association(radar: RadarTracks, camera: CameraTracks, spans, path: Path, title: str = "") -> None:
    """Radar tracks (solid) and camera tracks (dashed) on the floor; each associated pair in one colour,
    a thin line joining their mid-span positions; unassociated tracks in grey."""
    fig, ax = plt.subplots(figsize=(7, 7), constrained_layout=True)
    cmap = plt.get_cmap("tab10")
    colour_of_radar: dict[int, tuple] = {}
    colour_of_camera: dict[int, tuple] = {}
    for k in range(len(spans)):
        r, c = int(spans.radar_track_id[k]), int(spans.camera_track_id[k])
        colour = colour_of_camera.setdefault(c, cmap(len(colour_of_camera) % 10))
        colour_of_radar.setdefault(r, colour)
    for tid in camera.track_ids():
        tr = camera.track(int(tid))
        colour = colour_of_camera.get(int(tid), "0.6")
        ax.plot(tr.ground[:, 0], tr.ground[:, 1], "--", color=colour, lw=1.5)
        ax.annotate(f"C{int(tid)}", tr.ground[-1], fontsize=7, color=colour)
    for tid in radar.track_ids():
        tr = radar.track(int(tid))
        colour = colour_of_radar.get(int(tid), "0.8")
        ax.plot(tr.x, tr.y, "-", color=colour, lw=1.2, alpha=0.9)
    for k in range(len(spans)):
        mid = 0.5 * (spans.t_start[k] + spans.t_end[k])
        r = radar.track(int(spans.radar_track_id[k]))
        c = camera.track(int(spans.camera_track_id[k]))
        if len(r) and len(c):
            pr = (np.interp(mid, r.t, r.x), np.interp(mid, r.t, r.y))
            pc = (np.interp(mid, c.t, c.ground[:, 0]), np.interp(mid, c.t, c.ground[:, 1]))
            ax.plot([pr[0], pc[0]], [pr[1], pc[1]], ":", color="k", lw=0.8)
    ax.plot([0], [0], marker="^", color="k", ms=10)
    ax.plot([], [], "-", color="k", label="radar track")
    ax.plot([], [], "--", color="k", label="camera track")
    ax.plot([], [], "-", color="0.7", label="not associated")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_title(title or f"{len(spans)} association spans")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_alignment(
    radar: RadarTracks, camera: CameraTracks, radar_id: int, camera_id: int, path: Path, offset_s: float = 0.0
) -> None:
    """One radar track's samples, its positions aligned to the camera's frame times (Eq. 1) and the
    camera track's own positions, x and y against time."""
    r = radar.track(radar_id)
    c = camera.track(camera_id)
    times = c.t - offset_s
    aligned = align_track(r, times)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True, constrained_layout=True)
    for axis, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        ax.plot(r.t, r.x if axis == 0 else r.y, "o", ms=3, label="radar samples")
        ax.plot(times, aligned[:, axis], "x", ms=4, label="radar at camera times")
        ax.plot(times, c.ground[:, axis], ".", ms=3, label="camera")
        ax.set_ylabel(f"{name} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"radar track {radar_id} aligned to camera track {camera_id}")
    axes[1].set_xlabel("t (s, reference clock)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
