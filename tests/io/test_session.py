"""Session folders: hand-built sessions load with the right times, broken ones name file and field.

Every session here is written by hand in ``tmp_path`` (a tiny cfg text, random int16 ADC bytes, an
MJPG video or PNG folder from OpenCV, CSV text, JSON dumped from dicts), independently of the
module's writers; the writers are tested by reading back what they write.
"""

from __future__ import annotations

import copy
import json
import math
import re
import warnings
from pathlib import Path

import cv2
import jsonschema
import numpy as np
import pytest

from radteach.errors import DataFormatError, RadteachWarning
from radteach.io import session as S

ROOT = Path(__file__).resolve().parents[2]
SCHEMA_DIR = ROOT / "data_schema" / "session"

CFG = """\
channelCfg 15 7 0
adcbufCfg -1 0 1 1 1
profileCfg 0 60.25 7 6 33 0 0 60 1 8 10000 0 0 30
chirpCfg 0 0 0 0 0 0 0 1
chirpCfg 1 1 0 0 0 0 0 2
chirpCfg 2 2 0 0 0 0 0 4
frameCfg 0 2 2 0 50 1 0
"""
# 8 samples · 4 RX · 3 TX slots · 2 loops, 4 bytes per complex int16 sample
BYTES_PER_FRAME = 4 * 8 * 4 * 3 * 2
RADAR_FRAMES = 10
CAMERA_FRAMES = 6
W, H = 64, 48
ALIGNED = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # radar (x right, y fwd, z up) → OpenCV camera
K = [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0], [0.0, 0.0, 1.0]]


def csv_text(times, header="frame,t") -> str:
    return header + "\n" + "".join(f"{i},{t!r}\n" for i, t in enumerate(times))


def radar_csv_times(n=RADAR_FRAMES) -> list[float]:
    return [round(10.0 + 0.05 * i, 6) for i in range(n)]


def camera_csv_times(n=CAMERA_FRAMES) -> list[float]:
    return [round(3.0 + 0.1 * i, 6) for i in range(n)]


def base_meta() -> dict:
    return {
        "schema_version": "1.0",
        "name": "hand-made",
        "created": "2024-05-17T14:03:00+02:00",
        "duration_s": 0.5,
        "reference_clock": "radar",
        "environment": {"tags": ["indoor", "lowlight"], "description": "test room"},
        "sensors": {
            "radar": {
                "model": "IWR6843ISK",
                "cfg": "radar/radar.cfg",
                "adc": ["radar/adc_data.bin"],
                "lvds_order": None,
                "timestamps": "radar/frame_times.csv",
                "frame_rate_hz": 20.0,
                "clock_offset_s": 0.0,
            },
            "camera": {
                "model": "Logitech C920",
                "frames": "camera/video.avi",
                "timestamps": "camera/frame_times.csv",
                "width": W,
                "height": H,
                "fps": 10.0,
                "clock_offset_s": 7.25,
            },
        },
        "simulated": False,
        "ground_truth": None,
        "extra": {"operator": "ana"},
    }


def base_calibration() -> dict:
    return {
        "camera": {"K": copy.deepcopy(K), "dist": [0.0, 0.0, 0.0, 0.0, 0.0], "width": W, "height": H},
        "radar_to_camera": {"R": copy.deepcopy(ALIGNED), "t": [0.0, -0.1, 0.0]},
        "radar_pose_world": {"position": [1.0, 2.0, 1.0], "yaw_deg": 0.0, "pitch_deg": 0.0, "roll_deg": 0.0},
        "reprojection_error_px": 0.4,
    }


def frame_image(i: int) -> np.ndarray:
    img = np.zeros((H, W, 3), np.uint8)
    img[..., 0] = 20 * i + 10  # blue encodes the frame index
    img[..., 2] = 100
    return img


def write_video(path: Path, n: int) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (W, H))
    assert writer.isOpened()
    for i in range(n):
        writer.write(frame_image(i))
    writer.release()


def write_images(folder: Path, n: int) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        assert cv2.imwrite(str(folder / f"{i:06d}.png"), frame_image(i))


