"""Camera frames with their radar pseudo-images and object boxes, for the fusion detectors (`models.yolox`).

`load_fusion_session` reads one session: its camera frames (every ``frame_stride``-th), the radar
frame nearest in time to each (`data.radar_image.align_frames`; camera frames without one are dropped
and counted), that frame's points projected through the session's calibration, and the boxes of the
frame from a `DetectionTargets` (built from any object with CameraTruth's ``frame``, ``box`` and
``ignore``, so this module never knows where the boxes came from). The radar points are kept as
projected pixels and drawn when an item is read, so a flipped frame gets a flipped radar image. Each
frame's radar clusters also become image boxes (`data.radar_proposals`), the RCF-style detector's radar
proposals.
`load_fusion_folder` does the same for a folder of images with boxes and one radar point file per
image (`radteach.io.fusion_folder`: real camera–radar detection data).

Counts (`FusionSession.stats`): camera frames read, dropped without a radar frame, kept, kept with no radar
point to draw (an all-zero radar image); radar points drawn, behind the camera, outside the image; radar
clusters proposed as boxes, behind the camera, outside the image; boxes clipped to the image and boxes
dropped because nothing of them is inside it. Never a silent loss.

Items (`FusionFrames`): ``image`` float32 [3, H, W] RGB in [0, 1], ``radar_image`` float32 [3, H, W],
``radar_points`` float32 [p, 5] (x, y, z, velocity, snr_db of the drawn points, far first) and
``radar_pixels`` int64 [p, 2] (their col, row) for a learned point encoder, ``boxes`` float32 [n, 4]
(x0, y0, x1, y1 px), ``labels`` int64 [n], ``ignore`` bool [n], ``radar_boxes`` float32 [k, 4] (the radar
clusters' boxes, px), ``meta`` (session, camera frame, group).
Batches (`collate_detection`) are what `FusionDetectionSystem` reads.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from radteach.data.radar_image import ProjectedPoints, RadarImager, RadarImageSettings, align_frames
from radteach.data.radar_proposals import RadarProposalSettings, radar_proposals
from radteach.errors import ConfigError, DataFormatError
from radteach.io.fusion_folder import FusionFolder, read_radar_points
from radteach.io.session import Session
from radteach.radar.frame_points import FramePoints


@dataclass
class DetectionTargets:
    """One row per (camera frame, object): frame int64 [N] (camera frame number), box float32 [N, 4]
    (x0, y0, x1, y1 px), label int64 [N] (class index), ignore bool [N] (neither for nor against)."""

    frame: np.ndarray
    box: np.ndarray
    label: np.ndarray
    ignore: np.ndarray

    def __post_init__(self) -> None:
        self.frame = np.asarray(self.frame, dtype=np.int64).reshape(-1)
        n = len(self.frame)
        self.box = np.asarray(self.box, dtype=np.float32).reshape(n, 4)
        self.label = np.asarray(self.label, dtype=np.int64).reshape(n)
        self.ignore = np.asarray(self.ignore, dtype=bool).reshape(n)

    @classmethod
    def from_truth(cls, truth: Any, label: int = 0) -> DetectionTargets:
        """From any object with CameraTruth's ``frame``, ``box`` and ``ignore`` (every row class ``label``)."""
        return cls(truth.frame, truth.box, np.full(len(truth.frame), label), truth.ignore)

    @classmethod
    def from_camera_tracks(cls, tracks: Any, label: int = 0) -> DetectionTargets:
        """From the camera teacher's tracks (`camera.types.CameraTracks`: ``frame``, ``box``): the
        teacher–student variant's targets, every confirmed track box an object of class ``label``."""
        n = len(tracks.frame)
        return cls(tracks.frame, tracks.box, np.full(n, label), np.zeros(n, dtype=bool))


