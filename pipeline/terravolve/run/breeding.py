"""Breeding a run's generations, as files: ``genomes/gen-N`` and its effective ranking give
``genomes/gen-(N+1)`` (the genomes themselves are bred by the pure terravolve.ga.breed).

The default seed derives from the run's seed and the generation number; every default
(seed, elite, pressure) is resolved by resolve_breed_settings. breed records the ranking
bred from in ``renders/gen-N/ranking.tsv`` between plan_breeding and write_generation.

Also here: the single-file operators behind ``terravolve crossover`` and ``terravolve mutate``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from terravolve.core import atomic
from terravolve.core.errors import GenomeError, LayoutError, RankingError
from terravolve.core.paths import (
    MAX_GENERATION,
    Layout,
    genome_file_in,
    genome_files_in,
    genome_id,
    is_genome_id,
    parse_genome_id,
)
from terravolve.ga.breed import (
    DEFAULT_ELITE,
    BreedSettings,
    breed_genomes,
    derive_seed,
    draw_parents,
    fresh_seed,
    pairs_needed,
)
from terravolve.ga.crossover import DEFAULT_KIND, DEFAULT_RATE, bounds_mismatch, cross_genomes
from terravolve.ga.diversity import DEFAULT_THRESHOLD
from terravolve.ga.mutation import mutate_genome
from terravolve.ga.selection import DEFAULT_PRESSURE
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.rank.ranking import Ranking, generation_ranking, write_bred_ranking
from terravolve.rank.taste import taste_learner
from terravolve.run.locks import read_locks
from terravolve.run.settings import has_settings, read_settings


def default_seed(layout: Layout, generation: int) -> int:
    """The seed breeding from ``generation`` uses unless told otherwise."""
    return derive_seed(read_settings(layout).seed, generation)


def default_elite(layout: Layout) -> int:
    """The run's elite count (genomes/run.toml, from the profile), else DEFAULT_ELITE."""
    if has_settings(layout):
        elite = read_settings(layout).elite
        if elite is not None:
            return int(elite)
    return DEFAULT_ELITE


def diversity_threshold(layout: Layout, *, guard: bool | None = None, autopilot: bool = False) -> float | None:
    """The diversity guard's threshold for a breeding, None when the guard is off.

    ``guard`` (a command's --diversity-guard / --no-diversity-guard) decides when given; else
    the run's ``diversity_guard`` setting; else the guard is on for the autopilot and off
    for the person's breeding. The threshold is the run's ``diversity_threshold``, else
    ga.diversity.DEFAULT_THRESHOLD.
    """
    settings = read_settings(layout) if has_settings(layout) else None
    if guard is None:
        guard = settings.diversity_guard if settings is not None and settings.diversity_guard is not None \
            else autopilot
    if not guard:
        return None
    if settings is not None and settings.diversity_threshold is not None:
        return settings.diversity_threshold
    return DEFAULT_THRESHOLD


def resolve_breed_settings(layout: Layout, generation: int, *, seed: int | None = None,
                           elite: int | None = None, pressure: float | None = None,
                           crossover_kind: str = DEFAULT_KIND, crossover_rate: float = DEFAULT_RATE,
                           mutation_rate: float | None = None, guard: bool | None = None,
                           autopilot: bool = False) -> BreedSettings:
    """The settings breeding from ``generation`` uses: those given, the run's defaults for the rest.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        seed: None derives it from the run's seed and N (default_seed).
        elite: None takes the run's setting, else DEFAULT_ELITE (default_elite).
        pressure: None is selection.DEFAULT_PRESSURE.
        crossover_kind, crossover_rate, mutation_rate: as ga.breed.BreedSettings.
        guard, autopilot: whether the diversity guard is on (diversity_threshold).

    The genes locked in ``genomes/locks.toml`` (run.locks) are copied unchanged.
    """
    return BreedSettings(default_seed(layout, generation) if seed is None else seed,
                         default_elite(layout) if elite is None else elite,
                         DEFAULT_PRESSURE if pressure is None else pressure,
                         crossover_kind, crossover_rate, mutation_rate, read_locks(layout),
                         diversity_threshold(layout, guard=guard, autopilot=autopilot))


