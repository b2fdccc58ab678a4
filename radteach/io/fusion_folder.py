"""A folder of camera images with object boxes and one radar point file per image (WaterScenes-like data).

```
root/
  calibration.json      camera {K, dist, width, height} and radar_to_camera {R, t}: the session format's blocks
  images/<stem>.png     (.jpg, .jpeg) every image of the calibration's size
  labels/<stem>.txt     YOLO boxes: "class cx cy w h", normalised to the image size, one object a line;
  classes.txt             optional, the YOLO class names, one a line (line i: class i)
  annotations.json      or COCO boxes instead of labels/: images (id, file_name), annotations (image_id,
                          bbox [x, y, w, h] px, category_id, iscrowd), categories (id, name)
  radar/<stem>.csv      the image's radar points (or .npz with the same names as arrays), radar frame
                          (x right, y forward, z up): x, y, z (m), velocity (m/s, > 0 away; or "doppler"),
                          snr_db (or "snr" / "rcs": whatever strength the sensor gives)
```

An image without a radar file has no radar frame (the data loader drops and counts it); a radar file
with a header and no rows is an empty radar frame. An image without a YOLO label file has no objects
(YOLO's convention). COCO ``iscrowd`` boxes become ``ignore``. Nothing here decodes images.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from radteach.errors import DataFormatError
from radteach.io.points import POINT_DTYPE, points_from_xyz

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
RADAR_COLUMNS = {"velocity": ("velocity", "doppler"), "snr_db": ("snr_db", "snr", "rcs")}


@dataclass
class FolderFrame:
    """One image: stem, image path, boxes float32 [n, 4] (x0, y0, x1, y1 px), labels int64 [n] (class
    index), ignore bool [n], radar: the radar point file or None."""

    stem: str
    image: Path
    boxes: np.ndarray
    labels: np.ndarray
    ignore: np.ndarray
    radar: Path | None


@dataclass
class FusionFolder:
    """root; calibration: the parsed ``calibration.json``; classes: class names by index; frames: sorted by stem."""

    root: Path
    calibration: dict[str, Any]
    classes: tuple[str, ...]
    frames: list[FolderFrame]


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DataFormatError(f"{path}: missing, expected this file of the fusion folder format") from None
    except (OSError, json.JSONDecodeError) as e:
        raise DataFormatError(f"{path}: not readable JSON ({e})") from None


def read_radar_points(path: str | Path) -> np.ndarray:
    """`POINT_DTYPE` [n] of a radar point file (.csv with a header row, or .npz), module docstring."""
    path = Path(path)
    if path.suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as z:
                cols = {k: np.asarray(z[k], dtype=np.float64).reshape(-1) for k in z.files}
        except (OSError, ValueError) as e:
            raise DataFormatError(f"{path}: not a readable .npz file ({e})") from None
    else:
        try:
            lines = [line for line in path.read_text().splitlines() if line.strip()]
            header = [h.strip() for h in lines[0].split(",")] if lines else []
            data = np.loadtxt(lines[1:], delimiter=",", ndmin=2) if len(lines) > 1 else np.zeros((0, len(header)))
        except (OSError, ValueError) as e:
            raise DataFormatError(f"{path}: not a CSV of numbers with a header row ({e})") from None
        if data.size and data.shape[1] != len(header):
            raise DataFormatError(f"{path}: rows have {data.shape[1]} values, expected {len(header)} like the header")
        cols = {h: data[:, i] if data.size else np.zeros(0) for i, h in enumerate(header)}
    picked = {}
    for name, aliases in {"x": ("x",), "y": ("y",), "z": ("z",), **RADAR_COLUMNS}.items():
        found = next((a for a in aliases if a in cols), None)
        if found is None:
            raise DataFormatError(
                f"{path}: no column {' / '.join(aliases)} (has {', '.join(sorted(cols)) or 'none'}), "
                "expected x, y, z, velocity, snr_db"
            )
        picked[name] = cols[found]
    n = {len(v) for v in picked.values()}
    if len(n) != 1:
        raise DataFormatError(f"{path}: columns of different lengths {sorted(n)}, expected one value per point")
    if not all(np.isfinite(v).all() for v in picked.values()):
        raise DataFormatError(f"{path}: non-finite values, expected finite numbers")
    if not next(iter(n)):
        return np.zeros(0, POINT_DTYPE)
    return points_from_xyz(picked["x"], picked["y"], picked["z"], picked["velocity"], picked["snr_db"], 0, 0.0)


def _yolo(path: Path, width: int, height: int, num_classes: int | None) -> tuple[np.ndarray, np.ndarray]:
    boxes, labels = [], []
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        try:
            values = [float(v) for v in parts]
        except ValueError:
            values = []
        if len(values) != 5 or values[0] != int(values[0]) or values[0] < 0:
            raise DataFormatError(f"{path}:{i}: {line.strip()!r}, expected 'class cx cy w h' (class an integer >= 0)")
        if num_classes is not None and values[0] >= num_classes:
            raise DataFormatError(f"{path}:{i}: class {int(values[0])}, expected < {num_classes} (classes.txt)")
        c, cx, cy, w, h = values
        boxes.append([(cx - w / 2) * width, (cy - h / 2) * height, (cx + w / 2) * width, (cy + h / 2) * height])
        labels.append(int(c))
    return np.asarray(boxes, np.float32).reshape(-1, 4), np.asarray(labels, np.int64)


def _coco(path: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], tuple[str, ...]]:
    d = _json(path)
    try:
        categories = sorted(d["categories"], key=lambda c: c["id"])
        index = {int(c["id"]): k for k, c in enumerate(categories)}
        names = {int(im["id"]): Path(str(im["file_name"])).stem for im in d["images"]}
        rows: dict[str, list] = {stem: [] for stem in names.values()}
        for a in d.get("annotations", []):
            x, y, w, h = (float(v) for v in a["bbox"])
            rows[names[int(a["image_id"])]].append(
                ([x, y, x + w, y + h], index[int(a["category_id"])], bool(a.get("iscrowd", 0)))
            )
    except (KeyError, TypeError, ValueError) as e:
        raise DataFormatError(
            f"{path}: {type(e).__name__} {e}, expected COCO images (id, file_name), annotations (image_id, "
            "bbox, category_id) and categories (id, name) with matching ids"
        ) from None
    out = {
        stem: (
            np.asarray([r[0] for r in rs], np.float32).reshape(-1, 4),
            np.asarray([r[1] for r in rs], np.int64),
            np.asarray([r[2] for r in rs], bool),
        )
        for stem, rs in rows.items()
    }
    return out, tuple(str(c.get("name", c["id"])) for c in categories)


def read_fusion_folder(root: str | Path) -> FusionFolder:
    """Parse a fusion folder (module docstring); raises DataFormatError naming the file that is wrong."""
    root = Path(root)
    calib = _json(root / "calibration.json")
    try:
        width, height = int(calib["camera"]["width"]), int(calib["camera"]["height"])
    except (KeyError, TypeError, ValueError):
        raise DataFormatError(
            f"{root / 'calibration.json'}: no camera.width / height, expected the image size"
        ) from None
    images = sorted(p for p in (root / "images").glob("*") if p.suffix.lower() in IMAGE_SUFFIXES)
    if not images:
        raise DataFormatError(f"{root / 'images'}: no .png / .jpg images, expected one image per frame")
    coco_path, labels_dir = root / "annotations.json", root / "labels"
    if coco_path.is_file() == labels_dir.is_dir():
        raise DataFormatError(
            f"{root}: expected either labels/ (YOLO) or annotations.json (COCO), found both or neither"
        )
    if coco_path.is_file():
        coco, classes = _coco(coco_path)
    else:
        coco = None
        names_path = root / "classes.txt"
        classes = (
            tuple(n.strip() for n in names_path.read_text().splitlines() if n.strip()) if names_path.is_file() else ()
        )
    frames = []
    for image in images:
        stem = image.stem
        if coco is not None:
            boxes, labels, ignore = coco.get(
                stem, (np.zeros((0, 4), np.float32), np.zeros(0, np.int64), np.zeros(0, bool))
            )
        else:
            path = labels_dir / f"{stem}.txt"
            boxes, labels = (
                _yolo(path, width, height, len(classes) or None)
                if path.is_file()
                else (np.zeros((0, 4), np.float32), np.zeros(0, np.int64))
            )
            ignore = np.zeros(len(labels), bool)
        radar = next((p for p in (root / "radar" / f"{stem}.csv", root / "radar" / f"{stem}.npz") if p.is_file()), None)
        frames.append(FolderFrame(stem, image, boxes, labels, ignore, radar))
    if coco is None and not classes:
        top = max((int(f.labels.max()) for f in frames if len(f.labels)), default=0)
        classes = tuple(f"class_{i}" for i in range(top + 1))
    return FusionFolder(root, calib, classes, frames)
