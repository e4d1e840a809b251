"""The tone curve: linear HDR light to 8-bit sRGB without clipping highlights."""

from __future__ import annotations

import numpy as np

from terravolve.render.tone import KNEE, dither, srgb8, tone_curve, tone_map


def test_below_the_knee_light_is_kept_and_above_it_rolls_off_below_white() -> None:
    x = np.array([0.0, 0.1, KNEE, 1.0, 2.0, 10.0, 1e6], dtype=np.float32)
    y = tone_curve(x)
    assert np.allclose(y[:3], x[:3])
    assert np.all(np.diff(y) > 0) and np.all(y < 1.0)
    # slope 1 at the knee: no visible kink
    eps = np.float32(1e-3)
    assert abs(float(tone_curve(np.array([KNEE + eps]))[0] - KNEE) / eps - 1) < 0.01


def test_srgb_encoding_matches_the_standard() -> None:
    assert srgb8(np.array([0.0, 1.0, 0.5, 0.0031308], dtype=np.float32)).tolist() == [0, 255, 188, 10]


def test_a_bright_sky_is_not_clipped_to_white() -> None:
    sky = np.full((4, 4, 3), 1.6, dtype=np.float32)  # light well above 1
    picture = tone_map(sky)
    assert picture.dtype == np.uint8 and int(picture.max()) < 250
    assert np.all(tone_map(np.full((1, 1, 3), -0.5, dtype=np.float32)) == 0)


def test_the_dither_breaks_bands_by_half_a_level_and_is_the_same_every_time() -> None:
    # a slow gradient over 512 columns spans 4 levels: undithered, 4 flat bands
    ramp = np.linspace(0.2, 0.2 + 4 / 255, 512, dtype=np.float32)
    linear = np.broadcast_to(ramp[None, :, None], (64, 512, 3)).copy()
    picture = tone_map(linear)
    assert np.array_equal(picture, tone_map(linear))
    plain = srgb8(tone_curve(linear))
    assert np.all(np.abs(picture.astype(int) - plain.astype(int)) <= 1)
    # each column's mean follows the ramp (the bands' steps are gone), far closer than a level
    encoded = 1.055 * np.power(tone_curve(ramp).astype(np.float64), 1 / 2.4) - 0.055
    assert np.abs(picture[:, :, 1].mean(axis=0) - 255 * encoded).max() < 0.25
    offsets = dither((64, 512, 3))
    assert offsets.min() >= -0.5 and offsets.max() < 0.5 and abs(offsets.mean()) < 0.01
    # black and white stay exact
    assert np.all(tone_map(np.zeros((8, 8, 3), dtype=np.float32)) == 0)
    assert np.all(srgb8(np.ones(3, dtype=np.float32)) == 255)
