"""`RadarPipeline`: one frame's ADC cube → range-Doppler map → CFAR → angles → points → clusters.

Stages (each a plain function in its module): range FFT (`fft`), static clutter removal, Doppler FFT
per virtual channel, non-coherent integration, 2D CFAR (`cfar`), TDM-MIMO phase correction and
angle estimation (`angle`), point cloud (`pointcloud`) and DBSCAN (`cluster`). Tracking is separate
(`track.Tracker`), because it carries state from frame to frame.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from radteach.errors import ConfigError, DataFormatError
from radteach.io.ti_cfg import RadarConfig
from radteach.radar import fft
from radteach.radar.angle import AngleEstimator, AngleSettings
from radteach.radar.arrays import BOARDS, effective_tx_masks, virtual_array
from radteach.radar.cfar import CfarSettings, cfar_2d
from radteach.radar.cluster import CLUSTER_DTYPE, ClusterSettings, cluster_points
from radteach.radar.microdoppler import MicroDopplerSettings
from radteach.radar.pointcloud import make_points
from radteach.radar.track import TrackerSettings


@dataclass
class RadarSettings:
    """DSP settings of the radar front end (Hydra group ``radar``).

    board: antenna table used when the cfg has no antGeometry lines (iwr6843isk, iwr6843aop, iwr6843ods).
    range_window / doppler_window: FFT windows. clutter_removal: subtract the mean over loops (removes
    everything at zero Doppler, a person standing still too). clutter_map_s: with clutter_removal false,
    subtract instead a running map of the static returns, an exponential average of each frame's mean over
    loops with this time constant (s): walls and furniture, fixed for good, vanish, while a person who
    stops stays visible for about this long (None: no map).
    min_range_m / max_range_m: detections outside are dropped (the first bins hold DC leakage);
    max_range_m = None keeps everything up to the cfg's maximum range.
    """

    board: str = "iwr6843isk"
    range_window: str = "hann"
    doppler_window: str = "hann"
    clutter_removal: bool = True
    clutter_map_s: float | None = None
    min_range_m: float = 0.3
    max_range_m: float | None = None
    cfar: CfarSettings = field(default_factory=CfarSettings)
    angle: AngleSettings = field(default_factory=AngleSettings)
    cluster: ClusterSettings = field(default_factory=ClusterSettings)
    tracker: TrackerSettings = field(default_factory=TrackerSettings)
    microdoppler: MicroDopplerSettings = field(default_factory=MicroDopplerSettings)

    def __post_init__(self) -> None:
        if self.board.lower() not in BOARDS:
            raise ConfigError(f"radar.board is '{self.board}', expected one of {', '.join(BOARDS)}")
        for name in ("range_window", "doppler_window"):
            if getattr(self, name) not in fft.WINDOWS:
                raise ConfigError(
                    f"radar.{name} is '{getattr(self, name)}', expected one of {', '.join(fft.WINDOWS)}"
                )
        if self.clutter_map_s is not None:
            if self.clutter_map_s <= 0:
                raise ConfigError(
                    f"radar.clutter_map_s is {self.clutter_map_s}, expected a time constant > 0 (s) or null"
                )
            if self.clutter_removal:
                raise ConfigError(
                    "radar.clutter_map_s is set with radar.clutter_removal true, expected clutter_removal false "
                    "(the map replaces the mean over loops)"
                )
        if self.min_range_m < 0:
            raise ConfigError(f"radar.min_range_m is {self.min_range_m}, expected >= 0")
        if self.max_range_m is not None and self.max_range_m <= self.min_range_m:
            raise ConfigError(
                f"radar.max_range_m is {self.max_range_m}, expected > min_range_m ({self.min_range_m})"
            )


@dataclass
class FrameResult:
    """One processed frame.

    points: ``POINT_DTYPE`` structured array (radar frame). clusters: ``CLUSTER_DTYPE`` array.
    labels: DBSCAN label per point (−1 = noise). rd_map: ``float32 [doppler, range]`` dB
    (fftshifted Doppler) when asked for. range_cube: ``complex64 [loops, tx, rx, range]`` after
    clutter removal when asked for (micro-Doppler needs it).
    """

    points: np.ndarray
    clusters: np.ndarray
    labels: np.ndarray
    rd_map: np.ndarray | None = None
    range_cube: np.ndarray | None = None


def bpm_decode(cube: np.ndarray) -> np.ndarray:
    """Decode a BPM-MIMO pair of chirps (A = TXa + TXb, B = TXa − TXb) into TXa, TXb along axis 1."""
    a, b = cube[:, 0], cube[:, 1]
    return np.stack([(a + b) * 0.5, (a - b) * 0.5], axis=1)


class StaticMap:
    """Running map of the static returns (``RadarSettings.clutter_map_s``) over the frames of one capture.

    Each frame's mean over loops (its zero-Doppler part) updates an exponential average with time constant
    ``tau_s``, bias-corrected as in Adam so that the first frames are not pulled towards zero. `subtract`
    removes the map built from the frames before this one (the first frame: its own mean, as clutter
    removal does), then adds this frame.
    """

    def __init__(self, tau_s: float, frame_period_s: float):
        self.tau_s = float(tau_s)
        self.frame_period_s = float(frame_period_s)
        self.total: np.ndarray | float = 0.0
        self.weight = 0.0
        self.last_t: float | None = None

    def subtract(self, spec: np.ndarray, t: float) -> np.ndarray:
        """Range spectra ``[L, M, K, R]`` (changed in place) minus the map; updates the map with this frame."""
        mean = spec.mean(axis=0)
        dt = t - self.last_t if self.last_t is not None and t > self.last_t else self.frame_period_s
        self.last_t = t
        keep = float(np.exp(-dt / self.tau_s))
        spec -= self.total / self.weight if self.weight else mean
        self.total = keep * self.total + (1 - keep) * mean
        self.weight = keep * self.weight + (1 - keep)
        return spec


class RadarPipeline:
    """Processes single frames of one chirp configuration; build once, call `process` per frame.

    With ``clutter_map_s`` it keeps a `StaticMap` across calls: give one capture's frames in order, and
    build a new pipeline for the next capture.
    """

    def __init__(self, cfg: RadarConfig, settings: RadarSettings | None = None, workers: int = 1):
        if not cfg.adc_complex:
            raise ConfigError(f"{cfg.path}: adcbufCfg adcOutputFmt is real (1), expected complex (0)")
        self.cfg = cfg
        self.settings = settings or RadarSettings()
        self.workers = workers
        self.array = virtual_array(cfg, self.settings.board)
        self.bpm = effective_tx_masks(cfg) != cfg.tx_masks
        self.num_slots = cfg.chirps_per_loop
        self.num_virtual = self.array.num_virtual
        self.range_fft_size = cfg.range_fft_size
        self.range_m = np.arange(self.range_fft_size) * cfg.range_bin_m
        self.doppler_bins = fft.signed_doppler_bins(cfg.num_loops)
        self.velocity_mps = self.doppler_bins * cfg.velocity_resolution_mps
        self.tdm = fft.tdm_phase_correction(cfg.num_loops, self.num_slots)  # [D, M]
        max_range = self.settings.max_range_m or cfg.max_range_m
        self.range_ok = (self.range_m >= self.settings.min_range_m) & (self.range_m <= max_range)
        # The map integrates |X|² over all virtual channels: CFAR thresholds must know it.
        self.cfar_settings = dataclasses.replace(self.settings.cfar, num_integrated=self.num_virtual)
        self.angle = AngleEstimator(self.array, self.settings.angle)
        tau = self.settings.clutter_map_s
        self.static_map = StaticMap(tau, cfg.frame_period_s) if tau is not None else None

    # ------------------------------------------------------------------ stages
    def range_stage(self, cube: np.ndarray, t: float = 0.0) -> np.ndarray:
        """ADC cube ``[L, M, K, N]`` at time ``t`` (s) → range spectra ``[L, M, K, R]`` (clutter removed if set)."""
        if cube.shape != self.cfg.cube_shape:
            raise DataFormatError(
                f"frame cube has shape {cube.shape}, expected {self.cfg.cube_shape} (loops, tx, rx, samples)"
            )
        if self.bpm:
            cube = bpm_decode(cube)
        spec = fft.range_fft(cube, self.range_fft_size, self.settings.range_window, self.workers)
        if self.settings.clutter_removal:
            spec = fft.remove_static_clutter(spec, axis=0, inplace=True)
        elif self.static_map is not None:
            spec = self.static_map.subtract(spec, t)
        return spec

    def doppler_stage(self, range_cube: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Range spectra → (Doppler cube ``[D, M, K, R]``, power map ``[D, R]`` linear)."""
        rd = fft.doppler_fft(range_cube, self.settings.doppler_window, axis=0, workers=self.workers)
        return rd, fft.noncoherent_power(rd)

    def detect_stage(self, power: np.ndarray):
        """CFAR on the power map, keeping detections within the configured range limits."""
        result = cfar_2d(power, self.cfar_settings)
        keep = self.range_ok[result.detections[:, 1]]
        return result.detections[keep], result.snr_db[keep]

    def angle_stage(self, rd: np.ndarray, range_cube: np.ndarray, detections: np.ndarray):
        """Direction cosines (u_x, u_z) of each detection from its TDM-corrected channel vector."""
        d_idx, r_idx = detections[:, 0], detections[:, 1]
        x = rd[d_idx, :, :, r_idx] * self.tdm[d_idx, :, None]  # [K, M, rx]
        x = x.reshape(len(d_idx), self.num_virtual)
        snapshots = None
        if self.settings.angle.method == "capon":
            # Snapshots: the range bin over all loops, with the detection's TDM correction.
            snap = range_cube[:, :, :, r_idx].transpose(3, 1, 2, 0)  # [K, M, rx, L]
            snap = snap * self.tdm[d_idx, :, None, None]
            snapshots = snap.reshape(len(d_idx), self.num_virtual, self.cfg.num_loops)
        return self.angle.estimate(x, snapshots)

    # ------------------------------------------------------------------ whole frame
    def process(
        self,
        cube: np.ndarray,
        frame_index: int = 0,
        t: float = 0.0,
        return_rd: bool = False,
        return_range_cube: bool = False,
    ) -> FrameResult:
        """Run the chain on one frame cube ``complex64 [loops, tx, rx, samples]``."""
        range_cube = self.range_stage(cube, t)
        rd, power = self.doppler_stage(range_cube)
        detections, snr_db = self.detect_stage(power)
        ux, uz = self.angle_stage(rd, range_cube, detections)
        points = make_points(
            self.range_m[detections[:, 1]],
            self.velocity_mps[detections[:, 0]],
            ux,
            uz,
            snr_db,
            frame_index,
            t,
        )
        if len(points):
            clusters, labels = cluster_points(points, self.settings.cluster)
        else:
            clusters, labels = np.zeros(0, dtype=CLUSTER_DTYPE), np.zeros(0, dtype=np.int64)
        return FrameResult(
            points=points,
            clusters=clusters,
            labels=labels,
            rd_map=fft.to_db(power) if return_rd else None,
            range_cube=range_cube if return_range_cube else None,
        )