def select_parents(layout: Layout, generation: int, *, pairs: int | None = None,
                   elite: int | None = None, seed: int | None = None,
                   pressure: float | None = None, measure: str | None = None) -> list[tuple[str, str]]:
    """The parent pairs breeding from ``generation`` draws (``terravolve select``).

    Args:
        layout: the run folder.
        generation: N, the generation to draw from, by its effective ranking.
        pairs: how many pairs; None: as many as breeding needs with ``elite`` elites.
        elite, seed, pressure: as for breed; None takes the defaults (resolve_breed_settings).
        measure: orders the genomes the person did not rank (ranking.generation_ranking).

    Returns:
        (first, second) id pairs; with the default seed and pairs, those breed draws.
    """
    ranking = generation_ranking(layout, generation, measure, learner=taste_learner(layout, generation))
    settings = resolve_breed_settings(layout, generation, seed=seed, elite=elite, pressure=pressure)
    population = len(ranking.ids)
    n_pairs = pairs_needed(population, settings.elite) if pairs is None else pairs
    chosen, _ = draw_parents(population, n_pairs, settings.seed, pressure=settings.pressure)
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
    for path, genome in zip(files, genomes, strict=True):
        if genome.generation != generation:
            raise GenomeError(f"genome of generation {genome.generation} in "
                              f"{layout.generation_dir(generation).name}", path)
        problem = bounds_mismatch(genomes[0], genome)
        if problem:
            raise GenomeError(f"its gene bounds differ from its generation's: {problem}", path)
    return genomes


def plan_breeding(layout: Layout, generation: int, ranking: Ranking, settings: BreedSettings, *,
                  force: bool = False) -> list[Genome]:
    """Generation N+1 bred from generation N and its effective ranking, not written yet.

    Checks everything write_generation needs, so that only writing can fail after it.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        ranking: N's effective ranking (ranking.generation_ranking).
        settings: seed, elite, pressure, crossover and mutation (resolve_breed_settings).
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
                           f"generation {generation}", layout.bred_ranking_file(generation))
    return breed_genomes([parents[gid] for gid in ranking.ids], following, settings)


def write_generation(layout: Layout, generation: int, genomes: Sequence[Genome], *,
                     force: bool = False) -> None:
    """Write ``genomes/gen-N/`` at once (staged, then moved in place; ``force`` replaces it)."""
    with atomic.staged_dir(layout.generation_dir(generation), replace=force) as folder:
        for genome in genomes:
            write_genome(genome, folder)


def breed(layout: Layout, generation: int, ranking: Ranking, settings: BreedSettings, *,
          force: bool = False, record: bool = False) -> list[Genome]:
    """Write ``genomes/gen-(N+1)/`` bred from generation N and the given ranking.

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        ranking: N's effective ranking (ranking.generation_ranking).
        settings: seed, elite, pressure, crossover and mutation (resolve_breed_settings).
        force: replace an existing generation N+1 (never one that was bred from).
        record: also record the ranking in ``renders/gen-N/ranking.tsv``, once N+1 is bred
            and checked, just before its files are written (autopilot.breed_next does).

    Returns:
        The new generation's genomes, in id order.

    Raises:
        As plan_breeding.
    """
    offspring = plan_breeding(layout, generation, ranking, settings, force=force)
    if record:
        write_bred_ranking(layout, generation, ranking)
    write_generation(layout, generation + 1, offspring, force=force)
    return offspring


# -- single-file operators (terravolve crossover, terravolve mutate) ---------------------------------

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


def cross_files(first: Path, second: Path, out: Path, *, seed: int | None = None,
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
    children = cross_genomes(a, b, ids, np.random.default_rng(seed), seed, kind=kind, rate=rate)
    return _write_new(children, out, (first, second), force)


def mutate_file(source: Path, out: Path, *, seed: int | None = None, rate: float | None = None,
                gid: str | None = None, force: bool = False) -> Path:
    """Mutate one genome file into ``out`` (same id unless ``gid``).

    Returns:
        The mutated genome's path.
    """
    genome = read_genome(source)
    if gid is not None:
        parse_genome_id(gid)
    seed = fresh_seed() if seed is None else seed
    mutated = mutate_genome(genome, np.random.default_rng(seed), rate=rate, gid=gid, seed=seed)
    return _write_new([mutated], out, (source,), force)[0]