@dataclass
class FusionSession:
    """One session's kept frames, in memory.

    name, group: the session's name and the group its results are reported under. frames: uint8
    [N, H, W, 3] BGR. camera_frame: int64 [N], the camera frame numbers. radar: per frame the
    `ProjectedPoints` of its radar frame. boxes, labels, ignore: per frame [n, 4] / [n] / [n].
    imager: draws the radar images. stats: the counts of the module docstring. radar_boxes: per frame
    float32 [k, 4], its radar clusters' boxes (`data.radar_proposals`). rd: float16 [F, D, R] the range-Doppler
    maps of the session's radar frames (dB; `FramePoints.rd`), rd_range_m: float32 [R], radar_frame: int64
    [N] each kept frame's radar frame; all None without maps.
    """

    name: str
    group: str
    frames: np.ndarray
    camera_frame: np.ndarray
    radar: list[ProjectedPoints]
    boxes: list[np.ndarray]
    labels: list[np.ndarray]
    ignore: list[np.ndarray]
    imager: RadarImager
    stats: dict[str, int] = field(default_factory=dict)
    radar_boxes: list[np.ndarray] = field(default_factory=list)
    rd: np.ndarray | None = None
    rd_range_m: np.ndarray | None = None
    radar_frame: np.ndarray | None = None

    def rd_window(self, i: int, frames: int) -> np.ndarray:
        """float32 [frames, D, R]: the range-Doppler maps of kept frame ``i``'s radar frame and the ``frames`` − 1
        before it (the session's first map repeated before its start)."""
        if self.rd is None or self.radar_frame is None:
            raise ConfigError(f"{self.name}: the session has no range-Doppler maps, expected FramePoints with keep_rd")
        j = int(self.radar_frame[i])
        rows = np.clip(np.arange(j - frames + 1, j + 1), 0, None)
        return self.rd[rows].astype(np.float32)

    def __len__(self) -> int:
        return len(self.frames)


