"""How far apart a generation's pictures are: the picture side of the diversity guard.

A picture's *thumbnail* here is its 8-bit RGB picture reduced by area means to 32x24 cells
(whatever its size, so pictures of any two sizes compare), in 0..1. Two pictures' distance
is the mean absolute difference of their thumbnails over cells and channels: 0 for the same
picture, about 0.1-0.2 for two random landscapes, 1 for black against white. A generation's
picture diversity is the mean distance over its pairs of pictures (the gene side is
ga.diversity).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core.images import read_rgb8

#: The thumbnail's size, width x height: what a person tells apart at a glance.
THUMB_SIZE = (32, 24)

Thumb = npt.NDArray[np.float64]


def thumbnail(pixels: npt.NDArray[np.uint8], size: tuple[int, int] = THUMB_SIZE) -> Thumb:
    """An RGB picture reduced to ``size`` (width, height) by area means, in 0..1."""
    height, width = pixels.shape[:2]
    out_w, out_h = min(size[0], width), min(size[1], height)
    rows = np.linspace(0, height, out_h + 1).astype(int)[:-1]
    cols = np.linspace(0, width, out_w + 1).astype(int)[:-1]
    data = pixels.astype(np.float64) / 255.0
    summed = np.add.reduceat(np.add.reduceat(data, rows, axis=0), cols, axis=1)
    counts = np.outer(np.diff(np.append(rows, height)), np.diff(np.append(cols, width)))
    result: Thumb = summed / counts[:, :, None]
    if result.shape[:2] != (size[1], size[0]):  # a picture smaller than the thumbnail: nearest cells
        ys = np.linspace(0, result.shape[0] - 1, size[1]).round().astype(int)
        xs = np.linspace(0, result.shape[1] - 1, size[0]).round().astype(int)
        result = result[ys][:, xs]
    return result


def picture_thumbnail(path: Path) -> Thumb:
    """The thumbnail of a picture file.

    Raises:
        ImageError: the file is not a picture OpenImageIO reads.
    """
    return thumbnail(read_rgb8(path))


def thumb_distances(thumbs: Sequence[Thumb]) -> npt.NDArray[np.float64]:
    """Every pair's picture distance, n x n."""
    if not thumbs:
        return np.zeros((0, 0))
    flat = np.array([t.reshape(-1) for t in thumbs])
    distances: npt.NDArray[np.float64] = np.abs(flat[:, None, :] - flat[None, :, :]).mean(axis=2)
    return distances


def picture_diversity(paths: Sequence[Path]) -> float | None:
    """A generation's picture diversity: the mean thumbnail distance over pairs (None below two).

    Raises:
        ImageError: a picture cannot be read.
    """
    if len(paths) < 2:
        return None
    distances = thumb_distances([picture_thumbnail(p) for p in paths])
    return float(distances[np.triu_indices(len(paths), k=1)].mean())
