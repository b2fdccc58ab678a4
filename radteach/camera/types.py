"""Typed containers passed between the camera teacher's parts and on to the labeler.

Images are OpenCV BGR ``uint8 [H, W, 3]``; pixel coordinates (u right, v down) in pixels of the
full frame; ground positions in world metres on the floor (DESIGN.md); times in seconds on the
session's reference clock. Keypoints are always COCO-17, in COCO's order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from radteach.coco import COCO17_EDGES, COCO17_NAMES, NUM_KEYPOINTS  # noqa: F401 (re-exported)
from radteach.errors import DataFormatError


@dataclass
class Detections:
    """People found in one frame.

    boxes: float32 [n, 4], x0, y0, x1, y1 (px, x1 > x0, y1 > y0).
    scores: float32 [n], detector confidence 0..1.
    """

    boxes: np.ndarray
    scores: np.ndarray

    def __post_init__(self) -> None:
        self.boxes = np.asarray(self.boxes, dtype=np.float32).reshape(-1, 4)
        self.scores = np.asarray(self.scores, dtype=np.float32).reshape(-1)
        if len(self.boxes) != len(self.scores):
            raise ValueError(f"Detections: {len(self.boxes)} boxes but {len(self.scores)} scores")

    def __len__(self) -> int:
        return len(self.boxes)

    @classmethod
    def empty(cls) -> Detections:
        return cls(np.zeros((0, 4), np.float32), np.zeros(0, np.float32))


def check_keypoints(keypoints: np.ndarray, where: str) -> np.ndarray:
    """``float32 [n, 17, 3]`` (u, v, score) or a DataFormatError naming ``where`` and the shape found."""
    kp = np.asarray(keypoints, dtype=np.float32)
    if kp.ndim != 3 or kp.shape[1:] != (NUM_KEYPOINTS, 3):
        raise DataFormatError(f"{where}: expected COCO-17 keypoints [n, 17, 3] (u, v, score), found shape {kp.shape}")
    return kp


_TRACK_FIELDS = ("t", "frame", "track_id", "box", "score", "keypoints", "ground", "activity_prob")


@dataclass
class CameraTracks:
    """Everything the teacher saw: one row per (camera frame, tracked person).

    t: float64 [N], frame time on the reference clock (s).
    frame: int64 [N], camera frame index.
    track_id: int64 [N], stable camera track id (from 1).
    box: float32 [N, 4], x0, y0, x1, y1 (px).
    score: float32 [N], detection confidence.
    keypoints: float32 [N, 17, 3], COCO-17 u, v (px) and score.
    ground: float64 [N, 2], world x, y of the person's foot point on the floor (m), filtered by the
        camera tracker.
    activity_prob: float32 [N, C], class probabilities of the activity model (rows sum to 1).
    classes: the C activity names, in order.
    """

    t: np.ndarray
    frame: np.ndarray
    track_id: np.ndarray
    box: np.ndarray
    score: np.ndarray
    keypoints: np.ndarray
    ground: np.ndarray
    activity_prob: np.ndarray
    classes: tuple[str, ...] = field(default=("walking", "running", "falling", "unknown"))

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=np.float64).reshape(-1)
        n = len(self.t)
        self.frame = np.asarray(self.frame, dtype=np.int64).reshape(n)
        self.track_id = np.asarray(self.track_id, dtype=np.int64).reshape(n)
        self.box = np.asarray(self.box, dtype=np.float32).reshape(n, 4)
        self.score = np.asarray(self.score, dtype=np.float32).reshape(n)
        self.keypoints = np.asarray(self.keypoints, dtype=np.float32).reshape(n, NUM_KEYPOINTS, 3)
        self.ground = np.asarray(self.ground, dtype=np.float64).reshape(n, 2)
        self.classes = tuple(self.classes)
        self.activity_prob = np.asarray(self.activity_prob, dtype=np.float32).reshape(n, len(self.classes))

    def __len__(self) -> int:
        return len(self.t)

    @classmethod
    def empty(cls, classes: tuple[str, ...] = ("walking", "running", "falling", "unknown")) -> CameraTracks:
        return cls(
            np.zeros(0),
            np.zeros(0),
            np.zeros(0),
            np.zeros((0, 4)),
            np.zeros(0),
            np.zeros((0, NUM_KEYPOINTS, 3)),
            np.zeros((0, 2)),
            np.zeros((0, len(classes))),
            classes,
        )

    @property
    def activity(self) -> np.ndarray:
        """int64 [N], arg-max class index."""
        return np.argmax(self.activity_prob, axis=1) if len(self) else np.zeros(0, np.int64)

    def track_ids(self) -> np.ndarray:
        """Distinct track ids, sorted."""
        return np.unique(self.track_id)

    def select(self, rows: np.ndarray) -> CameraTracks:
        """The rows given by a boolean mask or index array, in that order."""
        return CameraTracks(*(getattr(self, f)[rows] for f in _TRACK_FIELDS), classes=self.classes)

    def track(self, track_id: int) -> CameraTracks:
        """One track's rows, in time order."""
        rows = np.flatnonzero(self.track_id == track_id)
        return self.select(rows[np.argsort(self.t[rows], kind="stable")])

    def save(self, path: str | Path) -> Path:
        """Write ``camera_tracks.npz`` (one array per field, plus ``classes``); refuses to overwrite."""
        path = Path(path)
        if path.exists():
            raise FileExistsError(f"{path}: exists; radteach never overwrites a file")
        with open(path, "xb") as f:
            np.savez_compressed(f, classes=np.array(self.classes), **{k: getattr(self, k) for k in _TRACK_FIELDS})
        return path

    @classmethod
    def load(cls, path: str | Path) -> CameraTracks:
        """Read a file written by `save`."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in (*_TRACK_FIELDS, "classes") if k not in z.files]
                if missing:
                    raise DataFormatError(f"{path}: missing arrays {missing}; expected {list(_TRACK_FIELDS)} + classes")
                return cls(*(z[k] for k in _TRACK_FIELDS), classes=tuple(str(c) for c in z["classes"]))
        except (OSError, ValueError) as e:
            raise DataFormatError(f"{path}: not a camera_tracks.npz file ({e})") from e
