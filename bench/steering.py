"""Steering towards a landscape the person has in mind: ranks only against ranks plus the levers
(more like this, a sweep, gene locks), and the diversity per generation with and without the
diversity guard. Prints figures; asserts nothing.

The simulated person wants one target landscape, a random genome of the landscape profile
(seeded). They judge a genome by its gene distance to the target (ga.diversity: the mean
difference of the normalised gene values, 0..1; a random genome lies about 0.33 from it),
with a little noise (normal, sd 0.005: a person is not exact); the picture is the genome's,
so this stands in for a picture distance at no render cost. The target counts as reached
when some genome of a generation lies within REACHED (0.06) of it. Each generation:

- ranks only: the person ranks their 3 best; the other 13 follow in random order (the
  measure's hint knows nothing of the target); the next generation is bred from that
  ranking (elite 1, the run's crossover and mutation), as ``terravolve next`` does.
- ranks only with the diversity guard on (as the autopilot breeds).
- ranks + more like this: the same ranking, and 7 children of the person's best at strength
  0.1 (ga.steering.children_of) take the place of 7 bred children.
- ranks + sweep and lock: the person sweeps one gene of their best (a row of 8 evenly
  spaced codes, ga.steering.sweep; the genes in turn, one a generation; 8 more pictures to
  look at), picks the best of the row into the next generation and locks that gene (the
  locks hold in every breeding after: BreedSettings.locked).
- ranks + all three: both. The next generation is always 16: the elite and bred children,
  the children of the best, the sweep's pick.

Run: ``.venv/bin/python bench/steering.py [--seeds 8] [--generations 40]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from terravolve.core.paths import genome_id
from terravolve.ga.breed import BreedSettings, breed_genomes
from terravolve.ga.diversity import DEFAULT_THRESHOLD, gene_distance, gene_diversity
from terravolve.ga.steering import children_of, sweep
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile

POPULATION = 16
TOP = 3
REACHED = 0.1
NOISE = 0.005
SWEEP_STEPS = 8
CHILDREN = 7
STRENGTH = 0.1


@dataclass
class Trace:
    """One simulated run: generations until the target was reached (None: not within the cap),
    pictures looked at until then, and the best distance and diversity per generation."""

    reached: int | None
    pictures: int | None
    best: list[float]
    diversity: list[float]


def _renumbered(genomes: Sequence[Genome], generation: int) -> list[Genome]:
    return [g.derive(genome_id(generation, i), g.codes, g.origin) for i, g in enumerate(genomes)]


def person_order(genomes: Sequence[Genome], target: Genome, rng: np.random.Generator) -> list[Genome]:
    """The person's ranking: their 3 best by (noisy) distance to the target, then the rest at random."""
    judged = [gene_distance(g, target) + rng.normal(0.0, NOISE) for g in genomes]
    order = [genomes[i] for i in np.argsort(judged)]
    rest = list(order[TOP:])
    rng.shuffle(rest)
    return order[:TOP] + rest


CHILDREN_LEVER, SWEEP_LEVER = "children", "sweep"


