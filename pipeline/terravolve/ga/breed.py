"""Breeding genomes ranked best first into the next generation: elites, roulette, crossover, mutation.

Pure: no files. Genomes ranked best first give as many new ones: the K best copied
unchanged (origin ``elite``), then children of parent pairs drawn from the rank-based
wheel, each pair crossed and both children mutated. One numpy Generator, seeded by the
settings' seed, makes every random choice in a fixed order (all pairs, then per pair:
crossover, mutation of child 1, of child 2), so the same inputs and seed give identical
genomes. The first draw of that generator picks the parent pairs (draw_parents), so
``terravolve select`` shows exactly the pairs a breeding draws.

What reads and writes a run's generations for breeding is terravolve.run.breeding. Also
here: replay_origin, which rebuilds a child from its parents and its origin record.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from terravolve.core.errors import GenomeError, SettingsError
from terravolve.core.paths import genome_id
from terravolve.ga.crossover import DEFAULT_KIND, DEFAULT_RATE, Codes, apply_swap, cross_genomes, recorded_swap
from terravolve.ga.diversity import GUARD_STREAM, guard_diversity
from terravolve.ga.mutation import apply_flips, default_rate, locked_mask, mutate_genome, parse_flips
from terravolve.ga.selection import DEFAULT_PRESSURE, select_indices
from terravolve.model.genome import Genome, Operation, Origin

#: Elites per generation when neither the caller nor the run settings say.
DEFAULT_ELITE = 1
#: Distinguishes the breeding stream from other uses of the run's seed.
BREED_STREAM = 5


def derive_seed(run_seed: int, generation: int, stream: int = BREED_STREAM) -> int:
    """The breeding seed of a generation: a fixed function of the run's seed (and of the
    ``stream``, so that other uses of the run's seed draw other numbers)."""
    sequence = np.random.SeedSequence(run_seed, spawn_key=(stream, generation))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


@dataclass(frozen=True)
class BreedSettings:
    """Everything one breeding needs besides its parents, defaults resolved.

    Attributes:
        seed: seeds the one generator of every random choice (recorded in origins).
        elite: how many of the best are copied unchanged.
        pressure: the selection pressure in [1, 2].
        crossover_kind: a key of crossover.CROSSOVERS.
        crossover_rate: probability a pair is crossed at all.
        mutation_rate: per-bit flip probability; None: one flip per child on average
            (over the genes not locked).
        locked: genes the person locked (run.locks): copied unchanged by crossover and
            mutation, recorded in each child's origin (ga.steering.locks_operation).
        diversity_threshold: the diversity guard's threshold (ga.diversity); None: no guard.
    """

    seed: int
    elite: int
    pressure: float = DEFAULT_PRESSURE
    crossover_kind: str = DEFAULT_KIND
    crossover_rate: float = DEFAULT_RATE
    mutation_rate: float | None = None
    locked: tuple[str, ...] = ()
    diversity_threshold: float | None = None


def guard_seed(seed: int) -> int:
    """The diversity guard's seed for a breeding of ``seed`` (its own stream, so that the
    guard never changes what the breeding itself draws)."""
    sequence = np.random.SeedSequence(seed, spawn_key=(GUARD_STREAM,))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def pairs_needed(population: int, elite: int) -> int:
    """Parent pairs for the children of one generation (two children a pair)."""
    return math.ceil(max(population - elite, 0) / 2)


def draw_parents(population: int, n_pairs: int, seed: int,
                 *, pressure: float = DEFAULT_PRESSURE) -> tuple[npt.NDArray[np.intp], np.random.Generator]:
    """The first random draw of a breeding: ``n_pairs`` parent pairs from the rank-based wheel.

    Returns:
        The pairs' rank indices (0 = best), shape (n_pairs, 2), and the generator
        seeded by ``seed``, which the breeding goes on drawing from.
    """
    rng = np.random.default_rng(seed)
    return select_indices(population, n_pairs, rng, pressure=pressure), rng


#: The operation an origin records the person's locks with: ``genes`` the locked genes, comma-separated.
LOCKS_OPERATION = "locks"


def locks_record(genome: Genome, locked: Sequence[str]) -> tuple[Operation, ...]:
    """The origin's record of the locks that held while a genome was made (none: no operation)."""
    names = [name for name in genome.gene_names if name in locked]
    return (Operation(LOCKS_OPERATION, (("genes", ",".join(names)),)),) if names else ()


def recorded_locks(origin: Origin) -> tuple[str, ...]:
    """The genes an origin records as locked when it was made."""
    return tuple(name for op in origin.operations if op.name == LOCKS_OPERATION
                 for name in (op.param("genes") or "").split(",") if name)


