"""Typed settings of the simulator (Hydra groups ``sim`` and ``env``); see conf/sim and conf/env.

Every number the simulator uses is here, so that an environment is nothing but its values: no code
anywhere looks at an environment's name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from radteach.errors import ConfigError
from radteach.sim.scatterers import ClutterSettings, LinkBudget
from radteach.sim.skeleton import ACTIVITIES


def _range(name: str, value: Any, low: float = 0.0) -> tuple[float, float]:
    """A [min, max] pair with low <= min <= max."""
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} is {value!r}, expected [min, max]") from None
    if not low <= a <= b:
        raise ConfigError(f"{name} is [{a}, {b}], expected {low} <= min <= max")
    return a, b


@dataclass
class RadarSimSettings:
    cfg: str | None = None
    model: str = "IWR6843ISK"
    board: str = "iwr6843isk"
    position_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    roll_deg: float = 0.0
    link: LinkBudget = field(default_factory=LinkBudget)
    clutter: ClutterSettings = field(default_factory=ClutterSettings)
    ghost: bool = False
    capture: bool = True  # False: no DCA1000 capture is written (a camera-only session, for teacher training)


@dataclass
class CameraSimSettings:
    fps: float = 15.0
    clock_offset_s: float = 0.12
    offset_error_s: float = 0.0
    jitter_s: float = 0.004
    width: int = 320
    height: int = 240
    hfov_deg: float = 70.0
    dist: list[float] = field(default_factory=lambda: [-0.05, 0.01, 0.0, 0.0, 0.0])
    offset_m: list[float] = field(default_factory=lambda: [0.06, 0.0, 0.05])
    yaw_deg: float = 1.5
    pitch_deg: float = -1.0
    roll_deg: float = 0.5
    format: str = "video"
    jpeg_quality: int = 95

    def __post_init__(self) -> None:
        if not 1.0 <= self.fps <= 240.0:
            raise ConfigError(f"sim.camera.fps is {self.fps}, expected 1 to 240")
        if self.jitter_s < 0:
            raise ConfigError(f"sim.camera.jitter_s is {self.jitter_s}, expected >= 0")
        if self.format not in ("video", "png"):
            raise ConfigError(f"sim.camera.format is '{self.format}', expected video or png")
        if len(self.dist) != 5:
            raise ConfigError(f"sim.camera.dist has {len(self.dist)} values, expected 5 (k1 k2 p1 p2 k3)")
        if self.width < 16 or self.height < 16:
            raise ConfigError(f"sim.camera.width/height are {self.width}x{self.height}, expected >= 16")


@dataclass
class SimSettings:
    seed: int = 0
    duration_s: float = 20.0
    num_people: Any = field(default_factory=lambda: [1, 3])
    height_m: list[float] = field(default_factory=lambda: [1.5, 1.95])
    activity_mix: dict[str, float] = field(
        default_factory=lambda: {"walking": 0.4, "running": 0.2, "falling": 0.15, "unknown": 0.25}
    )
    walking_speed_mps: list[float] = field(default_factory=lambda: [0.7, 1.7])
    running_speed_mps: list[float] = field(default_factory=lambda: [2.5, 4.5])
    walking_s: list[float] = field(default_factory=lambda: [2.0, 6.0])
    running_s: list[float] = field(default_factory=lambda: [1.5, 4.0])
    unknown_s: list[float] = field(default_factory=lambda: [2.0, 5.0])
    fall_s: list[float] = field(default_factory=lambda: [0.8, 1.5])
    lying_s: list[float] = field(default_factory=lambda: [1.0, 3.0])
    gt_rate_hz: float = 50.0
    radar: RadarSimSettings = field(default_factory=RadarSimSettings)
    camera: CameraSimSettings = field(default_factory=CameraSimSettings)

    def __post_init__(self) -> None:
        if self.duration_s <= 0:
            raise ConfigError(f"sim.duration_s is {self.duration_s}, expected > 0")
        people = self.num_people
        if isinstance(people, bool) or not (isinstance(people, int) or (
                hasattr(people, "__len__") and len(people) == 2)):
            raise ConfigError(f"sim.num_people is {people!r}, expected an int or [min, max]")
        lo, hi = (people, people) if isinstance(people, int) else (int(people[0]), int(people[1]))
        if not 0 <= lo <= hi:
            raise ConfigError(f"sim.num_people is {people!r}, expected 0 <= min <= max")
        self.num_people = [lo, hi]
        for name in ("height_m", "walking_speed_mps", "running_speed_mps", "walking_s", "running_s", "unknown_s",
                     "fall_s", "lying_s"):
            setattr(self, name, list(_range(f"sim.{name}", getattr(self, name))))
        unknown = set(self.activity_mix) - set(ACTIVITIES)
        if unknown:
            raise ConfigError(f"sim.activity_mix has {sorted(unknown)}, expected keys among {list(ACTIVITIES)}")
        if any(v < 0 for v in self.activity_mix.values()) or sum(self.activity_mix.values()) <= 0:
            raise ConfigError(f"sim.activity_mix is {dict(self.activity_mix)}, expected weights >= 0, not all 0")
        if self.gt_rate_hz <= 0:
            raise ConfigError(f"sim.gt_rate_hz is {self.gt_rate_hz}, expected > 0")


@dataclass
class RoomSettings:
    outdoor: bool = False
    width_m: float = 6.0
    depth_m: float = 8.0
    height_m: float = 3.0
    wall_reflection: float = 0.25
    back_wall_reflection: float = 0.39
    floor: str = "tiles"
    floor_reflectance: float = 0.45
    wall_reflectance: float = 0.7
    furniture: list[list[float]] = field(default_factory=list)  # [x, y, width, depth, height, reflection]
    pillars: list[list[float]] = field(default_factory=list)  # [x, y, radius, height, reflection]

    def __post_init__(self) -> None:
        for name, rows, n in (("furniture", self.furniture, 6), ("pillars", self.pillars, 5)):
            for i, row in enumerate(rows):
                if len(row) != n:
                    raise ConfigError(f"env.room.{name}[{i}] has {len(row)} values, expected {n}")


@dataclass
class EnvSettings:
    name: str = "indoor_normal"
    tags: list[str] = field(default_factory=list)
    description: str = ""
    lux: float = 400.0
    region_x_m: list[float] = field(default_factory=lambda: [-2.2, 2.2])
    region_y_m: list[float] = field(default_factory=lambda: [1.5, 6.0])
    room: RoomSettings = field(default_factory=RoomSettings)

    def __post_init__(self) -> None:
        if self.lux < 0:
            raise ConfigError(f"env.lux is {self.lux}, expected >= 0")
        self.region_x_m = list(_range("env.region_x_m", self.region_x_m, low=-1e9))
        self.region_y_m = list(_range("env.region_y_m", self.region_y_m, low=0.0))
