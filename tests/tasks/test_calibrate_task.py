"""`radteach calibrate`: checkerboard photos in a folder → the camera block of calibration.json."""

from __future__ import annotations

import json
import re

import checkerboard as cb
import cv2
import jsonschema
import numpy as np
import pytest

from radteach.errors import ConfigError
from radteach.io.session import load_schema, write_calibration
from radteach.tasks.calibrate import main, parse_pattern


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shots")
    for i, view in enumerate(cb.views()):
        cv2.imwrite(str(folder / f"board_{i:02d}.png"), view)
    cv2.imwrite(str(folder / "blank.png"), np.full((cb.HEIGHT, cb.WIDTH), 128, np.uint8))
    (folder / "notes.txt").write_text("not an image")
    return folder


def camera_block_schema() -> dict:
    """calibration.schema.json's camera block and reprojection_error_px as a schema of their own."""
    full = load_schema("calibration")
    return {
        "type": "object",
        "required": ["camera", "reprojection_error_px"],
        "properties": {k: full["properties"][k] for k in ("camera", "reprojection_error_px")},
        "additionalProperties": False,
        "$defs": full["$defs"],
    }


def test_calibrate_writes_a_valid_camera_block_and_refuses_to_overwrite(shots, tmp_path, capsys):
    out = tmp_path / "calibration_camera.json"
    preview = tmp_path / "preview"
    args = ["--images", str(shots), "--pattern", "9x6", "--square-m", "0.03", "--out", str(out), "--quiet"]
    assert main([*args, "--preview", str(preview)]) == 0
    block = json.loads(out.read_text())
    jsonschema.validate(block, camera_block_schema())
    K = np.array(block["camera"]["K"])
    np.testing.assert_allclose(K[[0, 1, 0, 1], [0, 1, 2, 2]], cb.K[[0, 1, 0, 1], [0, 1, 2, 2]], rtol=0.01)
    assert (block["camera"]["width"], block["camera"]["height"]) == (cb.WIDTH, cb.HEIGHT)
    assert 0 < block["reprojection_error_px"] < 0.5

    printed = capsys.readouterr().out
    assert re.search(r"board_00.png +0.\d\d\d px", printed) and re.search(r"blank.png +board not found", printed)
    assert f"RMS reprojection error {block['reprojection_error_px']:.3f} px over 10 of 11 images" in printed
    assert sorted(p.name for p in preview.iterdir()) == [f"board_{i:02d}_corners.png" for i in range(10)]

    # The block completes a session's calibration.json (the writer checks it against the whole schema).
    full = {
        **block,
        "radar_to_camera": {"R": [[1, 0, 0], [0, 0, -1], [0, 1, 0]], "t": [0, 0.06, 0]},
        "radar_pose_world": {"position": [0, 0, 1.2], "yaw_deg": 0, "pitch_deg": -10, "roll_deg": 0},
    }
    write_calibration(tmp_path / "session", full)

    before = out.read_text()
    with pytest.raises(ConfigError, match="already exists, expected a new file"):
        main(args)
    assert out.read_text() == before


def test_glob_and_argument_errors(shots, tmp_path):
    out = tmp_path / "cam.json"
    glob = str(shots / "board_0[0-4].png")
    assert main(["--images", glob, "--pattern", "9x6", "--square-m", "0.03", "--out", str(out), "--quiet"]) == 0
    assert json.loads(out.read_text())["camera"]["width"] == cb.WIDTH
    base = ["--square-m", "0.03", "--out", str(tmp_path / "new.json"), "--quiet"]
    with pytest.raises(ConfigError, match="--pattern 9by6: expected COLSxROWS"):
        main(["--images", str(shots), "--pattern", "9by6", *base])
    with pytest.raises(ConfigError, match="no image files found"):
        main(["--images", str(tmp_path / "nothing_*.png"), "--pattern", "9x6", *base])
    with pytest.raises(ConfigError, match="--square-m -1.0"):
        main(["--images", str(shots), "--pattern", "9x6", "--square-m", "-1", "--out", str(tmp_path / "x.json")])
    assert parse_pattern("7 x 5") == (7, 5)
