"""Breeding the next generation from a ranked one: elites, roulette, crossover, mutation.

``genomes/gen-N`` and its effective ranking give ``genomes/gen-(N+1)`` of the
same size: the K best copied unchanged (origin ``elite``), then children of
parent pairs drawn from the rank-based wheel, each pair crossed and both
children mutated. One numpy Generator, seeded by the given seed, makes every
random choice in a fixed order (all pairs, then per pair: crossover, mutation of
child 1, of child 2), so the same inputs and seed give byte-identical files.
The default seed derives from the run's seed and the generation number; every
default (seed, elite, pressure) is resolved by resolve_breed_settings. The first
draw of that generator picks the parent pairs (draw_parents), so
``terravolve select`` shows exactly the pairs a breeding draws.

Breeding writes genomes only: the ranking stage (evolve.breed_next) records the
ranking bred from in ``renders/gen-N/ranking.tsv``, between plan_breeding and
write_generation.

Also here: the single-file operators behind ``terravolve crossover`` and
``terravolve mutate``, and replay_origin, which rebuilds a child from its
parents and its origin record.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core import atomic
from terravolve.ga.crossover import DEFAULT_KIND, DEFAULT_RATE, Codes, apply_swap, bounds_mismatch, cross_genomes, recorded_swap
from terravolve.core.errors import TerravolveError, GenomeError, LayoutError, RankingError, SettingsError
from terravolve.model.genome import Genome, Operation, Origin
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.ga.mutation import apply_flips, default_rate, mutate_genome, parse_flips
from terravolve.core.paths import (MAX_GENERATION, Layout, genome_file_in, genome_files_in, genome_id, is_genome_id,
                                   parse_genome_id)
from terravolve.rank.ranking import Ranking, generation_ranking
from terravolve.run.settings import read_settings
from terravolve.ga.selection import DEFAULT_PRESSURE, select_indices

#: Elites per generation when neither the caller nor the run settings say.
DEFAULT_ELITE = 1
#: Distinguishes the breeding stream from other uses of the run's seed.
BREED_STREAM = 5


def derive_seed(run_seed: int, generation: int, stream: int = BREED_STREAM) -> int:
    """The breeding seed of a generation: a fixed function of the run's seed (and of the
    ``stream``, so that other uses of the run's seed draw other numbers)."""
    sequence = np.random.SeedSequence(run_seed, spawn_key=(stream, generation))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def default_seed(layout: Layout, generation: int) -> int:
    """The seed breeding from ``generation`` uses unless told otherwise."""
    return derive_seed(read_settings(layout).seed, generation)


def default_elite(layout: Layout) -> int:
    """The run's elite count (genomes/run.toml, from the profile), else DEFAULT_ELITE."""
    if layout.settings_file.is_file():
        elite = read_settings(layout).elite
        if elite is not None:
            return int(elite)
    return DEFAULT_ELITE


@dataclass(frozen=True)
class BreedSettings:
    """The seed, elite count and selection pressure of one breeding, defaults resolved."""

    seed: int
    elite: int
    pressure: float


def resolve_breed_settings(layout: Layout, generation: int, seed: int | None = None,
                           elite: int | None = None, pressure: float | None = None) -> BreedSettings:
    """The settings breeding from ``generation`` uses: those given, the defaults for the rest.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        seed: None derives it from the run's seed and N (default_seed).
        elite: None takes the run's setting, else DEFAULT_ELITE (default_elite).
        pressure: None is selection.DEFAULT_PRESSURE.
    """
    return BreedSettings(default_seed(layout, generation) if seed is None else seed,
                         default_elite(layout) if elite is None else elite,
                         DEFAULT_PRESSURE if pressure is None else pressure)


def pairs_needed(population: int, elite: int) -> int:
    """Parent pairs for the children of one generation (two children a pair)."""
    return math.ceil(max(population - elite, 0) / 2)


def draw_parents(population: int, n_pairs: int, seed: int,
                 pressure: float = DEFAULT_PRESSURE) -> tuple[npt.NDArray[np.intp], np.random.Generator]:
    """The first random draw of a breeding: ``n_pairs`` parent pairs from the rank-based wheel.

    Returns:
        The pairs' rank indices (0 = best), shape (n_pairs, 2), and the generator
        seeded by ``seed``, which the breeding goes on drawing from.
    """
    rng = np.random.default_rng(seed)
    return select_indices(population, n_pairs, rng, pressure), rng


