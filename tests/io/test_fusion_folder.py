"""The fusion folder format (images + YOLO or COCO boxes + one radar file per image + calibration.json):
a tiny example built here, read into detection frames; boxes by hand, radar pixels, counted drops, errors."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from fusion_folder_example import CALIB, make_folder

from radteach.data.fusion_frames import FusionFrames, load_fusion_folder
from radteach.data.radar_image import RadarImageSettings
from radteach.errors import DataFormatError
from radteach.io.fusion_folder import read_fusion_folder, read_radar_points


def test_yolo_folder_boxes_radar_pixels_and_counted_drops(tmp_path):
    folder = read_fusion_folder(make_folder(tmp_path / "f"))
    assert folder.classes == ("person", "car") and [f.stem for f in folder.frames] == ["a", "b", "c"]
    # a: cx 0.5·64 = 32, cy 0.5·48 = 24, w 0.25·64 = 16, h 0.5·48 = 24 → [24, 12, 40, 36].
    np.testing.assert_allclose(folder.frames[0].boxes, [[24, 12, 40, 36]])
    # b: cx 60.8, w 12.8 → x 54.4 .. 67.2 (past the right edge, 64), cy 24, h 12 → y 18 .. 30.
    np.testing.assert_allclose(folder.frames[1].boxes, [[54.4, 18, 67.2, 30]], rtol=1e-6)
    assert folder.frames[1].labels.tolist() == [1] and folder.frames[2].radar is None
    fs = load_fusion_folder(folder, RadarImageSettings(radius_px=0))
    assert fs.stats["camera_frames"] == 3 and fs.stats["frames_without_radar"] == 1 and len(fs) == 2
    assert fs.stats["boxes_clipped"] == 1 and fs.stats["points_behind"] == 1  # b's second point is behind
    np.testing.assert_allclose(fs.boxes[1], [[54.4, 18, 64, 30]], rtol=1e-6)
    item = FusionFrames([fs])[0]
    # a's point (0, 2, 0) m → camera (0, 0, 2): the principal point (32, 24); depth 2/15, velocity 0.6, SNR 0.5.
    np.testing.assert_allclose(item["radar_image"][:, 24, 32].numpy(), [2 / 15, 0.6, 0.5], rtol=1e-6)
    assert np.count_nonzero(item["radar_image"][0].numpy()) == 1
    assert fs.name == fs.group == "f"


def test_an_empty_radar_frame_is_kept_with_a_blank_radar_image_and_counted(tmp_path):
    root = make_folder(tmp_path / "f")
    assert load_fusion_folder(read_fusion_folder(root)).stats["frames_without_points"] == 0
    (root / "radar" / "a.csv").write_text("x,y,z,velocity,snr_db\n")  # the radar saw nothing in frame a
    fs = load_fusion_folder(read_fusion_folder(root))
    assert len(fs) == 2 and fs.stats["frames_without_points"] == 1 and fs.stats["frames_without_radar"] == 1
    assert not FusionFrames([fs])[0]["radar_image"].any()


def test_coco_folder_maps_categories_and_crowd_to_ignore(tmp_path):
    folder = read_fusion_folder(make_folder(tmp_path / "f", labels="coco"))
    assert folder.classes == ("person", "car")  # sorted by category id: 3, 5
    a, b, c = folder.frames
    np.testing.assert_allclose(a.boxes, [[24, 12, 40, 36], [0, 0, 10, 10]])
    assert a.labels.tolist() == [0, 0] and a.ignore.tolist() == [False, True]
    assert b.labels.tolist() == [1] and len(c.boxes) == 0


def test_bad_files_name_themselves(tmp_path):
    root = make_folder(tmp_path / "f")
    (root / "labels" / "a.txt").write_text("0 0.5 0.5 0.25\n")
    with pytest.raises(DataFormatError, match=r"a.txt:1: .* expected 'class cx cy w h'"):
        read_fusion_folder(root)
    (root / "labels" / "a.txt").write_text("2 0.5 0.5 0.25 0.5\n")
    with pytest.raises(DataFormatError, match=r"a.txt:1: class 2, expected < 2"):
        read_fusion_folder(root)
    (root / "labels" / "a.txt").write_text("")
    (root / "radar" / "a.csv").write_text("x,y,z,velocity\n0,1,0,0\n")
    with pytest.raises(DataFormatError, match=r"a.csv: no column snr_db / snr / rcs"):
        read_radar_points(root / "radar" / "a.csv")
    (root / "radar" / "a.csv").write_text("x,y,z,velocity,snr\n")
    assert len(read_radar_points(root / "radar" / "a.csv")) == 0  # an empty radar frame
    cv2.imwrite(str(root / "images" / "b.png"), np.zeros((40, 64, 3), np.uint8))
    with pytest.raises(DataFormatError, match=r"b.png: image is 64x40, expected 64x48"):
        load_fusion_folder(read_fusion_folder(root))
    (root / "annotations.json").write_text("{}")
    with pytest.raises(DataFormatError, match="either labels/"):
        read_fusion_folder(root)
    bad = dict(CALIB, radar_to_camera={"R": [[1, 0, 0]], "t": [0, 0, 0]})
    (root / "annotations.json").unlink()
    (root / "calibration.json").write_text(json.dumps(bad))
    with pytest.raises(DataFormatError, match=r"radar_to_camera.R has shape \[1, 3\], expected \[3, 3\]"):
        load_fusion_folder(read_fusion_folder(root))
