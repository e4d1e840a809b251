"""Synthetic test images with known measures, shared by the measure tests."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

WIDTH, HEIGHT = 1024, 768


def uniform(value: int = 128, height: int = HEIGHT, width: int = WIDTH) -> npt.NDArray[np.uint8]:
    return np.full((height, width), value, dtype=np.uint8)


def checkerboard(block: int, height: int = HEIGHT, width: int = WIDTH) -> npt.NDArray[np.uint8]:
    """0/255 squares of ``block`` pixels, the top-left one black."""
    y, x = np.mgrid[:height, :width]
    board: npt.NDArray[np.uint8] = (((y // block) + (x // block)) % 2 * 255).astype(np.uint8)
    return board


def ramp(height: int = HEIGHT, width: int = WIDTH) -> npt.NDArray[np.uint8]:
    """round(linspace(0, 255, width)) in every row."""
    row = np.round(np.linspace(0, 255, width)).astype(np.uint8)
    return np.tile(row, (height, 1))


def noise(seed: int, shape: tuple[int, ...]) -> npt.NDArray[np.uint8]:
    return np.random.default_rng(seed).integers(0, 256, size=shape, dtype=np.uint8)


def distinct_picture(index: int, shape: tuple[int, int] = (36, 48)) -> npt.NDArray[np.uint8]:
    """Distinct pictures with distinct measures: flat, ramps, boards, noise."""
    kinds = [lambda: uniform(90, *shape), lambda: ramp(*shape), lambda: checkerboard(4, *shape),
             lambda: checkerboard(1, *shape)]
    if index < len(kinds):
        return kinds[index]()
    return noise(index, shape) // (index % 5 + 1)


def reference_gcf_levels(grey: npt.NDArray[np.uint8], levels: int = 9) -> npt.NDArray[np.float64]:
    """The GCF levels of docs/architecture.md written the plain way, in float64, for comparison."""
    linear = (grey.astype(np.float64) / 255.0) ** 2.2
    contrasts = np.zeros(levels)
    for i in range(levels):
        height, width = linear.shape
        if height * width == 0:
            break
        perceptual = 100.0 * np.sqrt(linear)
        padded = np.pad(perceptual, 1, constant_values=np.nan)
        centre = padded[1:-1, 1:-1]
        neighbours = [padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]]
        diffs = np.stack([np.abs(centre - n) for n in neighbours])
        counts = np.sum(~np.isnan(diffs), axis=0)
        sums = np.nansum(diffs, axis=0)
        local = np.divide(sums, counts, out=np.zeros_like(sums), where=counts > 0)
        contrasts[i] = local.mean()
        h, w = height // 2, width // 2
        linear = linear[:2 * h, :2 * w].reshape(h, 2, w, 2).mean(axis=(1, 3))
    return contrasts


def reference_colourfulness(rgb: npt.NDArray[np.uint8]) -> float:
    """Hasler & Süsstrunk's colourfulness from exact integer moments (int64), for comparison."""
    r, g, b = (rgb[:, :, i].astype(np.int64).ravel() for i in range(3))
    n = r.size
    moments = []
    for values, scale in ((r - g, 1), (r + g - 2 * b, 2)):  # rg, and yb = (R + G - 2B) / 2
        total, squares = int(values.sum()), int((values * values).sum())
        mean = total / n
        moments.append((mean / scale, max(0.0, squares / n - mean * mean) / scale ** 2))
    (mean_rg, var_rg), (mean_yb, var_yb) = moments
    return float(np.sqrt(var_rg + var_yb) + 0.3 * np.hypot(mean_rg, mean_yb))