def select_parents(layout: Layout, generation: int, pairs: int | None = None,
                   elite: int | None = None, seed: int | None = None,
                   pressure: float | None = None, measure: str | None = None) -> list[tuple[str, str]]:
    """The parent pairs breeding from ``generation`` draws (``terravolve select``).

    Args:
        layout: the run folder.
        generation: N, the generation to draw from, by its effective ranking.
        pairs: how many pairs; None: as many as breeding needs with ``elite`` elites.
        elite, seed, pressure: as for breed; None takes the defaults (resolve_breed_settings).
        measure: orders the genomes the user did not rank (ranking.generation_ranking).

    Returns:
        (first, second) id pairs; with the default seed and pairs, those breed draws.
    """
    ranking = generation_ranking(layout, generation, measure)
    settings = resolve_breed_settings(layout, generation, seed, elite, pressure)
    population = len(ranking.ids)
    n_pairs = pairs_needed(population, settings.elite) if pairs is None else pairs
    chosen, _ = draw_parents(population, n_pairs, settings.seed, settings.pressure)
    return [(ranking.ids[a], ranking.ids[b]) for a, b in chosen.tolist()]


def read_generation(layout: Layout, generation: int) -> list[Genome]:
    """A generation's genomes, sorted by id, checked to share their gene bounds.

    Raises:
        GenomeError: a bad file, or bounds differing from the first genome's.
    """
    files = layout.genome_files(generation)
    if not files:
        raise LayoutError(f"generation {generation} holds no genomes", layout.generation_dir(generation))
    genomes = [read_genome(path) for path in files]
    for path, genome in zip(files, genomes):
        if genome.generation != generation:
            raise GenomeError(f"genome of generation {genome.generation} in "
                              f"{layout.generation_dir(generation).name}", path)
        problem = bounds_mismatch(genomes[0], genome)
        if problem:
            raise GenomeError(f"its gene bounds differ from its generation's: {problem}", path)
    return genomes


def _selection_operation(pressure: float, ranks: tuple[int, int]) -> Operation:
    return Operation("selection", (("method", "linear-rank"), ("pressure", repr(float(pressure))),
                                   ("ranks", f"{ranks[0]},{ranks[1]}")))


def breed_genomes(ranked: Sequence[Genome], generation: int, seed: int, elite: int,
                  crossover_kind: str = DEFAULT_KIND, crossover_rate: float = DEFAULT_RATE,
                  mutation_rate: float | None = None,
                  pressure: float = DEFAULT_PRESSURE) -> list[Genome]:
    """The next generation from genomes ranked best first (no files; see breed).

    Args:
        ranked: the parents, best first.
        generation: the new generation's number.
        seed: seeds the one generator of every random choice (recorded in origins).
        elite: how many of the best are copied unchanged.
        crossover_kind: a key of crossover.CROSSOVERS.
        crossover_rate: probability a pair is crossed at all.
        mutation_rate: per-bit flip probability; None: one flip per child on average.
        pressure: the selection pressure in [1, 2].

    Returns:
        As many genomes as ``ranked``: elites first, then children, ids in order.
    """
    population = len(ranked)
    if population < 1:
        raise ValueError("no parents to breed from")
    if not 0 <= elite <= population:
        raise SettingsError(f"elite {elite} must lie between 0 and the population, {population}")
    elites = [parent.derive(genome_id(generation, i), parent.codes, Origin("elite", None, (parent.id,)))
              for i, parent in enumerate(ranked[:elite])]
    return elites + bred_children(ranked, generation, elite, population - elite, seed,
                                  crossover_kind, crossover_rate, mutation_rate, pressure)


