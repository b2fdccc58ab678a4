"""Session folders: read, validate and write (the format: ``data_schema/session/README.md``).

A session is a folder holding one recording::

    session.json          what is where: sensors, files, clock offsets, environment tags
    calibration.json      camera intrinsics, radar→camera extrinsics, the radar's pose in the world
    radar/                chirp cfg, DCA1000 .bin capture(s), frame_times.csv
    camera/               a video file (or a folder of images), frame_times.csv
    ground_truth/         simulated sessions only: people.npz + meta.json (read by `load_ground_truth`)

`load_session` checks everything (JSON Schemas in ``data_schema/session/``, referenced files, the
timestamp CSVs, frame counts of the capture and the video) and raises a `DataFormatError` naming the
file and JSON field of the first problem; `validate_session` returns all of them. The returned
`Session` gives times on the reference (radar) clock only, streams camera frames one at a time and
radar frames a chunk at a time. Ground truth is deliberately not part of `Session`.

The writers (`write_session_json`, `write_calibration`, `write_timestamps`, `write_ground_truth`)
serve the simulator and users' conversion scripts; they validate what they write and never
overwrite an existing file (`SessionFileExistsError`).
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import warnings
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from functools import cache
from pathlib import Path
from typing import Any

import cv2
import jsonschema
import numpy as np

from radteach.errors import DataFormatError, RadteachError, RadteachWarning
from radteach.io import dca1000, ti_cfg
from radteach.io.ti_cfg import RadarConfig

PathLike = str | os.PathLike

SCHEMA_VERSION = "1.0"
SCHEMA_DIR = Path(__file__).resolve().parents[2] / "data_schema" / "session"
SCHEMAS = {
    "session": "session.schema.json",
    "calibration": "calibration.schema.json",
    "ground_truth_meta": "ground_truth_meta.schema.json",
}
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
TIMESTAMP_HEADER = "frame,t"
GROUND_TRUTH_ARRAYS = ("t", "person_id", "joints", "activity")
ROTATION_TOLERANCE = 1e-3  # max |RᵀR − I| accepted for a hand-typed rotation matrix

_IMAGE_NAME = re.compile(r"^(?P<prefix>.*?)(?P<number>\d+)$")


class SessionFileExistsError(DataFormatError, FileExistsError):
    """A writer was asked to create a file that already exists (radteach never overwrites one)."""


# ====================================================================== calibration


def rotation_matrix(yaw_deg: float, pitch_deg: float, roll_deg: float) -> np.ndarray:
    """``R_world_radar = Rz(yaw) · Rx(pitch) · Ry(roll)`` (float64 [3, 3]), angles in degrees.

    With all angles 0 the radar's axes are the world's (boresight +y along world +y, radar up +z
    along world up). Read right to left as rotations of the radar about its own axes: roll about the
    boresight (y), then pitch about its x axis, then yaw about the vertical. Signs (right-hand rule):

    - yaw > 0 turns the boresight counter-clockwise seen from above (from +y towards −x);
    - pitch > 0 tilts the boresight up (a radar on a wall looking down at the room has pitch < 0);
    - roll > 0 leans the radar's top (+z) towards its right (+x), i.e. clockwise seen from behind.
    """
    y, p, r = (math.radians(float(a)) for a in (yaw_deg, pitch_deg, roll_deg))
    cy, sy, cp, sp, cr, sr = math.cos(y), math.sin(y), math.cos(p), math.sin(p), math.cos(r), math.sin(r)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    ry = np.array([[cr, 0.0, sr], [0.0, 1.0, 0.0], [-sr, 0.0, cr]])
    return rz @ rx @ ry


def _points(points: Any) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise DataFormatError(f"points have shape {list(p.shape)}, expected [..., 3] (x, y, z in metres)")
    return p


def _readonly(a: Any, dtype: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    out = np.array(a, dtype=dtype)
    if shape is not None and out.shape != shape:
        raise DataFormatError(f"array has shape {list(out.shape)}, expected {list(shape)}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class RadarPose:
    """The radar's pose in the world frame (floor z = 0), ``p_world = R_world_radar · p_radar + position``.

    Attributes:
        position: float64 [3], the radar's origin (antenna array centre) in world metres; z is its height.
        yaw_deg, pitch_deg, roll_deg: the angles of `rotation_matrix` (degrees).
        R_world_radar: float64 [3, 3], ``Rz(yaw) · Rx(pitch) · Ry(roll)``, derived from the angles.
    """

    position: np.ndarray
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    roll_deg: float = 0.0
    R_world_radar: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _readonly(self.position, np.float64, (3,)))
        for name in ("yaw_deg", "pitch_deg", "roll_deg"):
            object.__setattr__(self, name, float(getattr(self, name)))
        rot = _readonly(rotation_matrix(self.yaw_deg, self.pitch_deg, self.roll_deg), np.float64)
        object.__setattr__(self, "R_world_radar", rot)


@dataclass(frozen=True, eq=False)
class CameraCalibration:
    """Everything in ``calibration.json``: camera intrinsics, radar→camera extrinsics, the radar's pose.

    Attributes:
        K: float64 [3, 3] camera matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` (pixels).
        dist: float64 [5] OpenCV distortion ``[k1, k2, p1, p2, k3]``.
        width, height: image size the intrinsics belong to (pixels).
        R: float64 [3, 3] rotation radar frame → OpenCV camera frame (x right, y down, z forward).
        t: float64 [3] radar origin in camera coordinates (m); ``p_cam = R · p_radar + t``.
        radar_pose: `RadarPose` (radar frame → world frame, floor z = 0).
        reprojection_error_px: RMS reprojection error of the calibration (pixels), if known.

    The transforms take and return float64 ``[..., 3]`` arrays (any leading shape).
    """

    K: np.ndarray
    dist: np.ndarray
    width: int
    height: int
    R: np.ndarray
    t: np.ndarray
    radar_pose: RadarPose
    reprojection_error_px: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _readonly(self.K, np.float64, (3, 3)))
        object.__setattr__(self, "dist", _readonly(self.dist, np.float64, (5,)))
        object.__setattr__(self, "R", _readonly(self.R, np.float64, (3, 3)))
        object.__setattr__(self, "t", _readonly(self.t, np.float64, (3,)))
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        if self.reprojection_error_px is not None:
            object.__setattr__(self, "reprojection_error_px", float(self.reprojection_error_px))

    @property
    def R_world_radar(self) -> np.ndarray:
        """float64 [3, 3] rotation radar frame → world frame (`RadarPose.R_world_radar`)."""
        return self.radar_pose.R_world_radar

    def radar_to_world(self, points: Any) -> np.ndarray:
        """Radar-frame points [..., 3] (m) → world frame: ``R_world_radar · p + position``."""
        return _points(points) @ self.R_world_radar.T + self.radar_pose.position

    def world_to_radar(self, points: Any) -> np.ndarray:
        """World points [..., 3] (m) → radar frame: ``R_world_radarᵀ · (p − position)``."""
        return (_points(points) - self.radar_pose.position) @ self.R_world_radar

    def radar_to_camera(self, points: Any) -> np.ndarray:
        """Radar-frame points [..., 3] (m) → OpenCV camera frame: ``R · p + t``."""
        return _points(points) @ self.R.T + self.t

    def camera_to_radar(self, points: Any) -> np.ndarray:
        """OpenCV camera-frame points [..., 3] (m) → radar frame: ``Rᵀ · (p − t)``."""
        return (_points(points) - self.t) @ self.R

    def world_to_camera(self, points: Any) -> np.ndarray:
        """World points [..., 3] (m) → OpenCV camera frame (through the radar frame)."""
        return self.radar_to_camera(self.world_to_radar(points))

    def camera_to_world(self, points: Any) -> np.ndarray:
        """OpenCV camera-frame points [..., 3] (m) → world frame."""
        return self.radar_to_world(self.camera_to_radar(points))

    def project(self, points_cam: Any) -> np.ndarray:
        """Camera-frame points [..., 3] → pixel coordinates float64 [..., 2] (u right, v down).

        OpenCV's pinhole model with distortion ``[k1, k2, p1, p2, k3]`` (as ``cv2.projectPoints``);
        points at or behind the camera (z ≤ 0) give NaN.
        """
        p = _points(points_cam)
        z = p[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x, y = p[..., 0] / z, p[..., 1] / z
        k1, k2, p1, p2, k3 = self.dist
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        k = self.K
        uv = np.stack([k[0, 0] * xd + k[0, 1] * yd + k[0, 2], k[1, 1] * yd + k[1, 2]], axis=-1)
        uv[z <= 0] = np.nan
        return uv

    def to_dict(self) -> dict[str, Any]:
        """The ``calibration.json`` object."""
        pose = self.radar_pose
        out: dict[str, Any] = {
            "camera": {"K": self.K.tolist(), "dist": self.dist.tolist(), "width": self.width, "height": self.height},
            "radar_to_camera": {"R": self.R.tolist(), "t": self.t.tolist()},
            "radar_pose_world": {
                "position": pose.position.tolist(),
                "yaw_deg": pose.yaw_deg,
                "pitch_deg": pose.pitch_deg,
                "roll_deg": pose.roll_deg,
            },
        }
        if self.reprojection_error_px is not None:
            out["reprojection_error_px"] = self.reprojection_error_px
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CameraCalibration:
        """Build from a ``calibration.json`` object that passed the schema (no checks here)."""
        cam, ext, pose = d["camera"], d["radar_to_camera"], d["radar_pose_world"]
        return cls(
            K=cam["K"],
            dist=cam["dist"],
            width=cam["width"],
            height=cam["height"],
            R=ext["R"],
            t=ext["t"],
            radar_pose=RadarPose(pose["position"], pose["yaw_deg"], pose["pitch_deg"], pose["roll_deg"]),
            reprojection_error_px=d.get("reprojection_error_px"),
        )


# ====================================================================== JSON + schema helpers


@cache
def load_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) ``kind`` of `SCHEMAS`: session, calibration, ground_truth_meta."""
    path = SCHEMA_DIR / SCHEMAS[kind]
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RuntimeError(
            f"{path}: schema not found; radteach.io.session reads data_schema/session/ of the source checkout"
        ) from None


@cache
def _validator(kind: str) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(load_schema(kind))


class _JsonProblem(Exception):
    pass


def _no_constant(name: str) -> None:
    raise _JsonProblem(f"{name} is not valid JSON, expected a finite number")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _JsonProblem(f"key '{key}' appears twice in one object, expected each key once")
        out[key] = value
    return out


def _read_json(path: Path, what: str, problems: list[str]) -> Any:
    """Parsed JSON of ``path``, or None after appending the problem (missing, not JSON, NaN, duplicates)."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        problems.append(f"{path}: file not found, expected {what}")
        return None
    except IsADirectoryError:
        problems.append(f"{path}: is a folder, expected {what}")
        return None
    except UnicodeDecodeError as exc:
        problems.append(f"{path}: byte {exc.start} is not UTF-8 text, expected {what} (JSON)")
        return None
    try:
        return json.loads(text, parse_constant=_no_constant, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as exc:
        problems.append(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON ({exc.msg}), expected {what}")
    except _JsonProblem as exc:
        problems.append(f"{path}: {exc}")
    return None


def _json_path(parts: Sequence[Any]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _show(value: Any, limit: int = 70) -> str:
    text = json.dumps(value, ensure_ascii=False)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _resolve(schema: Mapping[str, Any], root: Mapping[str, Any]) -> dict[str, Any]:
    """``schema`` with a local ``$ref`` (``#/$defs/name``) merged in; local keys win."""
    schema = dict(schema)
    ref = schema.pop("$ref", None)
    if isinstance(ref, str) and ref.startswith("#/"):
        target: Any = root
        for part in ref[2:].split("/"):
            target = target[part]
        schema = {**_resolve(target, root), **schema}
    return schema


_TYPE_NAMES = {
    "number": "a number",
    "integer": "an integer",
    "string": "a string",
    "boolean": "true or false",
    "array": "an array",
    "object": "an object",
    "null": "null",
}


def _describe(schema: Mapping[str, Any], root: Mapping[str, Any]) -> str:
    """What a schema expects, as a short phrase for messages ("a number > 0")."""
    s = _resolve(schema, root)
    if "title" in s:
        return str(s["title"])
    if "const" in s:
        return _show(s["const"])
    if "enum" in s:
        return "one of " + ", ".join(_show(v) for v in s["enum"])
    if "anyOf" in s:
        return " or ".join(_describe(sub, root) for sub in s["anyOf"])
    types = s.get("type")
    if isinstance(types, list):
        text = " or ".join(_TYPE_NAMES.get(t, t) for t in types)
    else:
        text = _TYPE_NAMES.get(types, "a value") if types else "a value"
    if types == "string" and s.get("minLength") == 1:
        text = "a non-empty string"
    bounds = []
    if "minimum" in s and "maximum" in s:
        bounds.append(f"from {s['minimum']} to {s['maximum']}")
    else:
        if "minimum" in s:
            bounds.append(f"≥ {s['minimum']}")
        if "maximum" in s:
            bounds.append(f"≤ {s['maximum']}")
    if "exclusiveMinimum" in s:
        bounds.append(f"> {s['exclusiveMinimum']}")
    if "exclusiveMaximum" in s:
        bounds.append(f"< {s['exclusiveMaximum']}")
    if bounds:
        text += " " + " and ".join(bounds)
    if types == "object" and s.get("required"):
        text += " with keys " + ", ".join(s["required"])
    return text


def _schema_problems(instance: Any, kind: str, where: str) -> list[tuple[tuple[Any, ...], str]]:
    """(JSON path, message) of every schema violation of ``instance``, in schema order."""
    root = load_schema(kind)
    out: list[tuple[tuple[Any, ...], str]] = []
    for err in _validator(kind).iter_errors(instance):
        path = tuple(err.absolute_path)
        if err.validator == "required":
            props = err.schema.get("properties", {})
            for key in err.validator_value:
                if isinstance(err.instance, dict) and key not in err.instance and (*path, key) not in {
                    p for p, _ in out
                }:
                    expected = _describe(props.get(key, {}), root)
                    out.append(((*path, key), f"{where}: {_json_path((*path, key))} is missing, expected {expected}"))
            continue
        if any(path[: len(p)] == p and len(path) > len(p) for p, _ in out):
            continue  # inside a value already reported (e.g. the rows of a matrix with too few rows)
        name = _json_path(path) or "the top level"
        found = _show(err.instance)
        if err.validator in ("minItems", "maxItems") and isinstance(err.instance, list):
            found += f" ({len(err.instance)} items)"
        elif err.validator == "uniqueItems":
            found += " (with repeated items)"
        out.append((path, f"{where}: {name} is {found}, expected {_describe(err.schema, root)}"))
    return out


def _warn_unknown_keys(instance: Any, schema: Mapping[str, Any], root: Mapping[str, Any], where: str,
                       path: tuple[Any, ...] = ()) -> None:
    """Warn about keys a schema object does not list (unless it says ``additionalProperties: true``)."""
    s = _resolve(schema, root)
    if isinstance(instance, dict) and "properties" in s:
        props = s["properties"]
        if s.get("additionalProperties") is not True:
            for key in instance:
                if key not in props:
                    hint = " (free data belongs under 'extra')" if not path and "extra" in props else ""
                    warnings.warn(
                        f"{where}: unknown key {_json_path((*path, key))} ignored, expected one of "
                        f"{', '.join(props)}{hint}",
                        RadteachWarning,
                        stacklevel=3,
                    )
        for key, sub in props.items():
            if key in instance:
                _warn_unknown_keys(instance[key], sub, root, where, (*path, key))
    elif isinstance(instance, list) and isinstance(s.get("items"), dict):
        for i, item in enumerate(instance):
            _warn_unknown_keys(item, s["items"], root, where, (*path, i))


def _check_json(instance: Any, kind: str, where: str, problems: list[str]) -> set[tuple[Any, ...]]:
    """Schema problems appended to ``problems``; returns the JSON paths that failed; warns on unknown keys."""
    found = _schema_problems(instance, kind, where)
    problems.extend(msg for _, msg in found)
    _warn_unknown_keys(instance, load_schema(kind), load_schema(kind), where)
    return {p for p, _ in found}


def _clean(bad: set[tuple[Any, ...]], prefix: tuple[Any, ...]) -> bool:
    """No schema problem at ``prefix``, inside it, or at one of its parents."""
    return not any(p[: len(prefix)] == prefix or prefix[: len(p)] == p for p in bad)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return value.as_posix()
    return value


# ====================================================================== semantic checks


def _check_created(meta: dict[str, Any], where: str, problems: list[str]) -> None:
    text = meta["created"]
    try:
        datetime.fromisoformat(text[:-1] + "+00:00" if text.endswith(("Z", "z")) else text)
    except ValueError:
        problems.append(
            f"{where}: created is {_show(text)}, expected an ISO 8601 date and time, e.g. 2024-05-17T14:03:00+02:00"
        )


def _check_calibration(calib: dict[str, Any], where: str, problems: list[str], bad: set[tuple[Any, ...]]) -> None:
    """Checks the schema cannot express: the form of K, R a rotation."""
    if _clean(bad, ("camera", "K")):
        k = np.asarray(calib["camera"]["K"], dtype=np.float64)
        if k[2].tolist() != [0.0, 0.0, 1.0] or k[1, 0] != 0:
            problems.append(
                f"{where}: camera.K is {_show(calib['camera']['K'])}, expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]]"
            )
        elif k[0, 0] <= 0 or k[1, 1] <= 0:
            problems.append(
                f"{where}: camera.K has fx={k[0, 0]:g}, fy={k[1, 1]:g}, expected focal lengths > 0 (pixels)"
            )
    if _clean(bad, ("radar_to_camera", "R")):
        r = np.asarray(calib["radar_to_camera"]["R"], dtype=np.float64)
        err = float(np.abs(r.T @ r - np.eye(3)).max())
        det = float(np.linalg.det(r))
        if err > ROTATION_TOLERANCE or det < 0:
            problems.append(
                f"{where}: radar_to_camera.R is {_show(calib['radar_to_camera']['R'])} (max |RᵀR − I| = {err:.3g}, "
                f"det = {det:.3g}), expected a rotation matrix (orthonormal, det +1, to {ROTATION_TOLERANCE:g})"
            )


def read_timestamps(path: PathLike) -> np.ndarray:
    """Read a ``frame,t`` CSV (float64 [N] seconds on the sensor's own clock); raises `DataFormatError`."""
    problems: list[str] = []
    t = _read_timestamps(Path(path), problems)
    if t is None:
        raise DataFormatError(problems[0])
    return t


def _read_timestamps(path: Path, problems: list[str]) -> np.ndarray | None:
    """Parse a timestamp CSV, streaming; the first problem is appended with ``file:line``."""
    expected = f"a CSV with header '{TIMESTAMP_HEADER}' and one row per frame"
    if not path.is_file():
        problems.append(f"{path}: {'is a folder' if path.is_dir() else 'file not found'}, expected {expected}")
        return None
    times: list[float] = []
    header_seen = False
    last_line = 0
    with open(path, encoding="utf-8-sig", newline="") as f:
        for number, raw in enumerate(f, start=1):
            line = raw.strip()
            if not line:
                continue
            if not header_seen:
                if line.replace(" ", "") != TIMESTAMP_HEADER:
                    problems.append(f"{path}:{number}: header is {line!r}, expected '{TIMESTAMP_HEADER}'")
                    return None
                header_seen = True
                continue
            fields = [x.strip() for x in line.split(",")]
            if len(fields) != 2:
                problems.append(f"{path}:{number}: {len(fields)} fields ({line!r}), expected 2 (frame,t)")
                return None
            frame, text = fields
            index = len(times)
            if frame != str(index) and not (frame.isdigit() and int(frame) == index):
                problems.append(
                    f"{path}:{number}: frame is {frame!r}, expected {index} "
                    "(frames numbered 0, 1, 2, ..., one row each)"
                )
                return None
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                problems.append(f"{path}:{number}: t is {text!r}, expected a finite time in seconds")
                return None
            if times and value <= times[-1]:
                problems.append(
                    f"{path}:{number}: t is {text}, expected > {times[-1]!r} (frame {index - 1} on line "
                    f"{last_line}; timestamps must increase)"
                )
                return None
            times.append(value)
            last_line = number
    if not header_seen:
        problems.append(f"{path}: empty file, expected {expected}")
        return None
    if not times:
        problems.append(f"{path}: no rows after the header, expected one row per frame")
        return None
    return np.asarray(times, dtype=np.float64)


def _warn_rate(t: np.ndarray, rate_hz: float, where: str, field_name: str) -> None:
    """Warn when the median timestamp step is far from 1/rate (e.g. milliseconds written as seconds)."""
    if t.size < 2:
        return
    step = float(np.median(np.diff(t)))
    if not 0.5 <= step * rate_hz <= 2.0:
        warnings.warn(
            f"{where}: median step between timestamps is {step:.6g} s, expected about {1 / rate_hz:.6g} s "
            f"({field_name} = {rate_hz:g}); are the times in seconds?",
            RadteachWarning,
            stacklevel=4,
        )


def image_files(folder: PathLike) -> list[Path]:
    """The frames of an image folder in order: PNG/JPG files named ``<prefix><zero-padded number>``.

    Raises `DataFormatError` when the names mix prefixes or number widths (lexical order would not
    be frame order) or the folder holds no image. Other files are ignored with a warning.
    """
    problems: list[str] = []
    files = _image_files(Path(folder), problems)
    if files is None:
        raise DataFormatError(problems[0])
    return files


def _image_files(folder: Path, problems: list[str]) -> list[Path] | None:
    images, others = [], []
    for p in sorted(folder.iterdir()):
        if p.name.startswith("."):
            continue
        (images if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES else others).append(p)
    if others:
        warnings.warn(
            f"{folder}: {len(others)} entries that are not PNG/JPG images ignored (first: {others[0].name})",
            RadteachWarning,
            stacklevel=4,
        )
    if not images:
        problems.append(f"{folder}: no PNG/JPG images, expected camera frames named e.g. 000000.png, 000001.png, ...")
        return None
    first = _IMAGE_NAME.match(images[0].stem)
    for p in images:
        m = _IMAGE_NAME.match(p.stem)
        if (
            first is None
            or m is None
            or m["prefix"] != first["prefix"]
            or len(m["number"]) != len(first["number"])
            or p.suffix.lower() != images[0].suffix.lower()
        ):
            problems.append(
                f"{p}: name does not follow {images[0].name}, expected one prefix, zero-padded numbers of one "
                "width and one extension for every frame (e.g. 000000.png, 000001.png, ...)"
            )
            return None
    return images


@dataclass(frozen=True)
class _CameraSource:
    path: Path
    images: tuple[Path, ...] | None  # None: a video file
    num_frames: int
    width: int
    height: int


def _inspect_camera(path: Path, problems: list[str]) -> _CameraSource | None:
    if path.is_dir():
        files = _image_files(path, problems)
        if files is None:
            return None
        img = cv2.imread(str(files[0]), cv2.IMREAD_UNCHANGED)
        if img is None:
            problems.append(f"{files[0]}: OpenCV cannot read it, expected a PNG or JPG image")
            return None
        return _CameraSource(path, tuple(files), len(files), int(img.shape[1]), int(img.shape[0]))
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            problems.append(
                f"{path}: OpenCV cannot open it as a video, expected a video file (e.g. MJPG .avi, H.264 .mp4) "
                "or a folder of images"
            )
            return None
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        width, height = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        if n <= 0:  # containers without a frame count: count by demuxing, frame by frame
            n = 0
            while cap.grab():
                n += 1
    finally:
        cap.release()
    if n <= 0:
        problems.append(f"{path}: video has no frames, expected at least one")
        return None
    return _CameraSource(path, None, n, width, height)


def _file(base: Path, rel: str, where: str, key: str, expected: str, problems: list[str], *,
          folder_ok: bool = False) -> Path | None:
    p = base / rel
    if p.is_file() or (folder_ok and p.is_dir()):
        return p
    state = "is a folder" if p.is_dir() else "not found"
    problems.append(f"{where}: {key}: {p} {state}, expected {expected}")
    return None


# ====================================================================== Session


@dataclass(frozen=True, eq=False)
class Session:
    """A loaded, validated session folder. Build it with `load_session`; treat it as read-only.

    Attributes:
        path: the session folder.
        meta: the parsed ``session.json`` (a dict; do not modify).
        radar_cfg: the parsed chirp configuration (`RadarConfig`).
        adc_paths: the DCA1000 capture files in stream order; empty for a camera-only session
            (``sensors.radar.adc: []``, e.g. the simulator's ``sim.radar.capture=false`` for teacher training).
        lvds_order: the LVDS sample order used to decode them (``session.json`` or the cfg's default).
        radar_times: float64 [radar frames], start of each radar frame on the REFERENCE clock (s):
            the CSV time + ``sensors.radar.clock_offset_s``.
        camera_times: float64 [camera frames], time of each camera frame on the REFERENCE clock (s):
            the CSV time + ``sensors.camera.clock_offset_s``.
        calibration: `CameraCalibration` from ``calibration.json``.
        simulated: written by radteach's simulator.
        environment_tags: ``environment.tags`` (e.g. ``("indoor", "lowlight")``).
        camera_path: the video file or image folder.
        camera_images: the image files of an image folder in frame order; None for a video.

    Ground truth is not here on purpose: only evaluation reads it, through `load_ground_truth`.
    """

    path: Path
    meta: dict[str, Any]
    radar_cfg: RadarConfig
    adc_paths: tuple[Path, ...]
    lvds_order: str
    radar_times: np.ndarray
    camera_times: np.ndarray
    calibration: CameraCalibration
    simulated: bool
    environment_tags: tuple[str, ...]
    camera_path: Path
    camera_images: tuple[Path, ...] | None = None

    @property
    def name(self) -> str:
        return str(self.meta["name"])

    @property
    def num_radar_frames(self) -> int:
        return int(self.radar_times.size)

    @property
    def num_camera_frames(self) -> int:
        return int(self.camera_times.size)

    @property
    def camera_size(self) -> tuple[int, int]:
        """(width, height) of the camera images in pixels."""
        cam = self.meta["sensors"]["camera"]
        return int(cam["width"]), int(cam["height"])

    def radar_frames(
        self, chunk_frames: int = 16, *, start_frame: int = 0, max_frames: int | None = None
    ) -> Iterator[np.ndarray]:
        """The ADC capture, a chunk at a time: complex64 ``[n, loops, tx, rx, samples]`` (`dca1000.read_frames`).

        Frame ``i`` of the stream starts at ``radar_times[i]``. A camera-only session raises `DataFormatError`.
        """
        if not self.adc_paths:
            raise DataFormatError(
                f"{self.path / 'session.json'}: sensors.radar.adc is empty (a camera-only session), "
                "expected a DCA1000 capture for the radar"
            )
        return dca1000.read_frames(
            list(self.adc_paths),
            self.radar_cfg,
            order=self.lvds_order,
            chunk_frames=chunk_frames,
            start_frame=start_frame,
            max_frames=max_frames,
        )

    def iter_camera_frames(self, start: int = 0, stop: int | None = None) -> Iterator[tuple[int, float, np.ndarray]]:
        """Camera frames ``start .. stop-1`` one at a time: ``(index, t_ref (s), BGR uint8 [height, width, 3])``.

        A video is decoded frame by frame with ``cv2.VideoCapture`` (frames before ``start`` are
        decoded and skipped, exact for every codec); an image folder is read one file at a time.
        Raises `DataFormatError` if a frame cannot be read or has another size than ``session.json`` says.
        """
        n = self.num_camera_frames
        stop = n if stop is None else stop
        if not 0 <= start <= stop <= n:
            raise DataFormatError(
                f"{self.camera_path}: frames {start}..{stop} requested, expected 0 ≤ start ≤ stop ≤ {n}"
            )
        return self._iter_camera(start, stop)

    def _iter_camera(self, start: int, stop: int) -> Iterator[tuple[int, float, np.ndarray]]:
        width, height = self.camera_size
        if self.camera_images is not None:
            for i in range(start, stop):
                img = cv2.imread(str(self.camera_images[i]), cv2.IMREAD_COLOR)
                if img is None:
                    raise DataFormatError(
                        f"{self.camera_images[i]}: OpenCV cannot read it, expected a PNG or JPG image"
                    )
                yield i, float(self.camera_times[i]), _check_frame(img, width, height, self.camera_images[i], i)
            return
        cap = cv2.VideoCapture(str(self.camera_path))
        try:
            for i in range(stop):
                if i < start:
                    ok = cap.grab()
                    img = None
                else:
                    ok, img = cap.read()
                if not ok:
                    raise DataFormatError(
                        f"{self.camera_path}: frame {i} cannot be read, expected {self.num_camera_frames} frames "
                        f"({self.meta['sensors']['camera']['timestamps']} has one row per frame)"
                    )
                if img is not None:
                    yield i, float(self.camera_times[i]), _check_frame(img, width, height, self.camera_path, i)
        finally:
            cap.release()


def _check_frame(img: np.ndarray, width: int, height: int, where: Path, index: int) -> np.ndarray:
    if img.shape[:2] != (height, width):
        raise DataFormatError(
            f"{where}: frame {index} is {img.shape[1]}x{img.shape[0]}, expected {width}x{height} "
            "(sensors.camera.width x height)"
        )
    return img


def _session_dir(path: PathLike) -> Path:
    p = Path(path)
    return p.parent if p.name == "session.json" and p.is_file() else p


def _inspect(path: PathLike) -> tuple[list[str], Session | None]:
    """All problems of a session folder, and the `Session` when there are none."""
    base = _session_dir(path)
    problems: list[str] = []
    if not base.is_dir():
        problems.append(f"{base}: {'is a file' if base.exists() else 'folder not found'}, expected a session folder "
                        "holding session.json")
        return problems, None
    where = str(base / "session.json")
    meta = _read_json(base / "session.json", "the session description (data_schema/session/README.md)", problems)
    bad: set[tuple[Any, ...]] = set()
    if meta is not None:
        bad = _check_json(meta, "session", where, problems)
        if _clean(bad, ("created",)):
            _check_created(meta, where, problems)

    # ------------------------------------------------------------ radar
    radar_cfg = None
    adc_paths: list[Path] = []
    lvds_order = None
    radar_times = None
    if meta is not None and _clean(bad, ("sensors", "radar")):
        radar = meta["sensors"]["radar"]
        cfg_path = _file(base, radar["cfg"], where, "sensors.radar.cfg",
                         "a TI mmWave SDK chirp configuration (.cfg)", problems)
        if cfg_path is not None:
            try:
                radar_cfg = ti_cfg.load(cfg_path)
            except RadteachError as exc:
                problems.append(str(exc))
        for i, rel in enumerate(radar["adc"]):
            p = _file(base, rel, where, f"sensors.radar.adc[{i}]", "a DCA1000 raw ADC capture (.bin)", problems)
            if p is not None:
                adc_paths.append(p)
        raw_times = _read_timestamps(base / radar["timestamps"], problems)
        num_frames = None
        if radar_cfg is not None:
            lvds_order = radar["lvds_order"] or radar_cfg.default_lvds_order
        if radar_cfg is not None and adc_paths and len(adc_paths) == len(radar["adc"]):
            _warn_unlisted_splits(adc_paths, where)
            try:
                dca1000.read_frames(adc_paths, radar_cfg, order=lvds_order, max_frames=0).close()
                num_frames = dca1000.capture_info(adc_paths, radar_cfg).num_frames
            except RadteachError as exc:
                problems.append(str(exc))
            period = radar_cfg.frame_period_s
            if period > 0 and abs(radar["frame_rate_hz"] * period - 1) > 0.01:
                warnings.warn(
                    f"{where}: sensors.radar.frame_rate_hz is {radar['frame_rate_hz']:g}, expected "
                    f"{1 / period:g} (1 / framePeriodicity of {cfg_path})",
                    RadteachWarning,
                    stacklevel=3,
                )
        if raw_times is not None:
            if num_frames is not None and raw_times.size != num_frames:
                problems.append(
                    f"{base / radar['timestamps']}: {raw_times.size} timestamps, expected {num_frames} "
                    f"(the frames in sensors.radar.adc, bytes_per_frame={radar_cfg.bytes_per_frame})"
                )
            _warn_rate(raw_times, radar["frame_rate_hz"], str(base / radar["timestamps"]),
                       "sensors.radar.frame_rate_hz")
            radar_times = raw_times + float(radar["clock_offset_s"])

    # ------------------------------------------------------------ camera
    camera = None
    camera_times = None
    if meta is not None and _clean(bad, ("sensors", "camera")):
        cam = meta["sensors"]["camera"]
        frames = _file(base, cam["frames"], where, "sensors.camera.frames",
                       "a video file or a folder of PNG/JPG images", problems, folder_ok=True)
        if frames is not None:
            camera = _inspect_camera(frames, problems)
        if camera is not None and (camera.width, camera.height) != (cam["width"], cam["height"]):
            problems.append(
                f"{where}: sensors.camera.width x height is {cam['width']}x{cam['height']}, expected "
                f"{camera.width}x{camera.height} (the size of the frames in {frames})"
            )
        raw_times = _read_timestamps(base / cam["timestamps"], problems)
        if raw_times is not None:
            if camera is not None and raw_times.size != camera.num_frames:
                source = "video frame count" if camera.images is None else "images in the folder"
                problems.append(
                    f"{base / cam['timestamps']}: {raw_times.size} timestamps, expected {camera.num_frames} "
                    f"(the {source} of {frames})"
                )
            _warn_rate(raw_times, cam["fps"], str(base / cam["timestamps"]), "sensors.camera.fps")
            camera_times = raw_times + float(cam["clock_offset_s"])

    # ------------------------------------------------------------ calibration
    calibration = None
    cal_where = str(base / "calibration.json")
    calib = _read_json(base / "calibration.json", "the calibration (data_schema/session/README.md)", problems)
    if calib is not None:
        cal_bad = _check_json(calib, "calibration", cal_where, problems)
        n_before = len(problems)
        _check_calibration(calib, cal_where, problems, cal_bad)
        if meta is not None and _clean(bad, ("sensors", "camera")) and _clean(cal_bad, ("camera",)):
            cam, ccal = meta["sensors"]["camera"], calib["camera"]
            if (ccal["width"], ccal["height"]) != (cam["width"], cam["height"]):
                problems.append(
                    f"{cal_where}: camera.width x height is {ccal['width']}x{ccal['height']}, expected "
                    f"{cam['width']}x{cam['height']} (sensors.camera in {where}; intrinsics belong to one image size)"
                )
        if not cal_bad and len(problems) == n_before:
            calibration = CameraCalibration.from_dict(calib)

    # ------------------------------------------------------------ ground truth (checked, not kept)
    if meta is not None and _clean(bad, ("ground_truth",)) and meta.get("ground_truth") is not None:
        gt_dir = base / meta["ground_truth"]
        if not gt_dir.is_dir():
            problems.append(f"{where}: ground_truth: {gt_dir} {'is a file' if gt_dir.exists() else 'not found'}, "
                            "expected a folder holding people.npz and meta.json")
        else:
            _read_ground_truth(gt_dir, problems)

    if problems or meta is None:
        return problems, None
    assert radar_cfg is not None and lvds_order is not None and camera is not None  # no problems → all set
    assert radar_times is not None and camera_times is not None and calibration is not None
    radar_times.setflags(write=False)
    camera_times.setflags(write=False)
    return problems, Session(
        path=base,
        meta=meta,
        radar_cfg=radar_cfg,
        adc_paths=tuple(adc_paths),
        lvds_order=lvds_order,
        radar_times=radar_times,
        camera_times=camera_times,
        calibration=calibration,
        simulated=bool(meta["simulated"]),
        environment_tags=tuple(meta["environment"]["tags"]),
        camera_path=camera.path,
        camera_images=camera.images,
    )


def _warn_unlisted_splits(paths: list[Path], where: str) -> None:
    """Warn when a listed mmWave Studio ``<name>_0.bin`` has ``_1.bin``… siblings that are not listed."""
    listed = {p.resolve() for p in paths}
    for p in paths:
        m = re.match(r"^(?P<stem>.+)_0\.bin$", p.name, re.IGNORECASE)
        if m and (p.with_name(f"{m['stem']}_1.bin")).is_file() and p.with_name(f"{m['stem']}_1.bin").resolve() \
                not in listed:
            warnings.warn(
                f"{where}: sensors.radar.adc lists {p.name} but not {m['stem']}_1.bin beside it; list every split "
                "file of a capture, in order",
                RadteachWarning,
                stacklevel=4,
            )


def validate_session(path: PathLike) -> list[str]:
    """Every problem of a session folder (one-line messages naming file and JSON field), first one first.

    An empty list means `load_session` will succeed. Harmless oddities (unknown keys, a frame rate
    that disagrees with the cfg) are `RadteachWarning` warnings, not problems.
    """
    return _inspect(path)[0]


def load_session(path: PathLike) -> Session:
    """Validate and load a session folder (or its ``session.json``); raises `DataFormatError` on the first problem.

    Checks: the JSON Schemas of ``session.json`` and ``calibration.json`` (and of the ground truth's
    ``meta.json`` when there is one), that every referenced file exists, that the chirp cfg parses,
    that the timestamp CSVs parse and increase, that there is one radar timestamp per frame of the ADC
    capture and one camera timestamp per video frame (or image).
    """
    problems, session = _inspect(path)
    if session is None:
        raise DataFormatError(problems[0])
    return session


# ====================================================================== ground truth


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """The simulator's true people (``ground_truth/people.npz`` + ``meta.json``), for evaluation only.

    Attributes:
        t: float64 [T], sample times on the session's reference (radar) clock (s), increasing.
        person_id: int64 [P], the people's ids (``meta.json`` ``people[].id``).
        joints: float32 [T, P, J, 3], joint positions in world metres (floor z = 0); NaN where a
            person is absent.
        activity: int64 [T, P], index into ``activities``; −1 where a person is absent.
        joint_names: the J joint names, in the order of the joints axis.
        activities: the activity class names.
        people: one dict per person (``id``, ``height_m`` and any other keys, e.g. clothing).
        rate_hz: sample rate of ``t`` (Hz).
    """

    t: np.ndarray
    person_id: np.ndarray
    joints: np.ndarray
    activity: np.ndarray
    joint_names: tuple[str, ...]
    activities: tuple[str, ...]
    people: tuple[dict[str, Any], ...]
    rate_hz: float

    def meta(self) -> dict[str, Any]:
        """The ``meta.json`` object."""
        return {
            "joint_names": list(self.joint_names),
            "activities": list(self.activities),
            "people": [dict(p) for p in self.people],
            "rate_hz": float(self.rate_hz),
        }


def _gt_arrays_problems(arrays: Mapping[str, Any], meta: Mapping[str, Any], where: str) -> tuple[list[str], dict]:
    """Check ground-truth arrays against the documented dtypes and shapes and ``meta``: (problems, cast arrays)."""
    specs = {
        "t": ("f", np.float64, "float64 [T] (s, reference clock)"),
        "person_id": ("iu", np.int64, "int64 [P]"),
        "joints": ("f", np.float32, "float32 [T, P, J, 3] (world metres, NaN where absent)"),
        "activity": ("iu", np.int64, "int64 [T, P] (class index, -1 where absent)"),
    }
    out: dict[str, np.ndarray] = {}
    for name, (kinds, dtype, text) in specs.items():
        if name not in arrays:
            return [f"{where}: array '{name}' is missing, expected {text}"], {}
        a = np.asarray(arrays[name])
        if a.dtype.kind not in kinds or (name == "t" and a.dtype != np.float64):
            return [f"{where}: {name} has dtype {a.dtype}, expected {text}"], {}
        out[name] = a.astype(dtype, copy=False)
    t, pid, joints, act = out["t"], out["person_id"], out["joints"], out["activity"]
    if t.ndim != 1 or t.size == 0:
        return [f"{where}: t has shape {list(t.shape)}, expected [T] with T ≥ 1, {specs['t'][2]}"], {}
    if pid.ndim != 1:
        return [f"{where}: person_id has shape {list(pid.shape)}, expected [P], {specs['person_id'][2]}"], {}
    n_t, n_p, n_j = t.size, pid.size, len(meta["joint_names"])
    for name, a, shape in (("joints", joints, (n_t, n_p, n_j, 3)), ("activity", act, (n_t, n_p))):
        if a.shape != shape:
            return [f"{where}: {name} has shape {list(a.shape)}, expected {list(shape)}, {specs[name][2]} "
                    f"(T = len(t), P = len(person_id), J = {n_j} joint_names)"], {}
    if not np.isfinite(t).all() or (np.diff(t) <= 0).any():
        k = int(np.argmax(~np.isfinite(t))) if not np.isfinite(t).all() else int(np.argmax(np.diff(t) <= 0)) + 1
        return [f"{where}: t[{k}] is {t[k]!r}, expected finite times that increase"], {}
    if np.unique(pid).size != pid.size:
        return [f"{where}: person_id is {pid.tolist()}, expected distinct ids"], {}
    meta_ids = [p["id"] for p in meta["people"]]
    if sorted(meta_ids) != sorted(pid.tolist()):
        return [f"{where}: person_id is {pid.tolist()}, expected the ids of meta.json people {meta_ids}"], {}
    n_act = len(meta["activities"])
    outside = (act < -1) | (act >= n_act)
    if outside.any():
        k = tuple(int(i) for i in np.argwhere(outside)[0])
        return [f"{where}: activity[{k[0]}, {k[1]}] is {act[k]}, expected -1 (absent) or 0..{n_act - 1} "
                "(an index into meta.json activities)"], {}
    absent = act == -1
    nan = np.isnan(joints).all(axis=(2, 3))
    finite = np.isfinite(joints).all(axis=(2, 3))
    wrong = (absent & ~nan) | (~absent & ~finite)
    if wrong.any():
        k = tuple(int(i) for i in np.argwhere(wrong)[0])
        state = (
            "-1 (absent) but joints are not all NaN" if absent[k] else f"{act[k]} (present) but joints are not finite"
        )
        return [f"{where}: at t[{k[0]}], person {int(pid[k[1]])}: activity is {state}, expected joints NaN exactly "
                "where activity is -1"], {}
    return [], out


def _read_ground_truth(folder: Path, problems: list[str]) -> GroundTruth | None:
    meta_path, npz_path = folder / "meta.json", folder / "people.npz"
    meta = _read_json(meta_path, "the ground-truth description (data_schema/session/README.md)", problems)
    if meta is None or _check_json(meta, "ground_truth_meta", str(meta_path), problems):
        return None
    if not npz_path.is_file():
        problems.append(f"{npz_path}: file not found, expected the ground-truth arrays t, person_id, joints, activity")
        return None
    try:
        with np.load(npz_path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        problems.append(f"{npz_path}: cannot be read as .npz ({exc}), expected numpy arrays saved with numpy.savez")
        return None
    found, cast = _gt_arrays_problems(arrays, meta, str(npz_path))
    if found:
        problems.extend(found)
        return None
    by_id = {p["id"]: p for p in meta["people"]}
    people = tuple(by_id[int(i)] for i in cast["person_id"])
    for a in cast.values():
        a.setflags(write=False)
    return GroundTruth(
        t=cast["t"],
        person_id=cast["person_id"],
        joints=cast["joints"],
        activity=cast["activity"],
        joint_names=tuple(meta["joint_names"]),
        activities=tuple(meta["activities"]),
        people=people,
        rate_hz=float(meta["rate_hz"]),
    )


def load_ground_truth(session_or_path: Session | PathLike) -> GroundTruth:
    """The true people of a (simulated) session, for EVALUATION ONLY (``radteach.eval``).

    The teacher, the labeler, the datasets and the students must never call this: they see a
    simulated session exactly as a real recording, through `load_session`. Accepts a loaded
    `Session` or a session folder; raises `DataFormatError` when the session has no ground truth
    (``ground_truth`` null or absent) or its files are malformed.
    """
    problems: list[str] = []
    if isinstance(session_or_path, Session):
        base, meta = session_or_path.path, session_or_path.meta
    else:
        base = _session_dir(session_or_path)
        where = str(base / "session.json")
        meta = _read_json(base / "session.json", "the session description (data_schema/session/README.md)", problems)
        if meta is not None:
            _check_json(meta, "session", where, problems)
        if problems:
            raise DataFormatError(problems[0])
    rel = meta.get("ground_truth")
    if rel is None:
        raise DataFormatError(
            f"{base / 'session.json'}: ground_truth is null or absent, expected a folder (only sessions written by "
            "the simulator carry ground truth)"
        )
    folder = base / rel
    if not folder.is_dir():
        raise DataFormatError(f"{base / 'session.json'}: ground_truth: {folder} not found, expected a folder "
                              "holding people.npz and meta.json")
    gt = _read_ground_truth(folder, problems)
    if gt is None:
        raise DataFormatError(problems[0])
    return gt


# ====================================================================== writers


def _create(path: Path, data: str | bytes) -> Path:
    """Create ``path`` (and its folders) with ``data``; refuse if it exists."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if isinstance(data, bytes):
            with open(path, "xb") as f:
                f.write(data)
        else:
            with open(path, "x", encoding="utf-8", newline="\n") as f:
                f.write(data)
    except FileExistsError:
        raise SessionFileExistsError(
            f"{path}: already exists, expected a new file (radteach never overwrites a file; write to a new folder)"
        ) from None
    return path


def _refuse_existing(*paths: Path) -> None:
    for p in paths:
        if p.exists():
            raise SessionFileExistsError(
                f"{p}: already exists, expected a new file (radteach never overwrites a file; write to a new folder)"
            )


def _json_text(obj: Any) -> str:
    return json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def write_session_json(dir: PathLike, meta: Mapping[str, Any]) -> Path:
    """Write ``dir/session.json`` after checking ``meta`` against the schema; returns the file's path.

    Only the JSON is checked here (the referenced files may be written afterwards; run
    `validate_session` at the end). Raises `DataFormatError` naming the field of the first problem,
    `SessionFileExistsError` if the file exists.
    """
    path = Path(dir) / "session.json"
    obj = _jsonable(meta)
    problems: list[str] = []
    bad = _check_json(obj, "session", f"{path} (to be written)", problems)
    if _clean(bad, ("created",)):
        _check_created(obj, f"{path} (to be written)", problems)
    if problems:
        raise DataFormatError(problems[0])
    _refuse_existing(path)
    return _create(path, _json_text(obj))


def write_calibration(dir: PathLike, calib: CameraCalibration | Mapping[str, Any]) -> Path:
    """Write ``dir/calibration.json`` from a `CameraCalibration` or its dict; returns the file's path.

    Checked like on reading (schema, K's form, R a rotation); raises `DataFormatError` or
    `SessionFileExistsError`.
    """
    path = Path(dir) / "calibration.json"
    obj = _jsonable(calib.to_dict() if isinstance(calib, CameraCalibration) else calib)
    problems: list[str] = []
    where = f"{path} (to be written)"
    bad = _check_json(obj, "calibration", where, problems)
    _check_calibration(obj, where, problems, bad)
    if problems:
        raise DataFormatError(problems[0])
    _refuse_existing(path)
    return _create(path, _json_text(obj))


def write_timestamps(path: PathLike, t: Any) -> Path:
    """Write a ``frame,t`` timestamp CSV (one row per frame, times in seconds, full float64 precision).

    ``t`` must be 1-D, finite and strictly increasing (`DataFormatError` otherwise); refuses to
    overwrite (`SessionFileExistsError`). Folders are created as needed.
    """
    path = Path(path)
    a = np.asarray(t, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise DataFormatError(
            f"write_timestamps {path}: t has shape {list(a.shape)}, expected [frames] with frames ≥ 1"
        )
    if not np.isfinite(a).all():
        k = int(np.argmax(~np.isfinite(a)))
        raise DataFormatError(f"write_timestamps {path}: t[{k}] is {float(a[k])}, expected finite times in seconds")
    if (np.diff(a) <= 0).any():
        k = int(np.argmax(np.diff(a) <= 0)) + 1
        raise DataFormatError(
            f"write_timestamps {path}: t[{k}] is {float(a[k])!r}, expected > t[{k - 1}] = {float(a[k - 1])!r}"
        )
    _refuse_existing(path)
    buf = io.StringIO()
    buf.write(TIMESTAMP_HEADER + "\n")
    for i, v in enumerate(a.tolist()):
        buf.write(f"{i},{v!r}\n")
    return _create(path, buf.getvalue())


def write_ground_truth(dir: PathLike, gt: GroundTruth, *, folder: str = "ground_truth") -> Path:
    """Write ``dir/<folder>/people.npz`` and ``meta.json`` (the simulator's truth); returns the folder.

    ``dir`` is the session folder; set ``session.json`` ``ground_truth`` to ``folder``. The arrays
    are checked as on reading (dtypes, shapes, NaN exactly where activity is −1); raises
    `DataFormatError`, or `SessionFileExistsError` if either file exists (then nothing is written).
    """
    out = Path(dir) / folder
    meta = _jsonable(gt.meta())
    problems: list[str] = []
    where = str(out / "meta.json") + " (to be written)"
    if _check_json(meta, "ground_truth_meta", where, problems):
        raise DataFormatError(problems[0])
    arrays = {"t": gt.t, "person_id": gt.person_id, "joints": gt.joints, "activity": gt.activity}
    found, cast = _gt_arrays_problems(arrays, meta, str(out / "people.npz") + " (to be written)")
    if found:
        raise DataFormatError(found[0])
    _refuse_existing(out / "people.npz", out / "meta.json")
    buf = io.BytesIO()
    np.savez_compressed(buf, **cast)
    _create(out / "people.npz", buf.getvalue())
    _create(out / "meta.json", _json_text(meta))
    return out