def simulate(seed: int, generations: int, *, levers: frozenset[str] = frozenset(), guard: bool = False,
             stop: bool = True) -> Trace:
    profile = load_profile("landscape")
    target = random_genomes(profile, 0, 1, seed + 10_000)[0]
    population = random_genomes(profile, 0, POPULATION, seed)
    rng = np.random.default_rng(seed)
    locked: list[str] = []
    evolved = [s.name for s in profile.specs if not s.static]
    best: list[float] = []
    diversity: list[float] = []
    reached: int | None = None
    pictures = 0
    for generation in range(generations + 1):
        distances = [gene_distance(g, target) for g in population]
        best.append(min(distances))
        diversity.append(gene_diversity(population) or 0.0)
        pictures += POPULATION
        if reached is None and min(distances) <= REACHED:
            reached = generation
            if stop:
                break
        ranked = person_order(population, target, rng)
        settings = BreedSettings(seed=int(rng.integers(2**32)), elite=1, locked=tuple(locked),
                                 diversity_threshold=DEFAULT_THRESHOLD if guard else None)
        bred = breed_genomes(ranked, generation + 1, settings)
        if not levers:
            population = bred
            continue
        favourite = ranked[0]
        free = [g for g in evolved if g not in locked]
        extra: list[Genome] = []
        if free and SWEEP_LEVER in levers:
            gene = free[generation % len(free)]
            row = sweep(favourite, gene, generation + 1, SWEEP_STEPS, locked=locked)
            pictures += SWEEP_STEPS
            extra.append(min(row, key=lambda g: gene_distance(g, target) + rng.normal(0.0, NOISE)))
            locked.append(gene)
        children = children_of(favourite, generation + 1, CHILDREN, rng, strength=STRENGTH, locked=locked,
                               seed=None) if len(locked) < len(evolved) and CHILDREN_LEVER in levers else []
        population = _renumbered([*bred[:POPULATION - len(children) - len(extra)], *children, *extra],
                                 generation + 1)
    return Trace(reached, pictures if reached is not None else None, best, diversity)


def _summary(name: str, traces: Sequence[Trace], cap: int) -> None:
    reached = [t.reached for t in traces if t.reached is not None]
    pictures = [t.pictures for t in traces if t.pictures is not None]
    per_seed = " ".join("-" if t.reached is None else str(t.reached) for t in traces)
    median = statistics.median(reached) if len(reached) == len(traces) else None
    print(f"  {name:<24} reached {len(reached)}/{len(traces)} within {cap}; generations per seed: {per_seed}; "
          f"median {median if median is not None else '-'}"
          + (f", pictures looked at median {statistics.median(pictures):.0f}" if pictures else ""))


def _column(traces: Sequence[Trace], attribute: Callable[[Trace], list[float]], generation: int) -> str:
    values = [attribute(t)[generation] for t in traces if generation < len(attribute(t))]
    return f"{statistics.mean(values):.3f}" if values else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--generations", type=int, default=40)
    args = parser.parse_args()
    print(f"load before: {os.getloadavg()[0]:.2f} (1-minute average)")
    start = time.perf_counter()
    seeds = list(range(1, args.seeds + 1))
    runs = {
        "ranks only": [simulate(s, args.generations) for s in seeds],
        "ranks only, guard on": [simulate(s, args.generations, guard=True) for s in seeds],
        "ranks + more like this": [simulate(s, args.generations, levers=frozenset({CHILDREN_LEVER}))
                                   for s in seeds],
        "ranks + sweep and lock": [simulate(s, args.generations, levers=frozenset({SWEEP_LEVER})) for s in seeds],
        "ranks + all three": [simulate(s, args.generations, levers=frozenset({CHILDREN_LEVER, SWEEP_LEVER}))
                              for s in seeds],
    }
    print(f"target: a random landscape genome; reached: a genome within gene distance {REACHED} of it "
          f"(a random genome: ~0.33); {len(seeds)} seeds, at most {args.generations} generations")
    for name, traces in runs.items():
        _summary(name, traces, args.generations)
    # the diversity with and without the guard, when the target is never reached (a long run)
    long_runs = {guard: [simulate(s, 30, guard=guard, stop=False) for s in seeds]
                 for guard in (False, True)}
    print(f"gene diversity per generation, ranks only, 30 generations (mean over {len(seeds)} seeds; "
          f"guard threshold {DEFAULT_THRESHOLD}):")
    print("  gen  guard off      guard on       best distance off / on")
    longest = max(len(t.diversity) for ts in long_runs.values() for t in ts)
    for generation in (0, 1, 2, 3, 5, 8, 10, 13, 16, 20, 25, 30):
        if generation >= longest:
            break
        off, on = long_runs[False], long_runs[True]
        print(f"  {generation:>3}  {_column(off, lambda t: t.diversity, generation):<13}  "
              f"{_column(on, lambda t: t.diversity, generation):<13}  "
              f"{_column(off, lambda t: t.best, generation)} / {_column(on, lambda t: t.best, generation)}")
    print(f"{time.perf_counter() - start:.1f} s; load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
