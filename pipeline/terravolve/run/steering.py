"""The person's steering levers on a run's files: the generations that children of one genome, a chosen pair's children and a one-gene sweep make.

Each lever writes a generation of its own after the latest one (``genomes/gen-(L+1)/``), made
of its results only: N children, N children of the pair, or the N codes of a sweep in code
order (one row). The generation it came from is left as it was (not bred from: no
ranking.tsv), and the new one is rendered, ranked and bred on as any other. A pick (``pick``; a
sweep's row, say) is ranked first in its generation and the next one is bred from it with one
elite at least, so the pick is a genome of the next generation and the rest vary around it. The genomes may
come from any generation of the run; the results' origins name them. The seeds derive from the
run's seed and the new generation's number (STEER_STREAM), unless given, and are recorded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from terravolve.core.errors import GenomeError, LayoutError, SettingsError
from terravolve.core.paths import MAX_GENERATION, Layout
from terravolve.ga.breed import derive_seed
from terravolve.ga.steering import (
    DEFAULT_COUNT,
    DEFAULT_MIX,
    DEFAULT_STEPS,
    DEFAULT_STRENGTH,
    children_of,
    cross_pair,
    sweep,
)
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.rank.favourites import genome_ids_of
from terravolve.run.breeding import write_generation
from terravolve.run.locks import read_locks, run_genome
from terravolve.run.settings import read_settings

#: Distinguishes the levers' seeds from the run's other uses of its seed.
STEER_STREAM = 9
#: Results of one lever at most (a generation's files stay a handful of megabytes).
MAX_COUNT = 256


@dataclass(frozen=True)
class Steered:
    """What a lever wrote: the new generation, its genomes, and the seed they were drawn with."""

    generation: int
    genomes: tuple[Genome, ...]
    seed: int | None


# -- the levers' generations -------------------------------------------------------------------

def next_number(layout: Layout) -> int:
    """The generation a lever writes: the one after the latest."""
    number = layout.latest_generation() + 1
    if number > MAX_GENERATION:
        raise LayoutError(f"generation {number - 1} is the last one a run can have")
    return number


def chosen_genome(layout: Layout, name: str) -> Genome:
    """The genome an argument names (an id or a picture name) in any generation of this run.

    Raises:
        GenomeError: no such genome in this run (exit 3).
    """
    gid = genome_ids_of(layout, [name])[0]
    return read_genome(layout.genome_file(gid))


def steer_seed(layout: Layout, generation: int, seed: int | None) -> int:
    return derive_seed(read_settings(layout).seed, generation, STEER_STREAM) if seed is None else seed


def _check_count(count: int) -> None:
    if not 1 <= count <= MAX_COUNT:
        raise SettingsError(f"a count of {count}: give 1 to {MAX_COUNT}")


def more_like(layout: Layout, name: str, *, count: int = DEFAULT_COUNT, strength: float = DEFAULT_STRENGTH,
              seed: int | None = None) -> Steered:
    """Write the next generation: ``count`` children of one genome, by mutation only (ga.steering.children_of).


    Raises:
        GenomeError: no such genome; every gene locked (exit 3).
        SettingsError: a count or strength out of range (exit 3).
    """
    _check_count(count)
    if not 0.0 < strength <= 1.0:
        raise SettingsError(f"a strength of {strength:g}: give more than 0, at most 1")
    parent = chosen_genome(layout, name)
    number = next_number(layout)
    used = steer_seed(layout, number, seed)
    genomes = children_of(parent, number, count, np.random.default_rng(used), strength=strength,
                          locked=read_locks(layout), seed=used)
    write_generation(layout, number, genomes)
    return Steered(number, tuple(genomes), used)


def cross_chosen(layout: Layout, first: str, second: str, *, count: int = DEFAULT_COUNT, mix: float = DEFAULT_MIX,
                 mutation_rate: float | None = None, seed: int | None = None) -> Steered:
    """Write the next generation: ``count`` children of a chosen pair (ga.steering.cross_pair).

    Raises:
        GenomeError: no such genome, the same one twice, genes that differ, every gene locked (exit 3).
        SettingsError: a count or mix out of range (exit 3).
    """
    _check_count(count)
    if not 0.0 <= mix <= 1.0:
        raise SettingsError(f"a mix of {mix:g}: give 0 (all A) to 1 (all B)")
    a, b = chosen_genome(layout, first), chosen_genome(layout, second)
    if a.id == b.id:
        raise GenomeError(f"a pair needs two genomes, not {a.id} twice (for children of one: terravolve children)")
    number = next_number(layout)
    used = steer_seed(layout, number, seed)
    genomes = cross_pair(a, b, number, count, np.random.default_rng(used), mix=mix, mutation_rate=mutation_rate,
                         locked=read_locks(layout), seed=used)
    write_generation(layout, number, genomes)
    return Steered(number, tuple(genomes), used)


def sweep_gene(layout: Layout, name: str, gene: str, *, steps: int = DEFAULT_STEPS) -> Steered:
    """Write the next generation: one genome with ``gene`` at ``steps`` evenly spaced codes (ga.steering.sweep).

    Raises:
        GenomeError: no such genome; an unknown, static or locked gene (exit 3).
        SettingsError: steps out of range (exit 3).
    """
    genome = chosen_genome(layout, name)
    try:
        genomes = sweep(genome, gene, next_number(layout), steps, locked=read_locks(layout))
    except ValueError as exc:
        raise SettingsError(str(exc)) from None
    write_generation(layout, genomes[0].generation, genomes)
    return Steered(genomes[0].generation, tuple(genomes), None)


def swept_gene(genome: Genome) -> str | None:
    """The gene a sweep's genome varies (None: not a sweep's)."""
    for operation in genome.origin.operations:
        if operation.name == "mutation" and operation.param("kind") == "sweep":
            return operation.param("gene")
    return None


def open_share_code(layout: Layout, code: str) -> Steered:
    """Write the next generation: the one genome a share code holds (the studio's paste box).

    Raises:
        GenomeError: a code that does not check, or of another profile than the run's (exit 3).
    """
    from terravolve.core.paths import genome_id
    from terravolve.model.sharecode import genome_from_share_code

    number = next_number(layout)
    genome = genome_from_share_code(code, genome_id(number, 0), layout.root)
    profile = read_settings(layout).profile
    if genome.profile != profile or genome.gene_names != run_genome(layout).gene_names:
        raise GenomeError(f"the code holds a genome of profile {genome.profile}, not of this run's {profile}: "
                          "start a run of it with `terravolve init --from-code CODE`")
    write_generation(layout, number, [genome])
    return Steered(number, (genome,), None)


def pick(layout: Layout, name: str) -> Steered:
    """Pick one genome of a generation (a sweep's, say): rank it first there (``ranking.txt``) and
    breed the next generation from it, keeping it: the run's elites, one at least, so the pick
    is a genome of the next generation (``g(N+1)-00``) whatever the run's elite setting.

    Raises:
        GenomeError: no such genome (exit 3).
        LayoutError: the next generation exists already (the generation was bred from).
    """
    from terravolve.core.paths import parse_genome_id
    from terravolve.rank.ranking import write_person_ranking
    from terravolve.run.autopilot import breed_next
    from terravolve.run.breeding import default_elite, resolve_breed_settings

    gid = genome_ids_of(layout, [name])[0]
    generation, _ = parse_genome_id(gid)
    if layout.generation_dir(generation + 1).exists():
        raise LayoutError(f"generation {generation + 1} exists already: generation {generation} was bred from",
                          layout.generation_dir(generation + 1))
    write_person_ranking(layout, generation, [gid])
    settings = resolve_breed_settings(layout, generation, elite=max(1, default_elite(layout)))
    bred = breed_next(layout, generation, settings=settings)
    return Steered(generation + 1, bred.genomes, settings.seed)
