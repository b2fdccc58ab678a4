"""Joining broken-off camera tracks: same look and a plausible motion join, anything else stays apart."""

import numpy as np
import pytest

from radteach.camera.stitch import StitchSettings, box_appearance, hellinger, stitch_tracks
from radteach.errors import ConfigError

BOX = np.array([100.0, 40.0, 140.0, 200.0])


def _person_image(shirt_bgr: tuple[int, int, int], trousers_bgr: tuple[int, int, int]) -> np.ndarray:
    img = np.full((240, 320, 3), 200, np.uint8)
    img[40:120, 100:140] = shirt_bgr
    img[120:200, 100:140] = trousers_bgr
    return img


RED_BLUE = box_appearance(_person_image((0, 0, 220), (200, 40, 0)), BOX)
GREEN_GREY = box_appearance(_person_image((0, 200, 0), (90, 90, 90)), BOX)


def _walk(t0: float, t1: float, x0: float, vx: float, look: np.ndarray, track_id: int) -> tuple:
    t = np.arange(t0, t1, 1 / 15)
    ground = np.stack([x0 + vx * (t - t0), np.full_like(t, 4.0)], axis=1)
    return t, np.full(len(t), track_id), ground, np.repeat(look[None], len(t), axis=0)


def _stitch(*parts: tuple, settings: StitchSettings | None = None) -> np.ndarray:
    t, ids, ground, look = (np.concatenate(x) for x in zip(*parts, strict=True))
    return stitch_tracks(t, ids, ground, look, settings or StitchSettings())


def test_appearance_histograms_separate_clothing() -> None:
    assert hellinger(RED_BLUE, RED_BLUE) == pytest.approx(0.0, abs=1e-6)
    assert hellinger(RED_BLUE, GREEN_GREY) > 0.9
    assert RED_BLUE[:32].sum() == pytest.approx(1.0) and RED_BLUE[32:].sum() == pytest.approx(1.0)


def test_a_person_lost_for_a_second_keeps_one_id() -> None:
    # walks at 1 m/s along x; missed from t = 3 s to t = 4 s, then found again under id 7
    ids = _stitch(_walk(0.0, 3.0, -2.0, 1.0, RED_BLUE, 3), _walk(4.0, 6.0, 2.0, 1.0, RED_BLUE, 7))
    assert set(ids) == {3}


def test_someone_else_appearing_there_is_not_joined() -> None:
    ids = _stitch(_walk(0.0, 3.0, -2.0, 1.0, RED_BLUE, 3), _walk(4.0, 6.0, 2.0, 1.0, GREEN_GREY, 7))
    assert set(ids) == {3, 7}


@pytest.mark.parametrize(
    ("t_back", "x_back"),
    [(6.0, 5.0), (4.0, -1.0)],  # back after 3 s (gap > 2 s); back 2 m behind where the walk leads
)
def test_too_late_or_too_far_is_not_joined(t_back: float, x_back: float) -> None:
    ids = _stitch(_walk(0.0, 3.0, -2.0, 1.0, RED_BLUE, 3), _walk(t_back, t_back + 2, x_back, 1.0, RED_BLUE, 7))
    assert set(ids) == {3, 7}


def test_chains_take_the_first_id_and_overlapping_tracks_stay_apart() -> None:
    a = _walk(0.0, 2.0, -2.0, 1.0, RED_BLUE, 5)
    b = _walk(2.5, 4.0, 0.5, 1.0, RED_BLUE, 9)
    c = _walk(4.5, 6.0, 2.5, 1.0, RED_BLUE, 12)
    other = _walk(1.0, 5.0, 0.0, 0.0, RED_BLUE, 2)  # overlaps all three in time: never a continuation
    ids = _stitch(a, b, c, other)
    assert list(np.unique(ids)) == [2, 5]
    assert (ids[-len(other[0]) :] == 2).all()


def test_bad_settings_name_the_field() -> None:
    with pytest.raises(ConfigError, match="teacher.stitch.max_gap_s"):
        StitchSettings(max_gap_s=0)
    with pytest.raises(ConfigError, match="max_appearance_distance"):
        StitchSettings(max_appearance_distance=1.5)