def make_session(root: Path, *, meta=None, calib=None, radar_times=None, camera_times=None, images=False,
                 adc_frames=RADAR_FRAMES, seed=0) -> Path:
    """A complete, valid session written by hand (no radteach writer involved)."""
    root.mkdir(parents=True, exist_ok=True)
    meta = base_meta() if meta is None else meta
    if images:
        meta["sensors"]["camera"]["frames"] = "camera/frames/"
        write_images(root / "camera" / "frames", CAMERA_FRAMES)
    else:
        write_video(root / "camera" / "video.avi", CAMERA_FRAMES)
    (root / "radar").mkdir(exist_ok=True)
    (root / "radar" / "radar.cfg").write_text(CFG)
    raw = np.random.default_rng(seed).integers(-2000, 2000, adc_frames * BYTES_PER_FRAME // 2, dtype=np.int16)
    raw.astype("<i2").tofile(root / "radar" / "adc_data.bin")
    (root / "radar" / "frame_times.csv").write_text(csv_text(radar_csv_times() if radar_times is None else radar_times))
    (root / "camera" / "frame_times.csv").write_text(
        csv_text(camera_csv_times() if camera_times is None else camera_times)
    )
    (root / "session.json").write_text(json.dumps(meta, indent=2))
    (root / "calibration.json").write_text(json.dumps(base_calibration() if calib is None else calib, indent=2))
    return root


@pytest.fixture
def session_dir(tmp_path) -> Path:
    return make_session(tmp_path / "s")


def first_problem(path: Path) -> str:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RadteachWarning)
        problems = S.validate_session(path)
        assert problems, "expected the session to be invalid"
        with pytest.raises(DataFormatError) as exc:
            S.load_session(path)
    assert str(exc.value) == problems[0]
    assert "\n" not in problems[0]
    return problems[0]


# ---------------------------------------------------------------------- schemas and docs


@pytest.mark.parametrize("name", ["session.schema.json", "calibration.schema.json", "ground_truth_meta.schema.json"])
def test_schemas_are_valid_draft_2020_12(name):
    schema = json.loads((SCHEMA_DIR / name).read_text())
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)


def test_readme_examples_validate_against_the_schemas():
    text = (SCHEMA_DIR / "README.md").read_text()
    blocks = [json.loads(b) for b in re.findall(r"```json\n(.*?)```", text, flags=re.S)]
    kinds = {"schema_version": "session.schema.json", "radar_to_camera": "calibration.schema.json",
             "joint_names": "ground_truth_meta.schema.json"}
    seen = set()
    for block in blocks:
        for key, name in kinds.items():
            if key in block:
                jsonschema.validate(block, json.loads((SCHEMA_DIR / name).read_text()))
                seen.add(name)
    assert seen == set(kinds.values())
    assert "frame,t" in text


def test_data_schema_readme_lists_the_session_schemas():
    text = (ROOT / "data_schema" / "README.md").read_text()
    for name in ("session.schema.json", "calibration.schema.json", "ground_truth_meta.schema.json"):
        assert f"session/{name}" in text


# ---------------------------------------------------------------------- a valid session


def test_valid_session_loads_with_times_on_the_reference_clock(session_dir):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RadteachWarning)  # a clean session raises no warning either
        assert S.validate_session(session_dir) == []
        s = S.load_session(session_dir)
    assert s.path == session_dir and s.name == "hand-made"
    assert s.radar_cfg.bytes_per_frame == BYTES_PER_FRAME
    assert s.adc_paths == (session_dir / "radar" / "adc_data.bin",)
    assert s.lvds_order == "QQII"  # lvds_order null: the cfg's adcbufCfg sampleSwap 1 → QQII
    # radar offset 0: the reference clock is the radar's; camera: t_ref = t_cam + 7.25
    np.testing.assert_allclose(s.radar_times, [10.0 + 0.05 * i for i in range(10)], atol=1e-9)
    np.testing.assert_allclose(s.camera_times, [10.25 + 0.1 * i for i in range(6)], atol=1e-9)
    assert s.radar_times.dtype == np.float64 and s.camera_times.dtype == np.float64
    assert not s.radar_times.flags.writeable
    assert s.num_radar_frames == 10 and s.num_camera_frames == 6 and s.camera_size == (64, 48)
    assert s.simulated is False and s.environment_tags == ("indoor", "lowlight")
    assert s.calibration.width == 64 and s.calibration.reprojection_error_px == pytest.approx(0.4)
    np.testing.assert_array_equal(s.calibration.K, K)
    assert "ground_truth" not in {f for f in S.Session.__dataclass_fields__}


def test_radar_clock_offset_shifts_radar_times(tmp_path):
    meta = base_meta()
    meta["sensors"]["radar"]["clock_offset_s"] = -10.0
    meta["sensors"]["camera"]["clock_offset_s"] = -2.5
    s = S.load_session(make_session(tmp_path / "s", meta=meta))
    np.testing.assert_allclose(s.radar_times, [0.05 * i for i in range(10)], atol=1e-9)
    np.testing.assert_allclose(s.camera_times, [0.5 + 0.1 * i for i in range(6)], atol=1e-9)


