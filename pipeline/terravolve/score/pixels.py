"""The built-in measures' functions of a picture's pixels: GCF, compression complexity,
colourfulness, the edges' fractal dimension and the horizon's placement.

Each is a function of the 8-bit grey image (see :mod:`terravolve.core.images`), or of the
8-bit RGB picture for a colour measure, returning a float where higher is better. This is
the module that imports numpy and zstandard for measuring: the registry
(:mod:`terravolve.score.measures`) names these functions and imports this module on the
first measurement, so a command that only reads scores imports neither.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise
from typing import Any

import numpy as np
import numpy.typing as npt
import zstandard

from terravolve.score.parameters import BOX_SIDES, EDGE_THRESHOLD, PREFERRED_DIMENSION, ZSTD_LEVEL

GreyImage = npt.NDArray[np.uint8]
RGBImage = npt.NDArray[np.uint8]
FloatImage = npt.NDArray[np.float32] | npt.NDArray[np.float64]

GCF_LEVELS = 9
GAMMA = 2.2

# Level-1 perceptual luminances L = 100·√l by grey value, computed in float64.
_PERCEPTUAL = 100.0 * np.sqrt((np.arange(256, dtype=np.float64) / 255.0) ** GAMMA)
_PERCEPTUAL_LUT = _PERCEPTUAL.astype(np.float32)
# L of both pixels of every byte pair: the pair a uint16 view of a grey row reads, in
# memory order, maps to their two float32 values as one 8-byte word. One gather per
# two pixels (512 KiB, built at import in about a millisecond): a gather from the
# 256-entry table costs 2.5 times as much per picture.
_PAIR_LUT = _PERCEPTUAL_LUT[np.arange(65536, dtype=np.uint16).view(np.uint8).reshape(65536, 2)].view(np.uint64)[:, 0]
#: Pixels per block of rows a level is worked in: its buffers (five of about 128 KiB in
#: float32) stay in the cache and are reused, where whole-picture temporaries would cost
#: a page fault per 4 KiB. A level of fewer pixels is taken whole, in float64.
BLOCK_PIXELS = 32768

#: Fills ``out`` with L of rows of a level's source (the grey image, or L² above level 1).
Perceptual = Callable[[npt.NDArray[Any], FloatImage], object]


def gcf_weights(levels: int = GCF_LEVELS) -> npt.NDArray[np.float64]:
    """w_i = (-0.406385 i/9 + 0.334573) i/9 + 0.0877526 for i = 1..levels."""
    x = np.arange(1, levels + 1, dtype=np.float64) / 9.0
    return (-0.406385 * x + 0.334573) * x + 0.0877526


def _neighbour_counts(n: int) -> npt.NDArray[np.int64]:
    """How many neighbours each index of an axis of length ``n`` has along it (0, 1 or 2)."""
    counts = np.full(n, 2, dtype=np.int64)
    counts[0] -= 1
    counts[-1] -= 1
    return counts


PairWeights = dict[int, npt.NDArray[np.float32]]


def _pair_weights(height: int, width: int) -> tuple[PairWeights, PairWeights]:
    """Each neighbour pair's weight in Σ_p s_p/n_p, 1/n of both its pixels, by the pair's row.

    A pixel's neighbour count n(r, c) = across[r] + along[c], so a row's pairs take
    one of a few weight vectors over the columns (in float32, like the blocks they
    weigh). Returned for the horizontal pairs of rows 0, 1 and height-1 (the last
    column, without a pair, weighs 0) and the vertical pairs of rows 0, 1 and
    height-2 with the row below; row 1 stands for every inner row.
    """
    across, along = _neighbour_counts(height), _neighbour_counts(width)
    horizontal: PairWeights = {}
    for row in {0, min(1, height - 1), height - 1}:
        n = across[row] + along
        weights = np.zeros(width)
        weights[:-1] = 1.0 / n[:-1] + 1.0 / n[1:]
        horizontal[row] = weights.astype(np.float32)
    vertical: PairWeights = {}
    for row in {0, min(1, height - 2), height - 2} if height > 1 else ():
        vertical[row] = (1.0 / (across[row] + along) + 1.0 / (across[row + 1] + along)).astype(np.float32)
    return horizontal, vertical


def _weighted_sum(steps: npt.NDArray[np.float32], first: int, weights: PairWeights) -> float:
    """Σ |steps[i, c]|·w(first + i)[c]: |·| in place, row sums by BLAS, added in float64.

    ``weights`` as :func:`_pair_weights` gives them: rows not in it are inner rows,
    weighted as row 1.
    """
    np.abs(steps, out=steps)
    inner = min(1, max(weights))
    sums = steps @ weights[inner]
    for row, vector in weights.items():
        if row != inner and first <= row < first + len(steps):
            sums[row - first] = steps[row - first] @ vector
    return float(sums.sum(dtype=np.float64))


def _level(perceptual_of: Perceptual, source: npt.NDArray[Any],
           halve: bool) -> tuple[float, FloatImage | None]:
    """One level of the GCF: its mean local contrast, and the next level's L² (or None).

    ``perceptual_of`` turns rows of ``source`` into L (the grey image through the
    table at level 1, √ of L² above). The next level's L² is the 2×2 block mean
    of L² = 10⁴·l, the linear luminance's block mean (an odd last row or column
    dropped), in the level's precision.

    Σ_p s_p/n_p (s_p the sum of |ΔL| to the n_p neighbours of p) is a weighted sum
    over neighbour pairs, taken in float32 blocks of rows of :data:`BLOCK_PIXELS`
    (rounding errors of half an ulp per pixel, that average out); a level of fewer
    pixels is taken whole, in float64.
    """
    height, width = source.shape
    half_h, half_w = height // 2, width // 2
    if height * width < BLOCK_PIXELS:
        perceptual = np.empty(source.shape, dtype=np.float64)
        perceptual_of(source, perceptual)
        return _small_level(perceptual, halve)
    rows = max(2, BLOCK_PIXELS // width // 2 * 2)  # even: blocks hold whole row pairs
    block = np.empty((rows + 1) * width, dtype=np.float32)  # L of the block's rows and the one below
    diffs = np.empty_like(block)
    squares = np.empty((rows, 2 * half_w), dtype=np.float32)
    pairs = np.empty((rows // 2, 2 * half_w), dtype=np.float32)
    quarters = np.full(2, 0.25, dtype=np.float32)
    following = np.empty((half_h, half_w), dtype=np.float32) if halve else None
    horizontal, vertical = _pair_weights(height, width)
    total = 0.0
    for top in range(0, height, rows):
        count = min(rows, height - top)
        below = min(count + 1, height - top)  # the next block's first row, for vertical pairs
        values = block[:below * width].reshape(below, width)
        perceptual_of(source[top:top + below], values)
        # Horizontal pairs along the flattened rows: each row's last step wraps to the next
        # row, and weighs 0.
        flat = block[:count * width]
        np.subtract(flat[1:], flat[:-1], out=diffs[:count * width - 1])
        diffs[count * width - 1] = 0.0
        total += _weighted_sum(diffs[:count * width].reshape(count, width), top, horizontal)
        if below > 1:
            steps = diffs[:(below - 1) * width].reshape(below - 1, width)
            np.subtract(values[1:], values[:-1], out=steps)
            total += _weighted_sum(steps, top, vertical)
        if following is not None and top // 2 < half_h:
            # L², its row pairs' sums, then their column pairs' by BLAS: a product with (¼, ¼).
            n = min(count // 2, half_h - top // 2)
            square = squares[:2 * n]
            np.multiply(values[:2 * n, :2 * half_w], values[:2 * n, :2 * half_w], out=square)
            row_pairs = pairs[:n]
            np.add(square[0::2], square[1::2], out=row_pairs)
            np.matmul(row_pairs.reshape(-1, 2), quarters, out=following[top // 2:top // 2 + n].reshape(-1))
    return total / (height * width), following


def _small_level(perceptual: npt.NDArray[np.float64], halve: bool) -> tuple[float, npt.NDArray[np.float64] | None]:
    """:func:`_level` of a level of fewer than :data:`BLOCK_PIXELS` pixels, whole, in float64."""
    height, width = perceptual.shape
    inverse = 1.0 / np.add.outer(_neighbour_counts(height), _neighbour_counts(width))
    total = 0.0
    # einsum, not a BLAS dot: OpenBLAS wakes a second thread for dots of over 10 000
    # values, whose spinning costs more CPU time than the whole level.
    if width > 1:
        total += float(np.einsum("ij,ij->", np.abs(np.diff(perceptual, axis=1)), inverse[:, :-1] + inverse[:, 1:]))
    if height > 1:
        total += float(np.einsum("ij,ij->", np.abs(np.diff(perceptual, axis=0)), inverse[:-1] + inverse[1:]))
    if not halve:
        return total / perceptual.size, None
    square = np.square(perceptual)
    following = square[0:-1:2, 0:-1:2] + square[1::2, 0:-1:2]  # an odd last row or column drops out
    following += square[0:-1:2, 1::2]
    following += square[1::2, 1::2]
    following *= 0.25
    return total / perceptual.size, following


def _grey_perceptual(grey: npt.NDArray[Any], out: FloatImage) -> None:
    """L of grey pixels into ``out``: by pairs through :data:`_PAIR_LUT` where that can be done."""
    if out.dtype == np.float32 and grey.shape[-1] % 2 == 0 and grey.flags.c_contiguous:
        np.take(_PAIR_LUT, grey.view(np.uint16), out=out.view(np.uint64), mode="clip")
    else:
        np.take(_PERCEPTUAL_LUT if out.dtype == np.float32 else _PERCEPTUAL, grey, out=out, mode="clip")


def _root(square: npt.NDArray[Any], out: FloatImage) -> None:
    """L of a level above the first into ``out``, from its L²."""
    np.sqrt(square, out=out)


def gcf_levels(grey: GreyImage, levels: int = GCF_LEVELS) -> npt.NDArray[np.float64]:
    """The mean local contrasts C_1..C_levels of the Global Contrast Factor.

    Level 1 is the image itself, each next level the 2×2 block mean of the
    linear luminance l = (k/255)^2.2; contrasts are taken on L = 100·√l. A level
    that has vanished (a side shorter than one pixel) contributes 0.
    """
    grey = np.asarray(grey)
    if grey.ndim != 2 or grey.dtype != np.uint8:
        raise ValueError(f"want an 8-bit grey image (H, W), not {grey.dtype} {grey.shape}")
    contrasts = np.zeros(levels, dtype=np.float64)
    source: npt.NDArray[Any] | None = np.ascontiguousarray(grey)
    perceptual_of: Perceptual = _grey_perceptual
    for i in range(levels):
        if source is None or source.size == 0:
            break
        if source.size > 1:
            contrasts[i], source = _level(perceptual_of, source, halve=i + 1 < levels)
        else:
            source = None  # one pixel has no neighbours, and no next level
        perceptual_of = _root
    return contrasts


def gcf(grey: GreyImage) -> float:
    """Global Contrast Factor (Matkovic et al. 2005) of an 8-bit grey image: Σ w_i·C_i.

    GCF depends on the image size: compare only images of one size.
    """
    return float(gcf_levels(grey) @ gcf_weights())


def kolmogorov(grey: GreyImage) -> float:
    """Compression complexity: the zstd level-1 frame of the raw grey bytes, its size / their number.

    Near 0 for a flat image, about 1 for noise (which zstd stores raw, so a few
    header bytes above 1).
    """
    grey = np.ascontiguousarray(grey, dtype=np.uint8)
    if grey.size == 0:
        raise ValueError("an empty image has no complexity")
    # A compressor per call: a zstd context must not be shared between threads.
    return len(zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress(grey.data)) / grey.size


# --- colourfulness --------------------------------------------------------------------

#: The opponent channels rg = R - G and 2·yb = R + G - 2B as columns over (R, G, B).
_OPPONENTS = np.array([[1, 1], [-1, 1], [0, -2]], dtype=np.float32)
#: Pixels per block of the colourfulness sums (a few buffers of 64-192 KiB, reused).
COLOUR_BLOCK = 16384
#: Values summed in float32 at a time: 64 squares of 2·yb (each at most 510²) add up to
#: at most 16 646 400 < 2²⁴, so every float32 sum is of integers and exact.
_EXACT_RUN = 64


def _moments(total: float, squares: float, n: int) -> tuple[float, float]:
    """Mean and (population) variance of n integer values from their sum and sum of squares."""
    mean = total / n
    return mean, max(0.0, squares / n - mean * mean)


def colourfulness(rgb: RGBImage) -> float:
    """Colourfulness M of Hasler & Süsstrunk (2003) of an 8-bit RGB picture.

    With the opponent channels rg = R - G and yb = (R + G)/2 - B (on 0..255),
    M = sqrt(σ_rg² + σ_yb²) + 0.3 · sqrt(μ_rg² + μ_yb²): 0 for any grey picture,
    about 15 for a dull one, above 100 for a vivid one (pure red: 85.5; half red,
    half green: 293.25).
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] < 3 or rgb.dtype != np.uint8:
        raise ValueError(f"want an 8-bit RGB image (H, W, 3), not {rgb.dtype} {rgb.shape}")
    n = rgb.shape[0] * rgb.shape[1]
    if n == 0:
        raise ValueError("an empty image has no colourfulness")
    # Exact integer sums of rg, 2·yb and their squares, in float32 blocks: runs of 64
    # values summed by BLAS (exact, see _EXACT_RUN), the runs' sums added in float64
    # (integers below 2⁵³, exact too), so M is what integer arithmetic gives.
    pixels = rgb.reshape(n, rgb.shape[2])[:, :3]
    block = np.zeros((COLOUR_BLOCK, 3), dtype=np.float32)
    opponent = np.empty(COLOUR_BLOCK, dtype=np.float32)
    square = np.empty(COLOUR_BLOCK, dtype=np.float32)
    ones = np.ones(_EXACT_RUN, dtype=np.float32)
    sums = np.zeros(4)  # Σ rg, Σ rg², Σ 2yb, Σ (2yb)²
    for start in range(0, n, COLOUR_BLOCK):
        count = min(COLOUR_BLOCK, n - start)
        padded = -(-count // _EXACT_RUN) * _EXACT_RUN  # zero pixels pad the last run
        np.copyto(block[:count], pixels[start:start + count])
        block[count:padded] = 0.0
        for k in range(2):
            values = opponent[:padded]
            np.matmul(block[:padded], _OPPONENTS[:, k], out=values)
            np.multiply(values, values, out=square[:padded])
            sums[2 * k] += (values.reshape(-1, _EXACT_RUN) @ ones).sum(dtype=np.float64)
            sums[2 * k + 1] += (square[:padded].reshape(-1, _EXACT_RUN) @ ones).sum(dtype=np.float64)
    mean_rg, var_rg = _moments(float(sums[0]), float(sums[1]), n)
    mean_yb2, var_yb2 = _moments(float(sums[2]), float(sums[3]), n)
    mean_yb, var_yb = mean_yb2 / 2, var_yb2 / 4
    return float(np.sqrt(var_rg + var_yb) + 0.3 * np.hypot(mean_rg, mean_yb))


# --- fractal dimension of the edges -----------------------------------------------------

def edge_map(grey: GreyImage, threshold: int = EDGE_THRESHOLD) -> npt.NDArray[np.bool_]:
    """Where the grey value steps by ``threshold`` or more to the right or downwards."""
    signed = np.asarray(grey).astype(np.int16)
    edges = np.zeros(signed.shape, dtype=np.bool_)
    step = np.subtract(signed[:, 1:], signed[:, :-1])
    np.abs(step, out=step)
    np.greater_equal(step, threshold, out=edges[:, :-1])
    step = np.subtract(signed[1:, :], signed[:-1, :])
    np.abs(step, out=step)
    edges[:-1, :] |= step >= threshold
    return edges


def box_counting_dimension(mask: npt.NDArray[np.bool_], sides: tuple[int, ...] = BOX_SIDES) -> float:
    """Box-counting dimension of the set pixels: the slope of log N(s) against log(1/s).

    N(s) counts the s×s boxes (on a grid from the top left; a partial box at the
    right or bottom counts) holding at least one set pixel. 0 for an empty mask;
    about 1 for a line, 2 for a filled picture.
    """
    mask = np.asarray(mask, dtype=np.bool_)
    if not mask.any():
        return 0.0
    if any(b != 2 * a for a, b in pairwise(sides)) or sides[0] < 1:
        raise ValueError(f"box sides must double from one to the next: {sides}")
    # pad once to whole boxes of the largest side; each level ORs 2x2 boxes of the one before
    top = sides[-1]
    h, w = mask.shape
    boxes = np.zeros((-(-h // top) * top, -(-w // top) * top), dtype=np.bool_)
    boxes[:h, :w] = mask
    side, counts = 1, []
    for s in sides:
        while side < s:  # OR of the four quarters: 7x faster than reshape(...).any(axis=(1, 3))
            boxes = (boxes[0::2, 0::2] | boxes[1::2, 0::2]) | (boxes[0::2, 1::2] | boxes[1::2, 1::2])
            side *= 2
        counts.append(int(np.count_nonzero(boxes)))
    x = np.log(1.0 / np.asarray(sides, dtype=np.float64))
    y = np.log(np.asarray(counts, dtype=np.float64))
    return float(np.polyfit(x, y, 1)[0])


def fractal(grey: GreyImage) -> float:
    """How near the box-counting dimension D of the picture's edges is to the preferred 1.4.

    ``1 - |D - 1.4|``: 1 at D = 1.4, 0.6 for a single straight edge (D = 1) or
    for edges everywhere (D = 2), 0 for a picture without edges (D = 0, the
    lowest it gets: -0.4 would need D < 0).
    """
    grey = np.asarray(grey)
    if grey.ndim != 2 or grey.dtype != np.uint8:
        raise ValueError(f"want an 8-bit grey image (H, W), not {grey.dtype} {grey.shape}")
    return max(0.0, 1.0 - abs(box_counting_dimension(edge_map(grey)) - PREFERRED_DIMENSION))


# --- the horizon's placement ------------------------------------------------------------

def horizon_row(grey: GreyImage) -> float:
    """Where the horizon is, as a fraction of the height from the top (0..1).

    The row between two rows whose mean grey values differ most, after smoothing
    the row means over about 2 % of the height: the boundary between sky and
    land is the strongest horizontal step of a landscape's brightness.
    """
    grey = np.asarray(grey)
    h = grey.shape[0]
    if h < 2:
        return 0.5
    means = grey.mean(axis=1, dtype=np.float64)
    width = max(1, h // 50)
    if width > 1:
        kernel = np.ones(width) / width
        means = np.convolve(np.pad(means, (width // 2, width - 1 - width // 2), mode="edge"), kernel, "valid")
    steps = np.abs(np.diff(means))
    return float(int(np.argmax(steps)) + 1) / float(h)


def horizon(grey: GreyImage) -> float:
    """How near the horizon sits to a third of the height (the rule of thirds).

    ``1 - 3·d``, d the distance of :func:`horizon_row` from the nearer of the
    two thirds: 1 on a third, 0.5 in the middle, 0 at the top or bottom edge.
    """
    grey = np.asarray(grey)
    if grey.ndim != 2 or grey.dtype != np.uint8:
        raise ValueError(f"want an 8-bit grey image (H, W), not {grey.dtype} {grey.shape}")
    row = horizon_row(grey)
    return max(0.0, 1.0 - 3.0 * min(abs(row - 1 / 3), abs(row - 2 / 3)))