def bred_children(ranked: Sequence[Genome], generation: int, first_index: int, count: int,
                  seed: int, crossover_kind: str = DEFAULT_KIND,
                  crossover_rate: float = DEFAULT_RATE, mutation_rate: float | None = None,
                  pressure: float = DEFAULT_PRESSURE) -> list[Genome]:
    """``count`` children of genomes ranked best first: parent pairs from the rank-based wheel,
    each pair crossed and both children mutated (breed_genomes' children; no files).

    Args:
        ranked: the parents, best first (any number from one).
        generation: the children's generation.
        first_index: the index of the first child's id (ids follow in order).
        count: how many children.
        seed, crossover_kind, crossover_rate, mutation_rate, pressure: as for breed_genomes.
    """
    pairs, rng = draw_parents(len(ranked), pairs_needed(count, 0), seed, pressure)
    rate = default_rate(int(ranked[0].evolved_mask().sum())) if mutation_rate is None else mutation_rate
    children: list[Genome] = []
    for first, second in pairs.tolist():
        a, b = ranked[first], ranked[second]
        index = first_index + len(children)
        ids = (genome_id(generation, index), genome_id(generation, index + 1))
        selection = _selection_operation(pressure, (first + 1, second + 1))
        crossed = cross_genomes(a, b, ids, rng, seed, crossover_kind, crossover_rate, (selection,))
        children += [mutate_genome(child, rng, rate) for child in crossed]
    # An odd number of places drops the last pair's second child (its draws still happened).
    return children[:count]


def plan_breeding(layout: Layout, generation: int, ranking: Ranking, settings: BreedSettings,
                  crossover_kind: str = DEFAULT_KIND, crossover_rate: float = DEFAULT_RATE,
                  mutation_rate: float | None = None, force: bool = False) -> list[Genome]:
    """Generation N+1 bred from generation N and its effective ranking, not written yet.

    Checks everything write_generation needs, so that only writing can fail after it.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        ranking: N's effective ranking (ranking.generation_ranking).
        settings: seed, elite and pressure (resolve_breed_settings).
        crossover_kind: a key of crossover.CROSSOVERS.
        crossover_rate: probability a pair is crossed at all.
        mutation_rate: per-bit flip probability; None: one flip per child on average.
        force: N+1 may be replaced (never one that was bred from).

    Returns:
        The new generation's genomes, in id order.

    Raises:
        LayoutError: N+1 exists (without force) or was bred from.
        RankingError: the ranking is not a ranking of generation N's genomes.
        GenomeError: a bad genome file, or gene bounds differing within N.
    """
    following = generation + 1
    if following > MAX_GENERATION:
        raise LayoutError(f"generation {generation} is the last one a run can have")
    target = layout.generation_dir(following)
    if target.exists() and not force:
        raise LayoutError(f"generation {following} exists already (pass --force to replace it)", target)
    if force and layout.generation_dir(following + 1).exists():
        raise LayoutError(f"generation {following + 1} was bred from it; it cannot be replaced", target)
    parents = {genome.id: genome for genome in read_generation(layout, generation)}
    if ranking.generation != generation or sorted(ranking.ids) != sorted(parents):
        raise RankingError(f"the ranking does not rank exactly the {len(parents)} genomes of "
                           f"generation {generation}", layout.decision_file(generation))
    return breed_genomes([parents[gid] for gid in ranking.ids], following, settings.seed,
                         settings.elite, crossover_kind, crossover_rate, mutation_rate,
                         settings.pressure)


def write_generation(layout: Layout, generation: int, genomes: Sequence[Genome],
                     force: bool = False) -> None:
    """Write ``genomes/gen-N/`` at once (staged, then moved in place; ``force`` replaces it)."""
    with atomic.staged_dir(layout.generation_dir(generation), replace=force) as folder:
        for genome in genomes:
            write_genome(genome, folder)


