"""What the fusion detectors see in a fusion_det run's sessions (experiments/fusion_tables.md, "What limits").

``python experiments/fusion_data_stats.py RUN_DIR/config.yaml [split]`` prints, per session of the split (default
test), with the run's radar settings and with ``radar.clutter_removal`` off: camera brightness (mean, 99th
percentile, mean inside / outside the person boxes, DN of 255), box heights, and how many person boxes have at
least one radar point inside, with 1 or 4 radar frames accumulated, the points per frame and the fraction of
points inside person boxes. Reads the run's cache (simulates or runs the radar front end where missing).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from radteach.config import config_dir
from radteach.data.radar_image import RadarImager, RadarImageSettings, align_frames
from radteach.eval.camera_truth import camera_truth
from radteach.io.session import load_ground_truth, load_session
from radteach.radar.frame_points import FramePoints
from radteach.tasks.common import simulated_sessions
from radteach.tasks.fusion_det import session_seeds
from radteach.tasks.prepare_points import prepare_points


def radar_coverage(session, points: FramePoints, truth, stride: int, accumulate: int) -> dict[str, float]:
    """Fraction of person boxes with a point inside, points per frame, fraction of points in person boxes."""
    imager = RadarImager.from_calibration(session.calibration, RadarImageSettings())
    radar_of = align_frames(session.camera_times, points.t, 0.05)
    hit = boxes = n_points = n_inside = frames = 0
    for i in range(0, session.num_camera_frames, stride):
        r = int(radar_of[i])
        rows = np.flatnonzero((truth.frame == i) & ~truth.ignore)
        if r < 0 or not len(rows):
            continue
        proj = [imager.project(points.frame(k)) for k in range(max(0, r - accumulate + 1), r + 1)]
        col, row = np.concatenate([p.col for p in proj]), np.concatenate([p.row for p in proj])
        inside = np.zeros(len(col), bool)
        for b in truth.box[rows]:
            m = (col >= b[0]) & (col <= b[2]) & (row >= b[1]) & (row <= b[3])
            hit, inside = hit + bool(m.any()), inside | m
        boxes, frames, n_points, n_inside = boxes + len(rows), frames + 1, n_points + len(col), n_inside + inside.sum()
    return {
        "boxes_with_point": round(hit / max(boxes, 1), 3),
        "points_per_frame": round(n_points / max(frames, 1), 1),
        "points_in_boxes": round(float(n_inside) / max(n_points, 1), 3),
    }


def camera_stats(session, truth, stride: int) -> dict[str, float]:
    """Mean and 99th-percentile pixel (DN), mean inside / outside person boxes, median box height (px)."""
    means, inside, outside, heights = [], [], [], []
    for i, _, img in session.iter_camera_frames(0, session.num_camera_frames):
        if i % (5 * stride):
            continue
        grey = img.astype(np.float32).mean(axis=2)
        means.append(np.percentile(grey, [50, 99]).tolist() + [grey.mean()])
        mask = np.zeros(grey.shape, bool)
        for b in truth.box[(truth.frame == i) & ~truth.ignore].astype(int):
            mask[max(b[1], 0) : b[3], max(b[0], 0) : b[2]] = True
            heights.append(b[3] - b[1])
        if mask.any():
            inside.append(grey[mask].mean())
            outside.append(grey[~mask].mean())
    m = np.asarray(means)
    return {
        "mean_dn": round(float(m[:, 2].mean()), 1),
        "p99_dn": round(float(m[:, 1].mean()), 1),
        "person_dn": round(float(np.mean(inside)), 1) if inside else None,
        "background_dn": round(float(np.mean(outside)), 1) if outside else None,
        "box_height_px": float(np.median(heights)) if heights else None,
    }


def main(config: Path, split: str = "test") -> dict:
    cfg = OmegaConf.load(config)
    fd = cfg.fusion_det
    seeds = session_seeds(int(fd.sessions.first_seed), OmegaConf.to_container(fd.sessions, resolve=True))[split]
    stride = int(fd.frame_stride)
    out = {}
    for env_name in fd.envs:
        env = OmegaConf.load(config_dir() / "env" / f"{env_name}.yaml")
        paths = simulated_sessions(cfg, seeds, env=env, progress=False)
        row: dict = {}
        for removal in (bool(cfg.radar.clutter_removal), not bool(cfg.radar.clutter_removal)):
            radar_cfg = OmegaConf.to_container(cfg.radar, resolve=True) | {"clutter_removal": removal}
            if removal:
                radar_cfg["clutter_map_s"] = None  # the mean over loops replaces the running static map
            points = prepare_points(paths, radar_cfg, Path(str(cfg.cache_dir)) / "frame_points", workers=1)
            for path, pts in zip(paths, points, strict=True):
                session = load_session(path)
                truth = camera_truth(session, load_ground_truth(session))
                fp = FramePoints.load(pts)
                if session.name not in row:
                    row[session.name] = {"camera": camera_stats(session, truth, stride)}
                entry = row[session.name]
                for acc in (1, 4):
                    key = f"radar (clutter_removal={removal}, {acc} frame{'s' if acc > 1 else ''})"
                    entry[key] = radar_coverage(session, fp, truth, stride, acc)
        out[env_name] = row
        print(env_name, json.dumps(row), flush=True)
    return out


if __name__ == "__main__":
    main(Path(sys.argv[1]), *(sys.argv[2:3]))
