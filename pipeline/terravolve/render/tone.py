"""The tone curve: POV-Ray's high-dynamic-range output becomes an 8-bit sRGB picture.

POV-Ray renders to Radiance HDR (linear light, unclipped); this maps it to the
picture. Below the knee, light is kept as it is (the scene's colours are what the
genes say); above it, a shoulder rolls brighter light off towards white, which it
only reaches at infinity: a bright cloud or the sun's glow keeps its shape instead
of clipping to a white blotch. The curve has slope 1 at the knee (no visible kink):

    t(x) = x                                   for x <= k
    t(x) = k + (x - k) / (1 + (x - k)/(1 - k))   for x > k

Applied per channel, so very bright light also desaturates, as film does. Then the
sRGB transfer function and rounding to 8 bits, dithered: before rounding, each channel
of each pixel is moved by up to half a level (uniform in -0.5..0.5), so a sky's or a
shadow's slow gradient does not break into contour bands of one level each (it did at
1280 x 960). The dither is a hash of the pixel's row, column and channel, not a random
draw: the same light gives the same bytes, and a picture rendered in bands and joined
is dithered as the whole. Black stays 0 and white 255 (their half-level margins hold it).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: Where the shoulder starts (linear light). Linear 0.6 is sRGB 203 of 255.
KNEE = 0.6


def tone_curve(linear: npt.NDArray[np.float32], knee: float = KNEE) -> npt.NDArray[np.float32]:
    """The shoulder above ``knee``; identity below. Negative values become 0."""
    x = np.maximum(linear, 0.0, dtype=np.float32)
    over = np.maximum(x - knee, 0.0)
    return np.where(x <= knee, x, knee + over / (1.0 + over / (1.0 - knee))).astype(np.float32)


def srgb8(linear: npt.NDArray[np.float32]) -> npt.NDArray[np.uint8]:
    """Linear light in 0..1 to 8-bit sRGB (IEC 61966-2-1), rounded halves up."""
    x = np.clip(linear, 0.0, 1.0).astype(np.float64)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.floor(encoded * 255.0 + 0.5).astype(np.uint8)


def dither(shape: tuple[int, ...]) -> npt.NDArray[np.float64]:
    """An offset in -0.5..0.5 for each element of an (H, W, C) picture: a hash of its position.

    A 32-bit integer hash (multiply, xor-shift) of row, column and channel: white noise
    with no pattern the eye can find, the same at every call.
    """
    rows, columns, channels = (np.arange(n, dtype=np.uint32) for n in shape)
    with np.errstate(over="ignore"):
        h = (rows[:, None, None] * np.uint32(0x8DA6B343) ^ columns[None, :, None] * np.uint32(0xD8163841)
             ^ channels[None, None, :] * np.uint32(0xCB1AB31F))
        for _ in range(2):
            h ^= h >> np.uint32(16)
            h *= np.uint32(0x7FEB352D)
            h ^= h >> np.uint32(15)
            h *= np.uint32(0x846CA68B)
        h ^= h >> np.uint32(16)
    offsets: npt.NDArray[np.float64] = (h.astype(np.float64) + 0.5) / 2.0**32 - 0.5
    return offsets


def srgb8_dithered(linear: npt.NDArray[np.float32]) -> npt.NDArray[np.uint8]:
    """Linear light (H, W, C) in 0..1 to 8-bit sRGB, rounded with ``dither`` (see the module)."""
    x = np.clip(linear, 0.0, 1.0).astype(np.float64)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    levels = np.floor(encoded * 255.0 + 0.5 + dither(x.shape))
    return np.clip(levels, 0, 255).astype(np.uint8)


def tone_map(linear: npt.NDArray[np.float32], knee: float = KNEE) -> npt.NDArray[np.uint8]:
    """POV-Ray's linear RGB (H, W, 3) to the 8-bit sRGB picture, dithered."""
    return srgb8_dithered(tone_curve(linear, knee))
