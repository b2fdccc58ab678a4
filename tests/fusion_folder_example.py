"""A tiny fusion folder (data_schema/fusion_folder.md) in either label variant, for the tests."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

CALIB = {
    "camera": {
        "K": [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0], [0.0, 0.0, 1.0]],
        "dist": [0.0] * 5,
        "width": 64,
        "height": 48,
    },
    "radar_to_camera": {"R": [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]], "t": [0.0, 0.0, 0.0]},
}


def make_folder(root: Path, labels: str = "yolo") -> Path:
    """a: one person and one radar point straight ahead; b: a car half outside the image, radar as .npz with
    TI-style names; c: no labels, no radar file."""
    (root / "images").mkdir(parents=True)
    (root / "radar").mkdir()
    (root / "calibration.json").write_text(json.dumps(CALIB))
    rng = np.random.default_rng(0)
    for stem in "abc":
        cv2.imwrite(str(root / "images" / f"{stem}.png"), rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    (root / "radar" / "a.csv").write_text("x,y,z,velocity,snr_db\n0.0,2.0,0.0,1.0,20.0\n")
    np.savez(root / "radar" / "b.npz", x=[0.5, 0.0], y=[4.0, -1.0], z=[0.2, 0.0], doppler=[-2.0, 0.0], rcs=[5.0, 1.0])
    if labels == "yolo":
        (root / "labels").mkdir()
        (root / "classes.txt").write_text("person\ncar\n")
        (root / "labels" / "a.txt").write_text("0 0.5 0.5 0.25 0.5\n")
        (root / "labels" / "b.txt").write_text("1 0.95 0.5 0.2 0.25\n\n")
    else:
        coco = {
            "images": [
                {"id": 7, "file_name": "a.png"},
                {"id": 8, "file_name": "b.png"},
                {"id": 9, "file_name": "c.png"},
            ],
            "annotations": [
                {"image_id": 7, "bbox": [24, 12, 16, 24], "category_id": 3, "iscrowd": 0},
                {"image_id": 7, "bbox": [0, 0, 10, 10], "category_id": 3, "iscrowd": 1},
                {"image_id": 8, "bbox": [54.4, 18, 12.8, 12], "category_id": 5},
            ],
            "categories": [{"id": 5, "name": "car"}, {"id": 3, "name": "person"}],
        }
        (root / "annotations.json").write_text(json.dumps(coco))
    return root
