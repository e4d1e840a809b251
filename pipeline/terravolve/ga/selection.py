"""Parent selection: a rank-based roulette wheel by linear ranking (paper §5.3, Fig. 6).

The genome at rank i (1 = best) of n gets the slice::

    p_i = (2 - s)/n + 2(s - 1)(n - i) / (n(n - 1))        for n >= 2; p_1 = 1 for n = 1

(Baker's linear ranking). The selection pressure s in [1, 2] is the expected
number of picks of the best genome per n spins relative to an average one:
p_1 = s/n and p_n = (2 - s)/n, the slices fall by the same step from rank to
rank, and they sum to 1. s = 1 is a fair wheel (no selection); s = 2 gives the
last genome nothing.

The default s = 1.8 follows Fig. 6: rank 1 has the largest slice, then rank 2,
then rank 3, and the remaining designs still get the smallest slices, not none
(the last genome 0.2/n, where s = 2 would shut it out), so some diversity
survives while the best is picked nine times as often as the worst. With
n = 16 the top three ranks hold 32% of the wheel (a fair wheel: 19%).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

DEFAULT_PRESSURE = 1.8
PRESSURE_RANGE = (1.0, 2.0)


def selection_probabilities(n: int, pressure: float = DEFAULT_PRESSURE) -> npt.NDArray[np.float64]:
    """The wheel's slice of each rank, best first (linear ranking, see the module's doc).

    Args:
        n: how many genomes are ranked (at least 1).
        pressure: the selection pressure s, in [1, 2].

    Returns:
        n probabilities summing to 1, non-increasing.
    """
    if n < 1:
        raise ValueError("selection needs at least one genome")
    low, high = PRESSURE_RANGE
    if not low <= pressure <= high:
        raise ValueError(f"selection pressure must lie in [{low:g}, {high:g}], not {pressure:g}")
    if n == 1:
        return np.ones(1)
    rank = np.arange(1, n + 1)
    slices = (2 - pressure) / n + 2 * (pressure - 1) * (n - rank) / (n * (n - 1))
    return np.asarray(slices / slices.sum(), dtype=np.float64)  # sum is 1 up to rounding


def _spin(cumulative: npt.NDArray[np.float64], positions: npt.NDArray[np.float64]) -> npt.NDArray[np.intp]:
    """The slice each wheel position falls in (positions in [0, total))."""
    hits = np.searchsorted(cumulative, positions, side="right")
    return np.minimum(hits, len(cumulative) - 1)


def select_indices(n: int, n_pairs: int, rng: np.random.Generator,
                   *, pressure: float = DEFAULT_PRESSURE) -> npt.NDArray[np.intp]:
    """Rank indices (0 = best) of ``n_pairs`` parent pairs, shape (n_pairs, 2).

    The first parent is a spin of the whole wheel; the second a spin of the
    wheel without the first parent's slice, so the two differ whenever n >= 2.
    Uses exactly one draw of ``rng.random((n_pairs, 2))``.
    """
    if n_pairs < 0:
        raise ValueError(f"cannot select {n_pairs} pairs")
    slices = selection_probabilities(n, pressure)
    cumulative = np.cumsum(slices)
    spins = rng.random((n_pairs, 2))
    first = _spin(cumulative, spins[:, 0] * cumulative[-1])
    if n == 1:
        return np.stack([first, first], axis=1)
    # The second spin runs over the wheel with the first's slice cut out: a
    # position past the start of that slice skips over it.
    remaining = cumulative[-1] - slices[first]
    position = spins[:, 1] * remaining
    start_of_first = cumulative[first] - slices[first]
    second = _spin(cumulative, np.where(position >= start_of_first, position + slices[first], position))
    # Only with s = 2 and n = 2 can the rest of the wheel be empty: pick the other fairly.
    empty = remaining <= 0
    fair = np.floor(spins[:, 1] * (n - 1)).astype(np.intp)
    second = np.where(empty, fair + (fair >= first), second)
    second = np.where(second == first, (second + 1) % n, second)  # rounding at a slice's edge
    return np.stack([first, second], axis=1).astype(np.intp)


def select_pairs(ranking_ids: Sequence[str], n_pairs: int, rng: np.random.Generator,
                 *, pressure: float = DEFAULT_PRESSURE) -> list[tuple[str, str]]:
    """Draw ``n_pairs`` parent pairs from ids ranked best first.

    Args:
        ranking_ids: the effective ranking's ids, best first.
        n_pairs: how many pairs.
        rng: the one generator of this breeding.
        pressure: the selection pressure s in [1, 2].

    Returns:
        (first, second) id pairs; the two differ whenever there are two ids or more.
    """
    ids = list(ranking_ids)
    chosen = select_indices(len(ids), n_pairs, rng, pressure=pressure)
    return [(ids[a], ids[b]) for a, b in chosen.tolist()]