def _selection_operation(pressure: float, ranks: tuple[int, int]) -> Operation:
    return Operation("selection", (("method", "linear-rank"), ("pressure", repr(float(pressure))),
                                   ("ranks", f"{ranks[0]},{ranks[1]}")))


def breed_genomes(ranked: Sequence[Genome], generation: int, settings: BreedSettings) -> list[Genome]:
    """The next generation from genomes ranked best first (no files; see run.breeding.breed).

    Args:
        ranked: the parents, best first.
        generation: the new generation's number.
        settings: seed, elite, pressure, crossover and mutation.

    Returns:
        As many genomes as ``ranked``: elites first, then children, ids in order; with a
        diversity threshold, the nearest duplicates among the children replaced by
        immigrants while the generation is less diverse than that (ga.diversity).
    """
    population = len(ranked)
    if population < 1:
        raise ValueError("no parents to breed from")
    elite = settings.elite
    if not 0 <= elite <= population:
        raise SettingsError(f"elite {elite} must lie between 0 and the population, {population}")
    elites = [parent.derive(genome_id(generation, i), parent.codes, Origin("elite", None, (parent.id,)))
              for i, parent in enumerate(ranked[:elite])]
    bred = elites + bred_children(ranked, generation, elite, population - elite, settings)
    if settings.diversity_threshold is None:
        return bred
    seed = guard_seed(settings.seed)
    guarded = guard_diversity(bred, np.random.default_rng(seed), seed,
                              threshold=settings.diversity_threshold, protected=elite,
                              locked=settings.locked, before_operations=locks_record(ranked[0], settings.locked))
    return list(guarded.genomes)


def bred_children(ranked: Sequence[Genome], generation: int, first_index: int, count: int,
                  settings: BreedSettings) -> list[Genome]:
    """``count`` children of genomes ranked best first: parent pairs from the rank-based wheel,
    each pair crossed and both children mutated (breed_genomes' children; no files).

    Args:
        ranked: the parents, best first (any number from one).
        generation: the children's generation.
        first_index: the index of the first child's id (ids follow in order).
        count: how many children.
        settings: as for breed_genomes (its elite is not used here).
    """
    seed, pressure = settings.seed, settings.pressure
    pairs, rng = draw_parents(len(ranked), pairs_needed(count, 0), seed, pressure=pressure)
    locked = settings.locked
    free = ranked[0].evolved_mask() & ~locked_mask(ranked[0], locked)
    rate = default_rate(int(free.sum())) if settings.mutation_rate is None else settings.mutation_rate
    locks = locks_record(ranked[0], locked)
    children: list[Genome] = []
    for first, second in pairs.tolist():
        a, b = ranked[first], ranked[second]
        index = first_index + len(children)
        ids = (genome_id(generation, index), genome_id(generation, index + 1))
        selection = _selection_operation(pressure, (first + 1, second + 1))
        crossed = cross_genomes(a, b, ids, rng, seed, kind=settings.crossover_kind, rate=settings.crossover_rate,
                                before=(selection, *locks), locked=locked)
        children += [mutate_genome(child, rng, rate=rate, locked=locked) for child in crossed]
    # An odd number of places drops the last pair's second child (its draws still happened).
    return children[:count]


def replay_origin(child: Genome, parents: Mapping[str, Genome]) -> Codes:
    """Rebuild a child's codes from its parents and its origin's record.

    Raises:
        GenomeError: when a parent is missing or the record cannot be read.
    """
    origin = child.origin
    try:
        own = parents[origin.parents[0]].code_array()
        other = parents[origin.parents[1]].code_array() if len(origin.parents) > 1 else own
    except (KeyError, IndexError):
        raise GenomeError(f"{child.id}: its parents {', '.join(origin.parents) or '(none)'} "
                          "are not all at hand") from None
    codes = own
    evolved = child.evolved_mask() & ~locked_mask(child, recorded_locks(origin))
    try:
        for operation in origin.operations:
            if operation.name == "crossover":
                codes = apply_swap(codes, other, recorded_swap(operation, evolved))
            elif operation.name == "mutation":
                codes = apply_flips(codes, parse_flips(operation.param("bits") or "", child.gene_names))
    except ValueError as exc:
        raise GenomeError(f"{child.id}: origin cannot be replayed: {exc}") from None
    return codes


def fresh_seed() -> int:
    """A seed for a command not given one (recorded, so its result can be redone)."""
    return secrets.randbits(32)
