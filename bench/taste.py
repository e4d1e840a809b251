"""Does the taste model learn a person, and does the autopilot on taste serve them better than gcf
or chance? A simulated person with a hidden utility; real renders (tiny), real scores. Prints
figures; asserts nothing.

The hidden utility of a picture (the person's, which the model never sees):

    u = 0.3 * water_level + 0.3 * (1 - sun_elevation) + 0.2 * grass_saturation
        + 0.2 * min(colourfulness / 60, 1)

with each gene as its normalised code (0..1) and colourfulness the picture's raw Hasler-
Süsstrunk value (score.measures; a landscape draft measures about 20..60). The person ranks
the top 3 of each generation by u (no noise) for generations 0..3 (the rest follow gcf's
order, the usual hint), and those four generations breed on (``terravolve next``). Then:

- Kendall's tau between u and the taste model's values (rank.taste, fitted on generations
  0..3) on unseen generations: generation 4 (bred from the person's 3) and the six
  generations the random-selection run makes (pictures the model never learned from);
- from generation 4, three copies of the run, each 6 generations of the autopilot (the
  diversity guard on, as evolve's default): on taste, on gcf, and on random selection (a
  random ranking each generation); the mean and the best u of the last generation.

Over 3 seeds (the run's seed, landscape profile, 16 genomes, 40x30 draft renders).
Run: ``nice .venv/bin/python bench/taste.py [--seeds 3] [--size 40x30]`` (some 20 minutes at a
load of 30; about 5 on a quiet machine).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import kendalltau

from terravolve.core.paths import Layout
from terravolve.model.genome_xml import read_genome
from terravolve.rank.ranking import write_person_ranking
from terravolve.rank.taste import generation_features, taste_model
from terravolve.render.settings import RenderSettings
from terravolve.run.autopilot import breed_next, evolve, render_and_score
from terravolve.run.breeding import resolve_breed_settings
from terravolve.run.settings import init_run
from terravolve.score.scores import read_scores

PERSON_GENERATIONS = 4
AUTOPILOT_GENERATIONS = 6
TOP = 3


def quiet(_: str) -> None:
    return None


def utilities(layout: Layout, generation: int) -> dict[str, float]:
    """The hidden utility of every picture of a generation (scored: colourfulness from scores.tsv)."""
    table = read_scores(layout, generation)
    assert table is not None, f"generation {generation} is not scored"
    values = {}
    for gid in layout.genome_ids(generation):
        genome = read_genome(layout.genome_file(gid))
        gene = {name: genome.code(name) / 255.0 for name in ("water_level", "sun_elevation", "grass_saturation")}
        colour = min(table.raw_of(gid, "colourfulness") / 60.0, 1.0)
        values[gid] = (0.3 * gene["water_level"] + 0.3 * (1 - gene["sun_elevation"])
                       + 0.2 * gene["grass_saturation"] + 0.2 * colour)
    return values


def taste_tau(layout: Layout, generation: int) -> float:
    """Kendall's tau between the hidden utility and the taste model's values over a generation."""
    model = taste_model(layout)
    features = generation_features(layout, generation)
    predicted = model.utilities(features)
    hidden = utilities(layout, generation)
    return float(kendalltau([hidden[g] for g in features.ids], predicted).statistic)


def person_phase(layout: Layout, render: RenderSettings) -> None:
    """Generations 0..3 ranked by the person (top 3 by u), each bred on; 4 rendered and scored."""
    for generation in range(PERSON_GENERATIONS):
        render_and_score(layout, generation, "gcf", render, False, quiet)
        hidden = utilities(layout, generation)
        top = sorted(hidden, key=lambda g: -hidden[g])[:TOP]
        write_person_ranking(layout, generation, top, "gcf")
        breed_next(layout, generation, measure="gcf", require_person=True)
    render_and_score(layout, PERSON_GENERATIONS, "gcf", render, False, quiet)


def random_selection(layout: Layout, generations: int, render: RenderSettings, seed: int) -> list[int]:
    """The autopilot's loop with a random ranking each generation; returns the generations made."""
    rng = np.random.default_rng(seed)
    start = layout.latest_generation()
    for generation in range(start, start + generations):
        ids = list(layout.genome_ids(generation))
        rng.shuffle(ids)
        write_person_ranking(layout, generation, ids)
        breed_next(layout, generation, settings=resolve_breed_settings(layout, generation, autopilot=True))
        render_and_score(layout, generation + 1, "gcf", render, False, quiet)
    return list(range(start + 1, start + generations + 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--size", default="40x30")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    render = RenderSettings(size=(width, height), quality="draft", jobs=2)
    print(f"load before: {os.getloadavg()[0]:.2f} (1-minute average)")
    start = time.perf_counter()
    results: dict[str, list[tuple[float, float]]] = {"taste": [], "gcf": [], "random": []}
    taus_next: list[float] = []
    taus_unseen: list[float] = []
    with tempfile.TemporaryDirectory() as folder:
        for seed in range(1, args.seeds + 1):
            base = Path(folder) / f"seed{seed}"
            layout, _, _ = init_run(base / "person", "landscape", 16, seed)
            person_phase(layout, render)
            taus_next.append(taste_tau(layout, PERSON_GENERATIONS))
            for mode in results:
                copy = base / mode
                shutil.copytree(layout.root, copy)
                run = Layout(copy)
                if mode == "random":
                    made = random_selection(run, AUTOPILOT_GENERATIONS, render, seed)
                    # the model (fitted on 0..3 of the person's run) on pictures it never learned from
                    model_run = layout
                    for generation in made:
                        shutil.copytree(run.generation_dir(generation), model_run.generation_dir(generation))
                        shutil.copytree(run.render_dir(generation), model_run.render_dir(generation))
                        for ranking in (model_run.person_ranking_file(generation),
                                        model_run.bred_ranking_file(generation)):
                            ranking.unlink(missing_ok=True)  # unranked: the model keeps its 4 generations
                        taus_unseen.append(taste_tau(model_run, generation))
                else:
                    evolve(run, AUTOPILOT_GENERATIONS, mode, render, progress=False)
                last = run.latest_generation()
                hidden = utilities(run, last)
                results[mode].append((statistics.mean(hidden.values()), max(hidden.values())))
            line = ", ".join(f"{m} mean {r[-1][0]:.3f} best {r[-1][1]:.3f}" for m, r in results.items())
            print(f"seed {seed}: taste tau on generation 4 {taus_next[-1]:+.2f}; after {AUTOPILOT_GENERATIONS} "
                  f"autopilot generations, hidden utility: {line}")
    print(f"taste model's Kendall tau with the hidden utility on unseen generations: generation 4 "
          f"{statistics.mean(taus_next):+.2f} (mean of {len(taus_next)} seeds); the random run's "
          f"{len(taus_unseen)} generations {statistics.mean(taus_unseen):+.2f} "
          f"(min {min(taus_unseen):+.2f}, max {max(taus_unseen):+.2f})")
    for mode, values in results.items():
        print(f"  autopilot on {mode:<6}: hidden utility of the last generation, mean "
              f"{statistics.mean(v[0] for v in values):.3f}, best {statistics.mean(v[1] for v in values):.3f} "
              f"(mean over {len(values)} seeds)")
    print(f"{time.perf_counter() - start:.0f} s; load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