def test_load_accepts_the_session_json_path(session_dir):
    assert S.load_session(session_dir / "session.json").path == session_dir


def test_radar_frames_decode_the_capture_in_the_cfg_lvds_order(session_dir):
    s = S.load_session(session_dir)
    cube = np.concatenate(list(s.radar_frames(chunk_frames=4)))
    assert cube.shape == (10, 2, 3, 4, 8) and cube.dtype == np.complex64
    g = np.fromfile(session_dir / "radar" / "adc_data.bin", dtype="<i2").reshape(-1, 4).astype(np.float32)
    # QQII: Q(n) Q(n+1) I(n) I(n+1)
    expected = np.stack([g[:, 2] + 1j * g[:, 0], g[:, 3] + 1j * g[:, 1]], axis=1).reshape(10, 2, 3, 4, 8)
    np.testing.assert_array_equal(cube, expected)


def test_explicit_lvds_order_overrides_the_cfg(tmp_path):
    meta = base_meta()
    meta["sensors"]["radar"]["lvds_order"] = "IIQQ"
    root = make_session(tmp_path / "s", meta=meta)
    s = S.load_session(root)
    assert s.lvds_order == "IIQQ"
    first = next(s.radar_frames(chunk_frames=1, max_frames=1))
    g = np.fromfile(root / "radar" / "adc_data.bin", dtype="<i2", count=BYTES_PER_FRAME // 2).reshape(-1, 4)
    expected = np.stack([g[:, 0] + 1j * g[:, 2], g[:, 1] + 1j * g[:, 3]], axis=1).reshape(1, 2, 3, 4, 8)
    np.testing.assert_array_equal(first, expected)


def test_video_frames_stream_in_order_with_reference_times(session_dir):
    s = S.load_session(session_dir)
    frames = list(s.iter_camera_frames())
    assert [i for i, _, _ in frames] == list(range(6))
    np.testing.assert_allclose([t for _, t, _ in frames], [10.25 + 0.1 * i for i in range(6)], atol=1e-9)
    for i, _, img in frames:
        assert img.shape == (48, 64, 3) and img.dtype == np.uint8
        assert abs(float(img[..., 0].mean()) - (20 * i + 10)) < 4  # MJPG is lossy
    part = list(s.iter_camera_frames(start=2, stop=5))
    assert [i for i, _, _ in part] == [2, 3, 4]
    assert abs(float(part[0][2][..., 0].mean()) - 50) < 4
    with pytest.raises(DataFormatError, match="frames 4..9 requested"):
        s.iter_camera_frames(4, 9)


def test_image_folder_frames_are_exact(tmp_path):
    s = S.load_session(make_session(tmp_path / "s", images=True))
    frames = list(s.iter_camera_frames(1))
    assert [i for i, _, _ in frames] == [1, 2, 3, 4, 5]
    for i, t, img in frames:
        np.testing.assert_array_equal(img, frame_image(i))
        assert t == pytest.approx(10.25 + 0.1 * i)


def test_image_folder_with_unpadded_names_fails(tmp_path):
    root = make_session(tmp_path / "s", images=True)
    (root / "camera" / "frames" / "000005.png").rename(root / "camera" / "frames" / "5.png")
    assert "5.png: name does not follow 000000.png" in first_problem(root)


# ---------------------------------------------------------------------- broken sessions


def _set(path, value):
    def edit(d):
        *parents, last = path
        for p in parents:
            d = d[p]
        if value is KeyError:
            del d[last]
        else:
            d[last] = value
    return edit


META_CASES = {
    "missing key": (_set(("sensors", "camera", "fps"), KeyError),
                    "session.json: sensors.camera.fps is missing, expected a number > 0"),
    "wrong type": (_set(("sensors", "radar", "frame_rate_hz"), "20"),
                   'session.json: sensors.radar.frame_rate_hz is "20", expected a number > 0'),
    "bool is no number": (_set(("duration_s",), True), "session.json: duration_s is true, expected a number > 0"),
    "schema version": (_set(("schema_version",), "2.0"), 'session.json: schema_version is "2.0", expected "1.0"'),
    "lvds order": (_set(("sensors", "radar", "lvds_order"), "IQQI"),
                   'sensors.radar.lvds_order is "IQQI", expected one of "IIQQ", "QQII", "IQIQ", null'),
    "path outside": (_set(("sensors", "radar", "cfg"), "../radar.cfg"),
                     'sensors.radar.cfg is "../radar.cfg", expected a relative path inside the session folder'),
    "integer width": (_set(("sensors", "camera", "width"), 64.5),
                      "sensors.camera.width is 64.5, expected an integer ≥ 1"),
    "tags": (_set(("environment", "tags"), "indoor"), 'environment.tags is "indoor", expected an array of distinct'),
    "created": (_set(("created",), "17 May 2024"), 'created is "17 May 2024", expected an ISO 8601 date and time'),
    "missing adc file": (_set(("sensors", "radar", "adc"), ["radar/missing.bin"]),
                         "session.json: sensors.radar.adc[0]: {root}/radar/missing.bin not found, expected a DCA1000"),
    "missing video": (_set(("sensors", "camera", "frames"), "camera/none.mp4"),
                      "session.json: sensors.camera.frames: {root}/camera/none.mp4 not found"),
    "camera size": (_set(("sensors", "camera", "width"), 640),
                    "session.json: sensors.camera.width x height is 640x48, expected 64x48 (the size of the frames"),
}


@pytest.mark.parametrize("case", list(META_CASES))
def test_broken_session_json_names_the_field(tmp_path, case):
    edit, expected = META_CASES[case]
    meta = base_meta()
    edit(meta)
    root = make_session(tmp_path / "s", meta=meta)
    problem = first_problem(root)
    assert problem.startswith(str(root)), problem
    assert expected.format(root=root) in problem, problem


def test_negative_fps_message_is_exact(tmp_path):
    meta = base_meta()
    meta["sensors"]["camera"]["fps"] = -3
    root = make_session(tmp_path / "s", meta=meta)
    assert first_problem(root) == f"{root}/session.json: sensors.camera.fps is -3, expected a number > 0"


CALIB_CASES = {
    "2x3 K": (_set(("camera", "K"), [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0]]),
              "calibration.json: camera.K is [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0]] (2 items), expected a 3x3 matrix"),
    "short row": (_set(("radar_to_camera", "R"), [[1.0, 0.0, 0.0], [0.0, 0.0], [0.0, 1.0, 0.0]]),
                  "calibration.json: radar_to_camera.R[1] is [0.0, 0.0] (2 items), expected a row of 3 numbers"),
    "last row of K": (_set(("camera", "K"), [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0], [0.0, 0.0, 2.0]]),
                      "calibration.json: camera.K is [[50.0, 0.0, 32.0], [0.0, 50.0, 24.0], [0.0, 0.0, 2.0]], "
                      "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]]"),
    "not a rotation": (_set(("radar_to_camera", "R"), [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.8, 0.0]]),
                       "calibration.json: radar_to_camera.R is"),
    "reflection": (_set(("radar_to_camera", "R"), [[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
                   "(max |RᵀR − I| = 0, det = -1), expected a rotation matrix"),
    "dist length": (_set(("camera", "dist"), [0.1, 0.0, 0.0, 0.0]),
                    "calibration.json: camera.dist is [0.1, 0.0, 0.0, 0.0] (4 items), expected 5 numbers"),
    "pitch range": (_set(("radar_pose_world", "pitch_deg"), 120),
                    "calibration.json: radar_pose_world.pitch_deg is 120, expected a number from -90 to 90"),
    "missing pose": (_set(("radar_pose_world",), KeyError), "calibration.json: radar_pose_world is missing"),
    "size": (_set(("camera", "width"), 1280), "calibration.json: camera.width x height is 1280x48, expected 64x48"),
}


@pytest.mark.parametrize("case", list(CALIB_CASES))
def test_broken_calibration_names_the_field(tmp_path, case):
    edit, expected = CALIB_CASES[case]
    calib = base_calibration()
    edit(calib)
    problem = first_problem(make_session(tmp_path / "s", calib=calib))
    assert expected in problem, problem


def test_radar_timestamp_count_must_match_the_capture(tmp_path):
    root = make_session(tmp_path / "s", radar_times=radar_csv_times(9))
    assert first_problem(root) == (
        f"{root}/radar/frame_times.csv: 9 timestamps, expected 10 (the frames in sensors.radar.adc, "
        f"bytes_per_frame={BYTES_PER_FRAME})"
    )


def test_capture_frames_are_counted_from_the_file_size(tmp_path):
    root = make_session(tmp_path / "s", adc_frames=12)  # 12 × 768 bytes, 10 timestamps
    assert "frame_times.csv: 10 timestamps, expected 12" in first_problem(root)


def test_camera_timestamp_count_must_match_the_video(tmp_path):
    root = make_session(tmp_path / "s", camera_times=camera_csv_times(5))
    assert first_problem(root).startswith(f"{root}/camera/frame_times.csv: 5 timestamps, expected 6 (the video")


@pytest.mark.parametrize("content", [b"", b"not a video at all" * 50], ids=["empty", "garbage"])
def test_an_empty_or_unreadable_video_is_a_clear_error(tmp_path, content):
    root = make_session(tmp_path / "s")
    (root / "camera" / "video.avi").write_bytes(content)
    assert first_problem(root).startswith(f"{root}/camera/video.avi: OpenCV cannot open it as a video")
    with pytest.raises(DataFormatError, match="video.avi: OpenCV cannot open it as a video"):
        S.load_session(root)


def test_camera_timestamp_count_must_match_the_images(tmp_path):
    root = make_session(tmp_path / "s", images=True, camera_times=camera_csv_times(7))
    assert "camera/frame_times.csv: 7 timestamps, expected 6 (the images in the folder" in first_problem(root)


def test_non_increasing_timestamps_name_the_line(tmp_path):
    times = radar_csv_times()
    times[3] = times[2]  # frame 3 is on line 5 (header on line 1)
    root = make_session(tmp_path / "s", radar_times=times)
    assert first_problem(root) == (
        f"{root}/radar/frame_times.csv:5: t is 10.1, expected > 10.1 (frame 2 on line 4; timestamps must increase)"
    )


@pytest.mark.parametrize(
    ("line", "expected"),
    [("5,abc", ":7: t is 'abc', expected a finite time in seconds"),
     ("7,10.25", ":7: frame is '7', expected 5 (frames numbered"),
     ("5,10.25,1", ":7: 3 fields ('5,10.25,1'), expected 2 (frame,t)"),
     ("5,nan", ":7: t is 'nan', expected a finite time")],
)
def test_bad_csv_line_is_reported_with_its_number(session_dir, line, expected):
    path = session_dir / "radar" / "frame_times.csv"
    lines = path.read_text().splitlines()
    lines[6] = line  # line 7 = frame 5
    path.write_text("\n".join(lines) + "\n")
    assert first_problem(session_dir).startswith(f"{path}{expected}")


def test_wrong_csv_header(session_dir):
    path = session_dir / "camera" / "frame_times.csv"
    path.write_text(path.read_text().replace("frame,t", "time,frame"))
    assert first_problem(session_dir) == f"{path}:1: header is 'time,frame', expected 'frame,t'"


def test_invalid_json_names_line_and_column(session_dir):
    (session_dir / "session.json").write_text('{\n  "name": "x",\n  "simulated" false\n}\n')
    assert first_problem(session_dir).startswith(f"{session_dir}/session.json:3:15: invalid JSON (Expecting ':'")


def test_duplicate_json_key_is_a_problem(session_dir):
    text = (session_dir / "calibration.json").read_text()
    (session_dir / "calibration.json").write_text(text.replace('"camera": {', '"camera": {"width": 1, ', 1))
    assert "calibration.json: key 'width' appears twice" in first_problem(session_dir)


def test_bad_cfg_is_reported_with_its_line(session_dir):
    (session_dir / "radar" / "radar.cfg").write_text(CFG.replace("frameCfg 0 2 2", "frameCfg 0 2 0"))
    assert first_problem(session_dir) == f"{session_dir}/radar/radar.cfg:7: frameCfg numLoops is 0, expected > 0"


def test_missing_session_json(tmp_path):
    (tmp_path / "empty").mkdir()
    assert first_problem(tmp_path / "empty").startswith(f"{tmp_path}/empty/session.json: file not found")


def test_all_problems_are_listed_first_one_first(tmp_path):
    meta = base_meta()
    meta["sensors"]["camera"]["fps"] = -3
    meta["sensors"]["radar"]["adc"] = ["radar/missing.bin"]
    calib = base_calibration()
    calib["camera"]["K"] = [[1.0, 0.0], [0.0, 1.0]]
    root = make_session(tmp_path / "s", meta=meta, calib=calib)
    problems = S.validate_session(root)
    assert len(problems) == 3, problems
    assert "sensors.camera.fps is -3" in problems[0]
    assert "sensors.radar.adc[0]" in problems[1]
    assert "calibration.json: camera.K" in problems[2]


def test_unknown_keys_are_warnings_only(tmp_path):
    meta = base_meta()
    meta["operator"] = "ana"
    meta["sensors"]["camera"]["exposure_ms"] = 8
    meta["extra"]["anything"] = {"goes": [1, 2]}  # free: no warning
    root = make_session(tmp_path / "s", meta=meta)
    with pytest.warns(RadteachWarning) as record:
        assert S.validate_session(root) == []
    messages = [str(w.message) for w in record]
    assert any("unknown key operator ignored" in m and "under 'extra'" in m for m in messages)
    assert any("unknown key sensors.camera.exposure_ms ignored" in m for m in messages)
    assert not any("anything" in m for m in messages)
    with pytest.warns(RadteachWarning):
        assert S.load_session(root).meta["operator"] == "ana"


def test_timestamps_in_milliseconds_are_warned_about(tmp_path):
    meta = base_meta()
    meta["sensors"]["radar"]["timestamps"] = "radar/ms.csv"
    root = make_session(tmp_path / "s", meta=meta)
    (root / "radar" / "ms.csv").write_text(csv_text([50.0 * i for i in range(10)]))
    with pytest.warns(RadteachWarning, match="median step between timestamps is 50 s, expected about 0.05 s"):
        assert S.validate_session(root) == []


# ---------------------------------------------------------------------- calibration transforms


def calibration(position=(0.0, 0.0, 0.0), yaw=0.0, pitch=0.0, roll=0.0, R=ALIGNED, t=(0.0, 0.0, 0.0),
                dist=(0.0,) * 5) -> S.CameraCalibration:
    return S.CameraCalibration(K=K, dist=dist, width=W, height=H, R=R, t=t,
                               radar_pose=S.RadarPose(position, yaw, pitch, roll))


def test_radar_origin_maps_to_its_world_position():
    c = calibration(position=(1.5, -2.0, 1.0))
    np.testing.assert_allclose(c.radar_to_world([0.0, 0.0, 0.0]), [1.5, -2.0, 1.0])
    np.testing.assert_allclose(c.radar_to_world([0.0, 3.0, 0.0]), [1.5, 1.0, 1.0])  # pitch 0: boresight = world +y
    np.testing.assert_allclose(c.world_to_radar([1.5, -2.0, 0.0]), [0.0, 0.0, -1.0])  # floor below: radar −z


def test_pitched_down_radar_boresight_hits_the_floor():
    c = calibration(position=(0.0, 0.0, 1.0), pitch=-30.0)  # 1 m high, tilted 30° down
    np.testing.assert_allclose(c.radar_to_world([0.0, 2.0, 0.0]), [0.0, 2 * math.cos(math.radians(30)), 0.0],
                               atol=1e-12)


@pytest.mark.parametrize(
    ("yaw", "pitch", "roll", "radar_point", "world_direction"),
    [
        (90.0, 0.0, 0.0, (0, 1, 0), (-1, 0, 0)),  # yaw > 0: boresight turns counter-clockwise seen from above
        (0.0, 90.0, 0.0, (0, 1, 0), (0, 0, 1)),  # pitch > 0: boresight up
        (0.0, 0.0, 90.0, (0, 0, 1), (1, 0, 0)),  # roll > 0: the radar's top leans to its right
        (0.0, 0.0, 90.0, (0, 1, 0), (0, 1, 0)),  # roll keeps the boresight
        # order Rz·Rx: pitch the boresight up 30°, then yaw it 90° left (Rx·Rz would give (−1, 0, 0))
        (90.0, 30.0, 0.0, (0, 1, 0), (-math.cos(math.radians(30)), 0, 0.5)),
    ],
)
def test_rotation_convention_by_hand(yaw, pitch, roll, radar_point, world_direction):
    c = calibration(position=(0.0, 0.0, 2.0), yaw=yaw, pitch=pitch, roll=roll)
    np.testing.assert_allclose(c.radar_to_world(radar_point), np.add(world_direction, [0, 0, 2.0]), atol=1e-12)
    np.testing.assert_allclose(
        S.rotation_matrix(yaw, pitch, roll) @ radar_point, world_direction, atol=1e-12
    )


def test_transforms_invert_and_vectorise():
    rng = np.random.default_rng(1)
    c = calibration(position=(0.3, -1.0, 2.2), yaw=25.0, pitch=-12.0, roll=4.0, t=(0.05, -0.1, 0.02))
    p = rng.normal(size=(4, 5, 3))
    np.testing.assert_allclose(c.world_to_radar(c.radar_to_world(p)), p, atol=1e-12)
    np.testing.assert_allclose(c.camera_to_radar(c.radar_to_camera(p)), p, atol=1e-12)
    np.testing.assert_allclose(c.camera_to_world(c.world_to_camera(p)), p, atol=1e-12)
    assert c.world_to_camera(p).shape == (4, 5, 3)
    r = c.R_world_radar
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    # p_cam = R · p_radar + t, checked per point against the plain formula
    np.testing.assert_allclose(c.radar_to_camera(p)[2, 3], np.asarray(ALIGNED) @ p[2, 3] + [0.05, -0.1, 0.02])
    with pytest.raises(DataFormatError, match=r"shape \[4, 2\], expected \[..., 3\]"):
        c.radar_to_world(np.zeros((4, 2)))


def test_point_straight_ahead_lands_at_the_image_centre():
    c = calibration()
    np.testing.assert_allclose(c.project(c.radar_to_camera([0.0, 5.0, 0.0])), [32.0, 24.0])
    # 1 m right at 5 m: u = cx + fx · 1/5; 1 m up: v = cy − fy · 1/5 (image y points down)
    np.testing.assert_allclose(c.project(c.radar_to_camera([1.0, 5.0, 0.0])), [42.0, 24.0])
    np.testing.assert_allclose(c.project(c.radar_to_camera([0.0, 5.0, 1.0])), [32.0, 14.0])
    assert np.isnan(c.project(c.radar_to_camera([0.0, -5.0, 0.0]))).all()  # behind the camera


def test_world_point_at_radar_height_ahead_projects_to_centre():
    c = calibration(position=(2.0, 1.0, 1.5), yaw=90.0)  # boresight along world −x
    np.testing.assert_allclose(c.project(c.world_to_camera([-2.0, 1.0, 1.5])), [32.0, 24.0], atol=1e-9)


def test_projection_with_distortion_matches_opencv():
    dist = (0.12, -0.05, 0.003, -0.002, 0.01)
    c = calibration(dist=dist, R=S.rotation_matrix(3.0, -2.0, 1.0) @ np.asarray(ALIGNED), t=(0.02, 0.05, -0.01))
    pts = np.random.default_rng(2).uniform([-1.5, 2.0, -1.0], [1.5, 6.0, 1.0], size=(20, 3))
    cam = c.radar_to_camera(pts)
    ref, _ = cv2.projectPoints(cam, np.zeros(3), np.zeros(3), np.asarray(K), np.asarray(dist))
    np.testing.assert_allclose(c.project(cam), ref[:, 0, :], rtol=1e-9, atol=1e-9)


def test_calibration_round_trips_through_the_dict(session_dir):
    c = S.load_session(session_dir).calibration
    assert c.to_dict() == base_calibration()


# ---------------------------------------------------------------------- writers


def test_writers_build_a_session_that_loads(tmp_path):
    root = tmp_path / "written"
    meta = base_meta()
    S.write_session_json(root, meta)
    S.write_calibration(root, S.CameraCalibration.from_dict(base_calibration()))
    radar_t = np.array([0.1 * 3 + 0.05 * i for i in range(10)])  # values with long reprs
    camera_t = np.cumsum(np.full(6, 0.1)) + 1 / 3
    S.write_timestamps(root / "radar" / "frame_times.csv", radar_t)
    S.write_timestamps(root / "camera" / "frame_times.csv", camera_t)
    (root / "radar" / "radar.cfg").write_text(CFG)
    np.zeros(10 * BYTES_PER_FRAME, np.uint8).tofile(root / "radar" / "adc_data.bin")
    write_video(root / "camera" / "video.avi", 6)
    text = (root / "radar" / "frame_times.csv").read_text()
    assert text.startswith("frame,t\n0,0.30000000000000004\n1,0.35000000000000003\n")
    s = S.load_session(root)
    np.testing.assert_array_equal(s.radar_times, radar_t)  # exact: full float64 precision in the CSV
    np.testing.assert_array_equal(s.camera_times, camera_t + 7.25)
    assert s.meta == meta


def test_writers_refuse_to_overwrite(session_dir):
    before = {p: p.read_bytes() for p in session_dir.rglob("*") if p.is_file()}
    calls = [
        lambda: S.write_session_json(session_dir, base_meta()),
        lambda: S.write_calibration(session_dir, base_calibration()),
        lambda: S.write_timestamps(session_dir / "radar" / "frame_times.csv", [0.0, 1.0]),
    ]
    for call in calls:
        with pytest.raises(S.SessionFileExistsError, match="already exists") as exc:
            call()
        assert isinstance(exc.value, FileExistsError) and isinstance(exc.value, DataFormatError)
    assert {p: p.read_bytes() for p in session_dir.rglob("*") if p.is_file()} == before


def test_writers_check_what_they_write(tmp_path):
    meta = base_meta()
    meta["sensors"]["camera"]["fps"] = -3
    with pytest.raises(DataFormatError, match=r"sensors.camera.fps is -3, expected a number > 0"):
        S.write_session_json(tmp_path / "w", meta)
    with pytest.raises(DataFormatError, match=r"t\[2\] is 0.1, expected > t\[1\] = 0.2"):
        S.write_timestamps(tmp_path / "w" / "t.csv", [0.0, 0.2, 0.1])
    calib = base_calibration()
    calib["radar_to_camera"]["R"] = [[2.0, 0, 0], [0, 1, 0], [0, 0, 1]]
    with pytest.raises(DataFormatError, match="radar_to_camera.R is"):
        S.write_calibration(tmp_path / "w", calib)
    assert not (tmp_path / "w" / "session.json").exists() and not (tmp_path / "w" / "t.csv").exists()


# ---------------------------------------------------------------------- ground truth


def ground_truth(absent_activity=-1) -> S.GroundTruth:
    t = 0.1 * np.arange(5, dtype=np.float64)
    joints = np.random.default_rng(3).uniform(0, 2, (5, 2, 3, 3)).astype(np.float32)
    activity = np.array([[0, 1], [0, 1], [2, 1], [2, -1], [2, -1]], dtype=np.int64)
    joints[3:, 1] = np.nan
    activity[3, 1] = absent_activity
    return S.GroundTruth(
        t=t, person_id=np.array([4, 7], np.int64), joints=joints, activity=activity,
        joint_names=("head", "pelvis", "left_foot"), activities=("walking", "running", "falling"),
        people=({"id": 4, "height_m": 1.8, "clothing": "cotton"}, {"id": 7, "height_m": 1.6}), rate_hz=10.0,
    )


def test_ground_truth_round_trip_and_only_through_load_ground_truth(tmp_path):
    meta = base_meta()
    meta["simulated"] = True
    meta["ground_truth"] = "ground_truth"
    root = make_session(tmp_path / "s", meta=meta)
    gt = ground_truth()
    assert S.write_ground_truth(root, gt) == root / "ground_truth"
    s = S.load_session(root)
    assert s.simulated and not hasattr(s, "ground_truth")
    for source in (s, root):
        back = S.load_ground_truth(source)
        np.testing.assert_array_equal(back.t, gt.t)
        np.testing.assert_array_equal(back.joints, gt.joints)
        np.testing.assert_array_equal(back.activity, gt.activity)
        assert back.joints.dtype == np.float32 and back.activity.dtype == np.int64
        assert back.person_id.tolist() == [4, 7] and back.joint_names == ("head", "pelvis", "left_foot")
        assert back.people[0]["clothing"] == "cotton" and back.rate_hz == 10.0
    with pytest.raises(S.SessionFileExistsError):
        S.write_ground_truth(root, gt)


def test_broken_ground_truth_is_a_session_problem(tmp_path):
    meta = base_meta()
    meta["simulated"] = True
    meta["ground_truth"] = "gt"
    root = make_session(tmp_path / "s", meta=meta)
    gt = ground_truth()
    (root / "gt").mkdir()
    (root / "gt" / "meta.json").write_text(json.dumps(gt.meta()))
    np.savez(root / "gt" / "people.npz", t=gt.t, person_id=gt.person_id, joints=gt.joints[:, :, :2],
             activity=gt.activity)
    assert first_problem(root) == (
        f"{root}/gt/people.npz: joints has shape [5, 2, 2, 3], expected [5, 2, 3, 3], float32 [T, P, J, 3] "
        "(world metres, NaN where absent) (T = len(t), P = len(person_id), J = 3 joint_names)"
    )
    with pytest.raises(DataFormatError, match="joints has shape"):
        S.load_ground_truth(root)


def test_ground_truth_absent_means_nan_joints(tmp_path):
    with pytest.raises(DataFormatError, match=r"at t\[3\], person 7: activity is 1 \(present\) but joints are not"):
        S.write_ground_truth(tmp_path, ground_truth(absent_activity=1))
    assert not (tmp_path / "ground_truth").exists()


def test_no_ground_truth_in_a_real_session(session_dir):
    with pytest.raises(DataFormatError, match="ground_truth is null or absent"):
        S.load_ground_truth(session_dir)