def _clip_boxes(box: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxes clipped to the image and a mask of those with at least 1 px of width and height left."""
    b = box.copy()
    b[:, 0::2] = b[:, 0::2].clip(0, width)
    b[:, 1::2] = b[:, 1::2].clip(0, height)
    return b, ((b[:, 2] - b[:, 0]) >= 1) & ((b[:, 3] - b[:, 1]) >= 1)


STAT_KEYS = (
    "camera_frames",
    "frames_without_radar",
    "frames",
    "frames_without_points",
    "points_drawn",
    "points_behind",
    "points_outside",
    "clusters",
    "clusters_behind",
    "clusters_outside",
    "boxes_clipped",
    "boxes_dropped",
)


class _Collector:
    """Accumulates kept frames and the counts of the module docstring."""

    def __init__(self, imager: RadarImager, proposals: RadarProposalSettings | None = None):
        self.imager = imager
        self.proposal_settings = proposals or RadarProposalSettings()
        self.radar_boxes: list[np.ndarray] = []
        self.stats = dict.fromkeys(STAT_KEYS, 0)
        self.frames: list[np.ndarray] = []
        self.numbers: list[int] = []
        self.radar: list[ProjectedPoints] = []
        self.boxes: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.ignore: list[np.ndarray] = []

    def add(self, number: int, image: np.ndarray, points: Any, box: np.ndarray, label: np.ndarray, ignore: Any):
        proj = self.imager.project(points)
        s = self.imager.settings
        clusters = radar_proposals(points, self.imager.calib, self.proposal_settings, s.min_depth_m, s.border_margin)
        self.stats["clusters"] += len(clusters)
        self.stats["clusters_behind"] += clusters.behind
        self.stats["clusters_outside"] += clusters.outside
        self.radar_boxes.append(clusters.boxes)
        clipped, ok = _clip_boxes(box, self.imager.width, self.imager.height)
        self.stats["boxes_clipped"] += int(np.count_nonzero(np.any(clipped != box, axis=1) & ok))
        self.stats["boxes_dropped"] += int(np.count_nonzero(~ok))
        self.stats["frames_without_points"] += int(len(proj) == 0)  # kept: an empty radar image is what it saw
        self.stats["points_drawn"] += len(proj)
        self.stats["points_behind"] += proj.behind
        self.stats["points_outside"] += proj.outside
        self.frames.append(image)
        self.numbers.append(number)
        self.radar.append(proj)
        self.boxes.append(clipped[ok])
        self.labels.append(np.asarray(label, np.int64)[ok])
        self.ignore.append(np.asarray(ignore, bool)[ok])

    def session(self, name: str, group: str) -> FusionSession:
        self.stats["frames"] = len(self.frames)
        return FusionSession(
            name=name,
            group=group,
            frames=np.stack(self.frames),
            camera_frame=np.asarray(self.numbers, dtype=np.int64),
            radar=self.radar,
            boxes=self.boxes,
            labels=self.labels,
            ignore=self.ignore,
            imager=self.imager,
            stats=self.stats,
            radar_boxes=self.radar_boxes,
        )


def load_fusion_session(
    session: Session,
    points: FramePoints,
    targets: DetectionTargets,
    settings: RadarImageSettings | None = None,
    frame_stride: int = 1,
    group: str = "",
    proposals: RadarProposalSettings | None = None,
) -> FusionSession:
    """Read one session (module docstring); ``proposals``: how radar clusters become boxes. Raises
    DataFormatError when no camera frame has a radar frame within ``settings.max_dt_s`` (recordings that do
    not overlap in time)."""
    settings = settings or RadarImageSettings()
    if int(frame_stride) < 1:
        raise ConfigError(f"frame_stride is {frame_stride}, expected an integer >= 1")
    if len(points) != session.num_radar_frames:
        raise DataFormatError(
            f"{session.path}: {len(points)} radar point frames, expected {session.num_radar_frames} (one per frame)"
        )
    width, height = session.camera_size
    imager = RadarImager.from_calibration(session.calibration, settings, where=f"{session.path}/calibration.json")
    if (imager.width, imager.height) != (width, height):
        raise DataFormatError(
            f"{session.path}: calibration is for {imager.width}x{imager.height} px images, expected the camera's "
            f"{width}x{height}"
        )
    radar_of = align_frames(session.camera_times, points.t, settings.max_dt_s)
    wanted = np.arange(0, session.num_camera_frames, int(frame_stride))
    if not (radar_of[wanted] >= 0).any():
        cam, rad = session.camera_times, points.t
        raise DataFormatError(
            f"{session.path}: no camera frame has a radar frame within {settings.max_dt_s} s (camera "
            f"{cam[0]:.2f}..{cam[-1]:.2f} s, radar {rad[0] if len(rad) else float('nan'):.2f}.."
            f"{rad[-1] if len(rad) else float('nan'):.2f} s), expected recordings that overlap in time"
        )
    kept = wanted[radar_of[wanted] >= 0]
    keep = set(kept.tolist())
    out = _Collector(imager, proposals)
    out.stats["camera_frames"] = len(wanted)
    out.stats["frames_without_radar"] = len(wanted) - len(keep)
    for i, _, img in session.iter_camera_frames(0, int(wanted[-1]) + 1):
        if i in keep:
            rows = np.flatnonzero(targets.frame == i)
            out.add(
                i, img, points.frame(int(radar_of[i])), targets.box[rows], targets.label[rows], targets.ignore[rows]
            )
    result = out.session(session.name, group)
    if points.rd is not None:
        result.rd, result.rd_range_m, result.radar_frame = points.rd, points.rd_range_m, radar_of[kept]
    return result


def load_fusion_folder(
    folder: FusionFolder,
    settings: RadarImageSettings | None = None,
    group: str | None = None,
    proposals: RadarProposalSettings | None = None,
) -> FusionSession:
    """Read a fusion folder (`radteach.io.fusion_folder`: images, boxes, one radar file per image) as one
    `FusionSession` (``name``: the folder's name; ``group``: default the same). Images without a radar
    file are dropped and counted; an image of another size than the calibration's is an error."""
    where = folder.root / "calibration.json"
    imager = RadarImager.from_dict(folder.calibration, settings or RadarImageSettings(), where=str(where))
    out = _Collector(imager, proposals)
    out.stats["camera_frames"] = len(folder.frames)
    for i, frame in enumerate(folder.frames):
        if frame.radar is None:
            out.stats["frames_without_radar"] += 1
            continue
        img = cv2.imread(str(frame.image), cv2.IMREAD_COLOR)
        if img is None:
            raise DataFormatError(f"{frame.image}: OpenCV cannot read it, expected a PNG or JPEG image")
        if img.shape[:2] != (imager.height, imager.width):
            raise DataFormatError(
                f"{frame.image}: image is {img.shape[1]}x{img.shape[0]}, expected {imager.width}x{imager.height} "
                f"({where.name} camera.width x height)"
            )
        out.add(i, img, read_radar_points(frame.radar), frame.boxes, frame.labels, frame.ignore)
    if not out.frames:
        raise DataFormatError(f"{folder.root}: no image has a radar file in radar/, expected <stem>.csv or .npz")
    return out.session(folder.root.name, folder.root.name if group is None else group)


def points_in_boxes(boxes: np.ndarray, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """bool [k, n]: whether point ``(col[j], row[j])`` (px) lies in box ``boxes[i]`` (x0, y0, x1, y1 px)."""
    b = np.asarray(boxes, np.float32).reshape(-1, 4)[:, :, None]
    x, y = np.asarray(col, np.float32)[None], np.asarray(row, np.float32)[None]
    return (x >= b[:, 0]) & (x <= b[:, 2]) & (y >= b[:, 1]) & (y <= b[:, 3])


def without_people(
    proj: ProjectedPoints, radar_boxes: np.ndarray, people: np.ndarray
) -> tuple[ProjectedPoints, np.ndarray]:
    """``proj`` without the points whose pixel lies in one of the boxes ``people`` [k, 4] (x0, y0, x1, y1 px),
    and ``radar_boxes`` without those whose centre does."""
    if not len(people):
        return proj, radar_boxes
    keep = ~points_in_boxes(people, proj.col, proj.row).any(axis=0)
    centre = (radar_boxes[:, :2] + radar_boxes[:, 2:]) / 2
    kept = ProjectedPoints(
        proj.col[keep], proj.row[keep], proj.values[keep], proj.features[keep], proj.behind, proj.outside
    )
    return kept, radar_boxes[~points_in_boxes(people, centre[:, 0], centre[:, 1]).any(axis=0)]


class FusionFrames(Dataset):
    """All frames of ``sessions`` (same image size); ``augment``: a horizontal flip of half the items
    (camera image, radar image and boxes together), drawn from a generator seeded with ``seed``.

    camera_dropout / radar_dropout (training only, with ``augment``): the share of items whose camera image
    is black (a camera disabled or blind at night) or whose radar is empty (no image, points or radar
    boxes), as in the RCF paper's training mix (1,617 frames without camera, 348 without radar). A fusion
    detector then has to find people from the radar alone now and then, instead of learning to ignore it
    where the camera suffices; a camera-only detector sees the same black frames.

    person_radar_dropout (training only, with ``augment``): the share of person boxes whose radar points
    (and the radar boxes centred in them) are removed, a person the radar misses while it sees the rest (still
    long enough to fade into the static map, occluded, out of the beam): otherwise every training person has
    points and a fusion detector learns to need them (experiments/fusion_tables.md, runs 11 and 13).

    doppler_frames: with K > 0 every item also carries ``radar_rd`` float32 [K, D, R], the range-Doppler maps
    of its radar frame and the K − 1 before (`FusionSession.rd_window`; a horizontal flip leaves them as they
    are, a dropped radar makes them the floor value).
    """

    def __init__(
        self,
        sessions: Sequence[FusionSession],
        augment: bool = False,
        seed: int = 0,
        camera_dropout: float = 0.0,
        radar_dropout: float = 0.0,
        doppler_frames: int = 0,
        person_radar_dropout: float = 0.0,
    ):
        shares = {
            "camera_dropout": camera_dropout,
            "radar_dropout": radar_dropout,
            "person_radar_dropout": person_radar_dropout,
        }
        for name, value in shares.items():
            if not 0.0 <= float(value) < 1.0:
                raise ConfigError(f"fusion_det.{name} is {value!r}, expected a share in [0, 1)")
        if not sessions:
            raise DataFormatError("FusionFrames: no sessions given, expected at least one")
        sizes = {s.frames.shape[1:] for s in sessions}
        if len(sizes) != 1:
            raise DataFormatError(f"FusionFrames: sessions with frames of sizes {sorted(sizes)}, expected one size")
        self.sessions = list(sessions)
        self.index = [(k, i) for k, s in enumerate(self.sessions) for i in range(len(s))]
        self.augment = augment
        self.camera_dropout, self.radar_dropout = float(camera_dropout), float(radar_dropout)
        self.person_radar_dropout = float(person_radar_dropout)
        self.doppler_frames = int(doppler_frames)
        if self.doppler_frames:
            lacking = [s.name for s in self.sessions if s.rd is None]
            if lacking:
                raise ConfigError(
                    f"{lacking[0]}: no range-Doppler maps, expected them for doppler_frames {self.doppler_frames} "
                    "(fusion folders carry none: use a student without radar_doppler_frames)"
                )
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        """Restart the augmentation's random stream from ``seed``."""
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, n: int) -> dict[str, Any]:
        k, i = self.index[n]
        s = self.sessions[k]
        image = s.frames[i][..., ::-1].transpose(2, 0, 1).astype(np.float32) / 255.0  # BGR → RGB, [3, H, W]
        proj = s.radar[i]
        boxes = s.boxes[i].copy()
        radar_boxes = s.radar_boxes[i].copy() if s.radar_boxes else np.zeros((0, 4), np.float32)
        if self.augment and self.person_radar_dropout:
            people = boxes[~s.ignore[i]]
            missed = people[self.rng.random(len(people)) < self.person_radar_dropout]
            proj, radar_boxes = without_people(proj, radar_boxes, missed)
        radar = s.imager.draw(proj)
        points = proj.features.copy()
        pixels = np.column_stack([proj.col, proj.row]).astype(np.int64)
        rd = s.rd_window(i, self.doppler_frames) if self.doppler_frames else None
        if self.augment and self.rng.random() < 0.5:
            width = image.shape[2]
            image, radar = image[:, :, ::-1], radar[:, :, ::-1]
            boxes[:, [0, 2]] = width - boxes[:, [2, 0]]
            radar_boxes[:, [0, 2]] = width - radar_boxes[:, [2, 0]]
            pixels[:, 0] = width - 1 - pixels[:, 0]
            points[:, 0] = -points[:, 0]  # the mirrored scene: radar x (right) changes sign
        if self.augment and self.camera_dropout and self.rng.random() < self.camera_dropout:
            image = np.zeros_like(image)
        elif self.augment and self.radar_dropout and self.rng.random() < self.radar_dropout:
            radar, radar_boxes = np.zeros_like(radar), radar_boxes[:0]
            points, pixels = points[:0], pixels[:0]
            rd = None if rd is None else np.full_like(rd, rd.min())
        item = {
            "image": torch.from_numpy(np.ascontiguousarray(image)),
            "radar_image": torch.from_numpy(np.ascontiguousarray(radar)),
            "radar_points": torch.from_numpy(points),
            "radar_pixels": torch.from_numpy(pixels),
            "boxes": torch.from_numpy(boxes),
            "labels": torch.from_numpy(s.labels[i].copy()),
            "ignore": torch.from_numpy(s.ignore[i].copy()),
            "radar_boxes": torch.from_numpy(radar_boxes),
            "meta": {"session": s.name, "frame": int(s.camera_frame[i]), "group": s.group},
        }
        if rd is not None:
            item["radar_rd"] = torch.from_numpy(rd)
            item["rd_range_m"] = torch.from_numpy(s.rd_range_m.astype(np.float32))
        return item


def collate_detection(items: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Stacked ``image`` and ``radar_image``; the drawn radar points padded: ``radar_points`` [B, P, 5],
    ``radar_pixels`` [B, P, 2] (col, row), ``radar_mask`` [B, P]; ``radar_boxes``, ``targets`` and ``meta`` as
    lists (one entry per image); with range-Doppler maps also ``radar_rd`` [B, K, D, R] and ``rd_range_m`` [R]."""
    P = max(len(it["radar_points"]) for it in items)
    points = torch.zeros(len(items), P, items[0]["radar_points"].shape[1])
    pixels = torch.zeros(len(items), P, 2, dtype=torch.long)
    mask = torch.zeros(len(items), P, dtype=torch.bool)
    for b, it in enumerate(items):
        n = len(it["radar_points"])
        points[b, :n], pixels[b, :n], mask[b, :n] = it["radar_points"], it["radar_pixels"], True
    batch = {
        "image": torch.stack([it["image"] for it in items]),
        "radar_image": torch.stack([it["radar_image"] for it in items]),
        "radar_points": points,
        "radar_pixels": pixels,
        "radar_mask": mask,
        "radar_boxes": [it["radar_boxes"] for it in items],
        "targets": [{"boxes": it["boxes"], "labels": it["labels"], "ignore": it["ignore"]} for it in items],
        "meta": [it["meta"] for it in items],
    }
    if "radar_rd" in items[0]:
        batch["radar_rd"] = torch.stack([it["radar_rd"] for it in items])
        batch["rd_range_m"] = items[0]["rd_range_m"]
    return batch


def _reseed_worker(worker_id: int) -> None:
    """A loader process's own augmentation stream (a copied generator would repeat the others' draws): torch
    gives each process a seed of its own, drawn from the training run's seeded generator."""
    dataset = torch.utils.data.get_worker_info().dataset
    if isinstance(dataset, FusionFrames):
        dataset.reseed(torch.initial_seed())


class FusionDataModule(L.LightningDataModule):
    """train / val / test: lists of `FusionSession` (whole sessions: a session is on one side only; val and
    test may be empty);
    batch_size; num_workers: loader processes (0: in the training process); seed: augmentation;
    camera_dropout, radar_dropout: of the training frames; person_radar_dropout: of the training person boxes;
    doppler_frames: range-Doppler maps per item (`FusionFrames`)."""

    def __init__(
        self,
        train: Sequence[FusionSession],
        val: Sequence[FusionSession] | None = None,
        test: Sequence[FusionSession] | None = None,
        batch_size: int = 8,
        num_workers: int = 0,
        seed: int = 0,
        camera_dropout: float = 0.0,
        radar_dropout: float = 0.0,
        doppler_frames: int = 0,
        person_radar_dropout: float = 0.0,
    ):
        super().__init__()
        names = [s.name for s in (*train, *(val or []), *(test or []))]
        if len(set(names)) != len(names):
            raise ConfigError("fusion data: a session is in more than one of train / val / test, expected disjoint")
        self.train_set = FusionFrames(
            train,
            augment=True,
            seed=seed,
            camera_dropout=camera_dropout,
            radar_dropout=radar_dropout,
            doppler_frames=doppler_frames,
            person_radar_dropout=person_radar_dropout,
        )
        self.val_set = FusionFrames(val, doppler_frames=doppler_frames) if val else None
        self.test_set = FusionFrames(test, doppler_frames=doppler_frames) if test else None
        self.batch_size = int(batch_size)
        self.num_workers = int(num_workers)
        self.seed = int(seed)

    def setup(self, stage: str) -> None:
        """Every fit starts the augmentation from ``seed``: two students trained on this datamodule one after
        the other see the same flips and dropouts."""
        if stage == "fit":
            self.train_set.reseed(self.seed)

    @property
    def has_val(self) -> bool:
        return self.val_set is not None

    @property
    def has_test(self) -> bool:
        return self.test_set is not None

    def _loader(self, data: Dataset, shuffle: bool) -> DataLoader:
        return DataLoader(
            data,
            batch_size=self.batch_size,
            shuffle=shuffle,
            drop_last=shuffle and len(data) > self.batch_size,  # no 1-image batch through BatchNorm
            num_workers=self.num_workers,
            collate_fn=collate_detection,
            worker_init_fn=_reseed_worker if self.num_workers else None,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.train_set, True)

    def val_dataloader(self) -> DataLoader:
        if self.val_set is None:
            raise ConfigError("fusion data: no validation sessions, expected some (or trainer.limit_val_batches=0)")
        return self._loader(self.val_set, False)

    def test_dataloader(self) -> DataLoader:
        if self.test_set is None:
            raise ConfigError("fusion data: no test sessions, expected some for testing")
        return self._loader(self.test_set, False)
