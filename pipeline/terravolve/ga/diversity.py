"""A generation's diversity, and the guard that keeps it from collapsing into near-copies.

Pure: genomes in, genomes out, randomness from the Generator handed in, no files.

**Gene distance.** Two genomes' distance is the mean, over their evolved genes, of the
difference of their *normalised* values, ``|code_a - code_b| / 255``: 0 for copies, 1 for
opposite ends of every range. Each gene counts alike whatever its unit, and a gene decoded by
eq. 7-9 is linear in its code, so this is also the mean difference of the values as shares
of their ranges. Two independent uniform genomes are 1/3 apart on average (E|U - V| = 1/3),
so a random generation's diversity is about 0.33.

**Diversity** is the mean distance over all pairs of a generation.

**The guard.** When a bred generation's diversity falls below a threshold, the nearest
duplicates are replaced by *immigrants*, fresh random genomes (uniform codes, as generation
0's): while the diversity is below the threshold and fewer than ``max_share`` of the
population were replaced, the closest pair of genomes that are not elites is found and its
later member replaced. Each immigrant's origin is ``random`` with the guard's seed and one
``immigrant`` operation naming the replaced genome's nearest twin, their distance, the
generation's diversity before the guard and the threshold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from terravolve.ga.mutation import locked_mask
from terravolve.model.genes import CODE_MAX
from terravolve.model.genome import Genome, Operation, Origin

#: The default threshold of the guard, 60 % of a random generation's diversity. Measured on
#: experiment1's GCF autopilot run (runs/experiment1): 0.335 at generation 0, 0.28 at 5, 0.215
#: at 8, 0.167 at 9, 0.174 at 10, whose sheet (docs/experiment1-generation10.png) shows one
#: range and shore in most pictures; there the nearest twin of 11 of its 16 genomes lies
#: within 0.08 (never below 0.23 in a random generation).
DEFAULT_THRESHOLD = 0.2
#: At most this share of a generation becomes immigrants in one breeding.
DEFAULT_MAX_SHARE = 0.25
#: Distinguishes the guard's random stream from breeding's (ga.breed.derive_seed).
GUARD_STREAM = 11
IMMIGRANT = "immigrant"

Distances = npt.NDArray[np.float64]


def _normalised(genomes: Sequence[Genome], locked: Sequence[str] = ()) -> npt.NDArray[np.float64]:
    """The evolved genes' codes as shares of 0..255, one row per genome (locked genes left out)."""
    if not genomes:
        return np.zeros((0, 0))
    evolved = genomes[0].evolved_mask() & ~locked_mask(genomes[0], locked)
    codes = np.array([g.codes for g in genomes], dtype=np.float64)
    return codes[:, evolved] / CODE_MAX


def distance_matrix(genomes: Sequence[Genome], locked: Sequence[str] = ()) -> Distances:
    """Every pair's gene distance (mean normalised difference over evolved genes, leaving out
    the genes in ``locked``, which a person holds equal on purpose), n x n."""
    values = _normalised(genomes, locked)
    if values.shape[1] == 0:
        return np.zeros((len(genomes), len(genomes)))
    distances: Distances = np.abs(values[:, None, :] - values[None, :, :]).mean(axis=2)
    return distances


def gene_distance(a: Genome, b: Genome) -> float:
    """The gene distance of two genomes (0 copies .. 1 opposite)."""
    return float(distance_matrix([a, b])[0, 1])


def mean_pairwise(distances: Distances) -> float | None:
    """The mean of the distances above the diagonal; None with fewer than two items."""
    n = distances.shape[0]
    if n < 2:
        return None
    upper = distances[np.triu_indices(n, k=1)]
    return float(upper.mean())


def gene_diversity(genomes: Sequence[Genome]) -> float | None:
    """A generation's diversity: the mean gene distance over its pairs (None below two genomes)."""
    return mean_pairwise(distance_matrix(genomes))


def is_immigrant(genome: Genome) -> bool:
    """Whether the diversity guard put this genome in (its origin records an immigrant)."""
    return any(op.name == IMMIGRANT for op in genome.origin.operations)


@dataclass(frozen=True)
class GuardResult:
    """What the guard did to one generation."""

    genomes: tuple[Genome, ...]
    before: float | None
    after: float | None
    replaced: tuple[str, ...]


def immigrant_operation(twin: str, distance: float, diversity: float, threshold: float) -> Operation:
    """The origin record of an immigrant: the bred genome it replaced was ``distance`` from ``twin``."""
    return Operation(IMMIGRANT, (("twin", twin), ("distance", f"{distance:.4f}"),
                                 ("diversity", f"{diversity:.4f}"), ("threshold", repr(float(threshold)))))


def guard_diversity(genomes: Sequence[Genome], rng: np.random.Generator, seed: int | None, *,
                    threshold: float = DEFAULT_THRESHOLD, protected: int = 0,
                    max_share: float = DEFAULT_MAX_SHARE, locked: Sequence[str] = (),
                    before_operations: Sequence[Operation] = ()) -> GuardResult:
    """Replace the nearest duplicates by random immigrants while the diversity is below ``threshold``.

    Args:
        genomes: a bred generation, in id order.
        rng: the generator of every random choice (immigrants' codes).
        seed: the seed ``rng`` was made from, recorded in the immigrants' origins.
        threshold: the diversity (mean pairwise gene distance) to keep the generation at.
        protected: the first ``protected`` genomes (elites) are never replaced.
        max_share: at most this share of the population (rounded down, at least one) is replaced.
        locked: genes the person locked: immigrants keep the replaced genome's codes for them,
            and the distances leave them out.
        before_operations: recorded in each immigrant's origin before its immigrant operation
            (the breeding's lock record).

    Returns:
        The generation (same ids, in order), its diversity before and after, the ids replaced.
    """
    if not 0.0 <= threshold <= 1.0:
        raise ValueError(f"diversity threshold must lie in [0, 1], not {threshold:g}")
    if not 0.0 < max_share <= 1.0:
        raise ValueError(f"immigrant share must lie in (0, 1], not {max_share:g}")
    result = list(genomes)
    distances = distance_matrix(result, locked)
    before = mean_pairwise(distances)
    if before is None or before >= threshold:
        return GuardResult(tuple(result), before, before, ())
    evolved = result[0].evolved_mask()
    held = locked_mask(result[0], locked)
    quota = max(1, int(len(result) * max_share))
    replaced: list[str] = []
    current: float | None = before
    while current is not None and current < threshold and len(replaced) < quota:
        masked = distances.copy()
        np.fill_diagonal(masked, np.inf)
        masked[:protected, :protected] = np.inf  # two elites: neither may go
        for gid in replaced:  # an immigrant stays
            index = next(i for i, g in enumerate(result) if g.id == gid)
            masked[index, :] = masked[:, index] = np.inf
        if not np.isfinite(masked).any():
            break
        first, second = np.unravel_index(int(np.argmin(masked)), masked.shape)
        twin, victim = sorted((int(first), int(second)))  # the later one goes (never an elite)
        codes = rng.integers(0, CODE_MAX + 1, size=len(evolved))
        codes[~evolved] = 0
        old = result[victim]
        codes[held] = np.asarray(old.codes)[held]
        origin = Origin("random", seed, (), (*before_operations,
                                             immigrant_operation(result[twin].id, float(distances[twin, victim]),
                                                                 before, threshold)))
        result[victim] = old.derive(old.id, codes, origin)
        replaced.append(old.id)
        distances = distance_matrix(result, locked)
        current = mean_pairwise(distances)
    return GuardResult(tuple(result), before, current, tuple(replaced))