def breed(layout: Layout, generation: int, ranking: Ranking, seed: int | None = None,
          elite: int | None = None, crossover_kind: str = DEFAULT_KIND,
          crossover_rate: float = DEFAULT_RATE, mutation_rate: float | None = None,
          pressure: float | None = None, force: bool = False) -> list[Genome]:
    """Write ``genomes/gen-(N+1)/`` bred from generation N and the given ranking.

    Writes genomes only; evolve.breed_next ranks N from its files, records the
    ranking in ``renders/gen-N/ranking.tsv`` and breeds.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        ranking: N's effective ranking (ranking.generation_ranking).
        seed: seeds every random choice; None derives it from the run's seed and N.
        elite: the K best copied unchanged; None takes the run's setting, else 1.
        crossover_kind: a key of crossover.CROSSOVERS.
        crossover_rate: probability a pair is crossed at all.
        mutation_rate: per-bit flip probability; None: one flip per child on average.
        pressure: the selection pressure in [1, 2]; None: selection.DEFAULT_PRESSURE.
        force: replace an existing generation N+1 (never one that was bred from).

    Returns:
        The new generation's genomes, in id order.

    Raises:
        As plan_breeding.
    """
    settings = resolve_breed_settings(layout, generation, seed, elite, pressure)
    offspring = plan_breeding(layout, generation, ranking, settings, crossover_kind,
                              crossover_rate, mutation_rate, force)
    write_generation(layout, generation + 1, offspring, force)
    return offspring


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
    try:
        for operation in origin.operations:
            if operation.name == "crossover":
                codes = apply_swap(codes, other, recorded_swap(operation, child.evolved_mask()))
            elif operation.name == "mutation":
                codes = apply_flips(codes, parse_flips(operation.param("bits") or "", child.gene_names))
    except ValueError as exc:
        raise GenomeError(f"{child.id}: origin cannot be replayed: {exc}") from None
    return codes


# -- single-file operators (terravolve crossover, terravolve mutate) ---------------------------------

def fresh_seed() -> int:
    """A seed for a command not given one (recorded, so its result can be redone)."""
    return secrets.randbits(32)


def next_free_ids(folder: Path, generation: int, count: int) -> list[str]:
    """``count`` ids of a generation after the highest index already in ``folder``."""
    ids = [parse_genome_id(p.stem) for p in genome_files_in(folder) if is_genome_id(p.stem)]
    taken = [index for number, index in ids if number == generation]
    start = max(taken) + 1 if taken else 0
    return [genome_id(generation, start + i) for i in range(count)]


def _write_new(genomes: Sequence[Genome], folder: Path, inputs: Sequence[Path], force: bool) -> list[Path]:
    """Write genomes to ``folder``, never over an input, over other files only with force."""
    targets = [genome_file_in(folder, g.id) for g in genomes]
    resolved_inputs = {p.resolve() for p in inputs}
    for path in targets:
        if path.resolve() in resolved_inputs:
            raise LayoutError("would overwrite its own input; write to another folder or give new ids", path)
        if path.exists() and not force:
            raise LayoutError("exists already (pass --force to replace it)", path)
    return [write_genome(g, folder) for g in genomes]


def cross_files(first: Path, second: Path, out: Path, seed: int | None = None,
                kind: str = DEFAULT_KIND, rate: float = DEFAULT_RATE,
                ids: tuple[str, str] | None = None, force: bool = False) -> list[Path]:
    """Cross two genome files into two children written to ``out``.

    The children belong to the generation after the later parent's; their ids
    default to the next free ones of that generation in ``out``.

    Returns:
        The two children's paths.
    """
    a, b = read_genome(first), read_genome(second)
    problem = bounds_mismatch(a, b)
    if problem:
        raise GenomeError(f"cannot cross it with {first.name}: {problem}", second)
    if ids is None:
        following = max(a.generation, b.generation) + 1
        free = next_free_ids(out, following, 2)
        ids = (free[0], free[1])
    for gid in ids:
        parse_genome_id(gid)
    if ids[0] == ids[1]:
        raise GenomeError(f"the two children need two ids, not {ids[0]} twice")
    seed = fresh_seed() if seed is None else seed
    children = cross_genomes(a, b, ids, np.random.default_rng(seed), seed, kind, rate)
    return _write_new(children, out, (first, second), force)


def mutate_file(source: Path, out: Path, seed: int | None = None, rate: float | None = None,
                gid: str | None = None, force: bool = False) -> Path:
    """Mutate one genome file into ``out`` (same id unless ``gid``).

    Returns:
        The mutated genome's path.
    """
    genome = read_genome(source)
    if gid is not None:
        parse_genome_id(gid)
    seed = fresh_seed() if seed is None else seed
    mutated = mutate_genome(genome, np.random.default_rng(seed), rate, gid, seed)
    return _write_new([mutated], out, (source,), force)[0]
