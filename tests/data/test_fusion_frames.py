"""Fusion detection data on a short simulated session: time alignment and counted drops, boxes outside
the image, recordings that do not overlap, flips that move camera, radar and boxes together, batches."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from radteach.data.fusion_frames import (
    DetectionTargets,
    FusionDataModule,
    FusionFrames,
    collate_detection,
    load_fusion_session,
    without_people,
)
from radteach.data.radar_image import ProjectedPoints, RadarImageSettings
from radteach.errors import ConfigError, DataFormatError
from radteach.io.session import load_ground_truth, load_session
from radteach.radar.frame_points import FramePoints
from radteach.tasks.prepare_points import prepare_points


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    from radteach.eval.camera_truth import camera_truth
    from radteach.sim.cache import cached_sessions
    from radteach.sim.settings import EnvSettings, SimSettings

    root = tmp_path_factory.mktemp("fusion")
    (path,) = cached_sessions(SimSettings(seed=9700, duration_s=2.0, num_people=2), EnvSettings(), [9700], root / "s")
    (points_path,) = prepare_points([path], {}, root / "points")
    session = load_session(path)
    truth = camera_truth(session, load_ground_truth(session))
    return session, FramePoints.load(points_path), DetectionTargets.from_truth(truth), root


def test_points_are_cached_per_session_and_cover_every_radar_frame(prepared):
    session, points, _, root = prepared
    assert len(points) == session.num_radar_frames and points.count.sum() == len(points.points) > 0
    np.testing.assert_array_equal(points.t, session.radar_times)
    assert all((points.frame(i)["frame"] == i).all() for i in range(len(points)))
    before = next((root / "points").iterdir()).stat().st_mtime_ns
    (again,) = prepare_points([session.path], {}, root / "points")
    assert again.parent.stat().st_mtime_ns == before and len(list((root / "points").iterdir())) == 1


def test_camera_frames_without_a_radar_frame_are_dropped_and_counted(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets, RadarImageSettings(max_dt_s=0.03), group="g")
    s = fs.stats
    late = np.count_nonzero(session.camera_times > session.radar_times[-1] + 0.03)
    assert s["camera_frames"] == session.num_camera_frames and s["frames_without_radar"] >= late >= 1
    assert s["frames"] + s["frames_without_radar"] == s["camera_frames"] == len(fs) + s["frames_without_radar"]
    assert s["points_drawn"] > 0 and s["points_drawn"] + s["points_behind"] + s["points_outside"] == sum(
        int(points.count[np.argmin(np.abs(points.t - session.camera_times[i]))]) for i in fs.camera_frame
    )
    assert sum(len(b) for b in fs.boxes) == np.isin(targets.frame, fs.camera_frame).sum()


def test_recordings_that_do_not_overlap_are_an_error(prepared):
    session, points, targets, _ = prepared
    shifted = dataclasses.replace(points, t=points.t + 100.0)
    with pytest.raises(DataFormatError, match="no camera frame has a radar frame within"):
        load_fusion_session(session, shifted, targets)
    with pytest.raises(DataFormatError, match="radar point frames"):
        load_fusion_session(
            session,
            dataclasses.replace(points, t=points.t[:5], start=points.start[:5], count=points.count[:5]),
            targets,
        )


def test_boxes_outside_the_image_are_dropped_and_counted_and_others_clipped(prepared):
    session, points, _, _ = prepared
    targets = DetectionTargets(
        [3, 3, 3], [[400, 10, 500, 50], [-20, 10, 40, 100], [10, 10, 50, 90]], [0, 0, 0], [False, False, True]
    )
    fs = load_fusion_session(session, points, targets, frame_stride=3)
    k = int(np.flatnonzero(fs.camera_frame == 3)[0])
    assert fs.stats["boxes_dropped"] == 1 and fs.stats["boxes_clipped"] == 1
    assert fs.boxes[k].tolist() == [[0, 10, 40, 100], [10, 10, 50, 90]] and fs.ignore[k].tolist() == [False, True]
    assert fs.camera_frame.tolist() == list(range(0, session.num_camera_frames, 3))[: len(fs)]


def test_a_flip_moves_camera_image_radar_image_and_boxes_together(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets)
    plain, flipped = FusionFrames([fs]), FusionFrames([fs], augment=True, seed=0)
    rng = np.random.default_rng(0)
    for n in range(6):
        a, b = plain[n], flipped[n]
        if rng.random() < 0.5:
            torch.testing.assert_close(b["image"], a["image"].flip(-1))
            torch.testing.assert_close(b["radar_image"], a["radar_image"].flip(-1))
            torch.testing.assert_close(b["boxes"][:, [2, 0]], 320 - a["boxes"][:, [0, 2]])
            torch.testing.assert_close(b["radar_pixels"][:, 0], 319 - a["radar_pixels"][:, 0])
            torch.testing.assert_close(b["radar_points"][:, 0], -a["radar_points"][:, 0])
        else:
            torch.testing.assert_close(b["image"], a["image"])
    item = plain[0]
    assert item["image"].shape == item["radar_image"].shape == (3, 240, 320) and item["radar_image"].any()
    col, row = item["radar_pixels"][-1].tolist()  # the nearest point is drawn last, on top
    assert item["radar_image"][:, row, col].gt(0).all() and item["radar_points"].shape == (len(fs.radar[0]), 5)
    bgr = fs.frames[0].astype(np.float32) / 255
    np.testing.assert_allclose(item["image"][0].numpy(), bgr[..., 2])  # channel 0 is red


def test_datamodule_batches_and_disjoint_sessions(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets, frame_stride=2, group="indoor")
    val, test = dataclasses.replace(fs, name="val"), dataclasses.replace(fs, name="test")
    dm = FusionDataModule([fs], [val], [test], batch_size=4)
    batch = next(iter(dm.train_dataloader()))
    assert batch["image"].shape == batch["radar_image"].shape == (4, 3, 240, 320)
    assert len(batch["targets"]) == 4 and {m["group"] for m in batch["meta"]} == {"indoor"}
    p = batch["radar_points"].shape[1]
    assert batch["radar_pixels"].shape == (4, p, 2) and batch["radar_mask"].shape == (4, p)
    index = {int(f): k for k, f in enumerate(fs.camera_frame)}
    assert batch["radar_mask"].sum(dim=1).tolist() == [len(fs.radar[index[m["frame"]]]) for m in batch["meta"]]
    assert collate_detection([dm.val_set[0]])["targets"][0]["boxes"].shape[1] == 4
    assert dm.has_test and not FusionDataModule([fs], [val]).has_test
    with pytest.raises(ConfigError, match="more than one"):
        FusionDataModule([fs], [val], [val])


def test_every_fit_restarts_the_augmentation_and_loader_processes_draw_their_own(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets)
    dm = FusionDataModule([fs], batch_size=1, seed=3, camera_dropout=0.5)

    def blanked(items) -> list[bool]:
        return [not item["image"].any() for item in items]

    dm.setup("fit")
    first = blanked(dm.train_set[n] for n in range(12))
    dm.setup("fit")  # the next student's fit: the same flips and dropouts again
    assert blanked(dm.train_set[n] for n in range(12)) == first and 0 < sum(first) < 12
    # two loader processes: with copies of one generator both would blank the same positions of their halves
    torch.manual_seed(0)
    two = FusionDataModule([fs], batch_size=1, seed=3, camera_dropout=0.5, num_workers=2)
    drawn = [not batch["image"].any() for batch in two.train_dataloader()]  # the processes take turns
    assert drawn[0::2][:8] != drawn[1::2][:8]


def test_camera_and_radar_dropout_blank_one_sensor_of_some_training_frames(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets)
    n = len(FusionFrames([fs]))
    blind_set = FusionFrames([fs], augment=True, seed=1, camera_dropout=0.5)
    blind = [blind_set[k] for k in range(n)]
    dark = [not it["image"].any() for it in blind]
    assert 0 < sum(dark) < n  # some frames, not all
    plain = FusionFrames([fs])
    had_radar = [bool(plain[k]["radar_image"].any()) for k in range(n)]
    assert [bool(it["radar_image"].any()) for it in blind] == had_radar  # the radar is left alone
    assert all(len(it["boxes"]) == len(fs.boxes[k]) for k, it in enumerate(blind))
    deaf_set = FusionFrames([fs], augment=True, seed=1, radar_dropout=0.5)
    deaf = [deaf_set[k] for k in range(n)]
    empty = [not it["radar_image"].any() for it in deaf]
    assert sum(had_radar) > sum(not e for e in empty) > 0
    assert all(len(it["radar_points"]) == len(it["radar_boxes"]) == 0 for it, e in zip(deaf, empty, strict=True) if e)
    assert all(it["image"].any() for it in deaf)
    with pytest.raises(ConfigError, match="camera_dropout"):
        FusionFrames([fs], camera_dropout=1.0)


def test_without_people_removes_the_points_and_radar_boxes_inside_given_boxes():
    proj = ProjectedPoints(np.array([5, 50, 100]), np.array([5, 50, 100]), np.ones((3, 3), np.float32))
    radar_boxes = np.array([[40, 40, 60, 60], [0, 0, 10, 10]], np.float32)  # centres (50, 50) and (5, 5)
    kept, boxes = without_people(proj, radar_boxes, np.array([[45, 45, 55, 55]], np.float32))
    assert kept.col.tolist() == [5, 100] and len(kept.values) == len(kept.features) == 2
    assert boxes.tolist() == [[0, 0, 10, 10]]
    same, all_boxes = without_people(proj, radar_boxes, np.zeros((0, 4), np.float32))
    assert same is proj and all_boxes is radar_boxes


def test_person_radar_dropout_removes_the_radar_of_some_people_only(prepared):
    session, points, targets, _ = prepared
    fs = load_fusion_session(session, points, targets)
    plain, dropped = FusionFrames([fs]), FusionFrames([fs], augment=True, seed=1, person_radar_dropout=0.5)

    def inside(item):  # radar points inside the item's person boxes
        px = item["radar_pixels"]
        return sum(
            int(((px[:, 0] >= b[0]) & (px[:, 0] <= b[2]) & (px[:, 1] >= b[1]) & (px[:, 1] <= b[3])).sum())
            for b in item["boxes"]
        )

    fewer = same = 0
    for k in range(len(plain)):
        a, b = plain[k], dropped[k]
        assert len(b["boxes"]) == len(a["boxes"]) and b["image"].shape == a["image"].shape  # the people stay
        assert len(b["radar_points"]) <= len(a["radar_points"])
        fewer += inside(b) < inside(a)
        same += len(b["radar_points"]) == len(a["radar_points"])
    assert fewer > 0 and same > 0  # some people lose their points, not all
    with pytest.raises(ConfigError, match="person_radar_dropout"):
        FusionFrames([fs], person_radar_dropout=1.0)


def test_range_doppler_windows_end_at_each_frames_radar_frame(prepared):
    """keep_rd: every radar frame's map is cached (its own cache entry); items carry the last K maps, the
    session's first repeated before its start; a session without maps is refused."""
    session, points, targets, root = prepared
    (rd_path,) = prepare_points([session.path], {}, root / "points", keep_rd=True)
    with_rd = FramePoints.load(rd_path)
    assert len(list((root / "points").iterdir())) == 2  # beside the entry without maps
    cfg = session.radar_cfg
    assert with_rd.rd.shape == (session.num_radar_frames, cfg.num_loops, cfg.range_fft_size)
    np.testing.assert_allclose(with_rd.rd_range_m, np.arange(cfg.range_fft_size) * cfg.range_bin_m, rtol=1e-6)
    np.testing.assert_array_equal(with_rd.points, points.points)  # the same points
    fs = load_fusion_session(session, with_rd, targets, frame_stride=3)
    data = FusionFrames([fs], doppler_frames=4)
    for i in (0, len(fs) - 1):
        j = int(fs.radar_frame[i])
        assert abs(with_rd.t[j] - session.camera_times[fs.camera_frame[i]]) <= 0.05
        want = with_rd.rd[np.clip(np.arange(j - 3, j + 1), 0, None)].astype(np.float32)
        np.testing.assert_array_equal(data[i]["radar_rd"].numpy(), want)
    batch = collate_detection([data[0], data[1]])
    assert batch["radar_rd"].shape == (2, 4, cfg.num_loops, cfg.range_fft_size)
    with pytest.raises(ConfigError, match="no range-Doppler maps"):
        FusionFrames([load_fusion_session(session, points, targets)], doppler_frames=4)
