"""The simulated webcam's automatic exposure: daylight is not saturated, dark rooms raise the gain."""

import numpy as np
import pytest

from radteach.sim.camera import SensorSettings, expose
from radteach.sim.session_writer import auto_exposure


def _mid_grey_dn(sensor: SensorSettings, lux: float) -> float:
    """DESIGN.md's photon budget for a ρ = 0.3 surface, by hand: gain · η · photons."""
    photons = 11260 * lux * sensor.exposure_s * sensor.pixel_size_um**2 * 0.3 * sensor.cfa_transmission
    photons /= 4 * sensor.f_number**2
    return sensor.dn_per_electron * sensor.quantum_efficiency * photons


@pytest.mark.parametrize("lux", [400.0, 2000.0, 20000.0])
def test_normal_and_bright_light_put_mid_grey_at_half_scale(lux: float) -> None:
    sensor = auto_exposure(SensorSettings(), lux)
    assert sensor.gain == pytest.approx(255 / sensor.full_well_e, rel=1e-2)  # no analog gain in good light
    assert _mid_grey_dn(sensor, lux) == pytest.approx(128.0, rel=1e-2)
    frame = expose(np.full((64, 64, 3), 0.3, np.float32), lux, sensor, np.random.default_rng(0))
    assert abs(frame.mean() - 128.0) < 3.0
    assert (frame == 255).mean() < 0.01


def test_daylight_gets_a_shorter_exposure_than_an_office() -> None:
    office, day = auto_exposure(SensorSettings(), 400.0), auto_exposure(SensorSettings(), 2000.0)
    assert day.exposure_s == pytest.approx(office.exposure_s * 400 / 2000, rel=2e-2)


def test_dark_room_uses_the_longest_exposure_and_at_most_16x_gain() -> None:
    dim, dark = auto_exposure(SensorSettings(), 50.0), auto_exposure(SensorSettings(), 0.5)
    unity = 255 / SensorSettings().full_well_e
    assert dim.exposure_s == dark.exposure_s == pytest.approx(0.033)
    assert _mid_grey_dn(dim, 50.0) == pytest.approx(128.0, rel=1e-2)  # gain 8x still reaches the target
    assert dark.gain == pytest.approx(16 * unity)
    assert _mid_grey_dn(dark, 0.5) < 20.0  # too dark even at full gain
