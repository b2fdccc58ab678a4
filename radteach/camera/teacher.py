"""The camera teacher: detect → pose → ground position → camera tracks → activity, over a session.

`Teacher(detector, pose, activity, settings).run(session)` returns `CameraTracks` (DESIGN.md's
interface). The three models are any objects with the protocols of `camera.detect`, `camera.pose`
and `camera.activity`, chosen by config and swappable one at a time. Frames are read one at a time
and processed in batches; tracking runs frame by frame on the floor; broken-off tracks are then
joined (`radteach.camera.stitch`), and activity is classified per track once the whole track is
known (the teacher labels a recording offline, so its windows may be centred on the frame they label).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from radteach.camera.calib import camera_centre_world, person_ground_positions
from radteach.camera.stitch import StitchSettings, box_appearance, stitch_tracks
from radteach.camera.track import GroundTracker, GroundTrackerSettings
from radteach.camera.types import CameraTracks, Detections
from radteach.errors import ConfigError
from radteach.io.session import Session


class Detector(Protocol):
    def detect(self, images: list[np.ndarray]) -> list[Detections]: ...


class PoseEstimator(Protocol):
    def estimate(self, images: list[np.ndarray], detections: list[Detections]) -> list[np.ndarray]: ...


class ActivityModel(Protocol):
    classes: tuple[str, ...]

    def classify(
        self, keypoints: np.ndarray, boxes: np.ndarray, ground: np.ndarray, times: np.ndarray
    ) -> np.ndarray: ...


@dataclass
class TeacherSettings:
    """Teacher settings (config group ``teacher``).

    batch_size: frames per detector / pose batch.
    min_track_frames: camera tracks with fewer frames are dropped (flicker, false alarms).
    tracker: the ground-plane tracker (`GroundTrackerSettings`).
    stitch: joining broken-off tracks afterwards (`radteach.camera.stitch.StitchSettings`); None: off.
    """

    batch_size: int = 8
    min_track_frames: int = 8
    tracker: GroundTrackerSettings = field(default_factory=GroundTrackerSettings)
    stitch: StitchSettings | None = field(default_factory=StitchSettings)

    def __post_init__(self) -> None:
        for name in ("batch_size", "min_track_frames"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ConfigError(f"teacher.{name} is {value!r}, expected an integer >= 1")


# Called per frame with (frame index, t, image, detections, keypoints [n, 17, 3]); evaluation uses it.
FrameHook = Callable[[int, float, np.ndarray, Detections, np.ndarray], None]


class Teacher:
    """Camera teacher built from a detector, a pose estimator and an activity model."""

    def __init__(
        self,
        detector: Detector,
        pose: PoseEstimator,
        activity: ActivityModel,
        settings: TeacherSettings | None = None,
    ) -> None:
        self.detector = detector
        self.pose = pose
        self.activity = activity
        self.settings = settings or TeacherSettings()

    def run(
        self,
        session: Session,
        progress: Callable[[int, int], None] | None = None,
        on_frame: FrameHook | None = None,
        stop: int | None = None,
    ) -> CameraTracks:
        """Camera tracks of ``session`` (frames ``0 .. stop-1``, default all).

        progress(done, total) is called after every batch; on_frame sees every frame's raw detections.
        """
        calib = session.calibration
        tracker = GroundTracker(self.settings.tracker, camera_centre_world(calib)[:2])
        total = session.num_camera_frames if stop is None else min(stop, session.num_camera_frames)
        rows: dict[str, list] = {k: [] for k in ("t", "frame", "id", "box", "score", "kp", "ground", "look")}
        batch: list[tuple[int, float, np.ndarray]] = []

        def flush() -> None:
            images = [img for _, _, img in batch]
            dets = self.detector.detect(images)
            kps = self.pose.estimate(images, dets)
            for (index, t, img), det, kp in zip(batch, dets, kps, strict=True):
                if on_frame is not None:
                    on_frame(index, t, img, det, kp)
                ground = person_ground_positions(calib, det.boxes, kp) if len(det) else np.zeros((0, 2))
                ids = tracker.update(t, ground)
                filtered = tracker.filtered_xy
                for i in np.flatnonzero(ids > 0):
                    rows["t"].append(t)
                    rows["frame"].append(index)
                    rows["id"].append(ids[i])
                    rows["box"].append(det.boxes[i])
                    rows["score"].append(det.scores[i])
                    rows["kp"].append(kp[i])
                    rows["ground"].append(filtered[i])
                    if self.settings.stitch is not None:
                        rows["look"].append(box_appearance(img, det.boxes[i]))
            if progress is not None:
                progress(batch[-1][0] + 1, total)
            batch.clear()

        for item in session.iter_camera_frames(0, total):
            batch.append(item)
            if len(batch) == self.settings.batch_size:
                flush()
        if batch:
            flush()
        return self._classify(rows)

    def _classify(self, rows: dict[str, list]) -> CameraTracks:
        classes = tuple(self.activity.classes)
        n = len(rows["t"])
        if n == 0:
            return CameraTracks.empty(classes)
        t = np.asarray(rows["t"])
        ids = np.asarray(rows["id"])
        box = np.asarray(rows["box"], dtype=np.float32)
        kp = np.asarray(rows["kp"], dtype=np.float32)
        ground = np.asarray(rows["ground"], dtype=np.float64)
        if self.settings.stitch is not None:
            ids = stitch_tracks(t, ids, ground, np.asarray(rows["look"]), self.settings.stitch)
        prob = np.zeros((n, len(classes)), dtype=np.float32)
        keep = np.zeros(n, dtype=bool)
        for track_id in np.unique(ids):
            r = np.flatnonzero(ids == track_id)
            r = r[np.argsort(t[r], kind="stable")]
            if len(r) < self.settings.min_track_frames:
                continue
            prob[r] = self.activity.classify(kp[r], box[r], ground[r], t[r])
            keep[r] = True
        tracks = CameraTracks(t, rows["frame"], ids, box, rows["score"], kp, ground, prob, classes)
        return tracks.select(np.flatnonzero(keep))
