"""Helpers of the taste tests: generations of noise pictures, and a simulated person who ranks
the pictures by one gene."""

from __future__ import annotations

import numpy as np

from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.genome_xml import write_genome
from terravolve.model.profile import load_profile
from terravolve.rank.ranking import write_person_ranking
from terravolve.rank.taste import generation_features
from terravolve.score.scores import score_generation

#: The genomes of each generation of the taste tests.
POPULATION = 10
#: The gene the simulated person likes high.
LIKED = "water_level"


def noise_generation(layout: Layout, generation: int) -> list[str]:
    """Genomes of one generation, and a picture each whose texture does not follow the liked gene."""
    profile = load_profile("experiment1")
    genomes = random_genomes(profile, generation, POPULATION, seed=100 + generation)
    folder = layout.render_dir(generation)
    folder.mkdir(parents=True, exist_ok=True)
    layout.generation_dir(generation).mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(generation)
    for genome in genomes:
        write_genome(genome, layout.generation_dir(generation))
        write_png(layout.picture_file(genome.id), rng.integers(0, 256, (12, 16), dtype=np.uint8))
    score_generation(layout, generation, "gcf", jobs=1)
    return [g.id for g in genomes]


def person_ranks(layout: Layout, generation: int, top: int = 4) -> list[str]:
    """Rank the pictures whose liked gene is highest, best first (what the simulated person does)."""
    features = generation_features(layout, generation)
    column = features.names.index(f"gene:{LIKED}")
    order = [features.ids[i] for i in np.argsort(-features.matrix[:, column], kind="stable")][:top]
    write_person_ranking(layout, generation, order)
    return order
