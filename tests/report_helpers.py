"""Shared set-up of the report tests: small runs with synthetic pictures painted from the genes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.evolve import breed_next
from terravolve.genome import Genome
from terravolve.genome_xml import read_genome
from terravolve.paths import Layout
from terravolve.ranking import write_user_ranking
from terravolve.run import init_run
from terravolve.scores import score_generation

SIZE = (64, 48)  # width, height: small, so a run of a few generations takes well under a second


def landscape(genome: Genome, size: tuple[int, int] = SIZE) -> npt.NDArray[np.uint8]:
    """A picture that follows the genes: sky above a horizon at the water level, noisy ground.

    Children of similar parents look alike, and the pictures differ in brightness
    and texture, so their measures differ.
    """
    width, height = size
    code = {name: genome.code(name) for name in ("water_level", "terrain_spikes", "sun_elevation",
                                                   "grass_r", "grass_g", "grass_b")}
    rng = np.random.default_rng(int(sum(genome.codes)))
    rows = np.linspace(0.0, 1.0, height)[:, np.newaxis, np.newaxis]
    horizon = 0.25 + 0.5 * code["water_level"] / 255
    sky = np.array([0.35, 0.55, 0.9]) * (0.5 + 0.5 * code["sun_elevation"] / 255)
    ground = np.array([code["grass_r"], code["grass_g"], code["grass_b"]]) / 255
    picture = np.where(rows < horizon, sky * (1.0 - 0.4 * rows), ground * np.ones((1, width, 3)))
    roughness = code["terrain_spikes"] / 255 * 0.5
    texture = rng.normal(0.0, roughness, size=(height, width, 1)) * (rows >= horizon)
    return np.clip((picture + texture) * 255 + 0.5, 0, 255).astype(np.uint8)


def paint_generation(layout: Layout, generation: int, size: tuple[int, int] = SIZE) -> list[Path]:
    """Write ``renders/gen-N/<id>.png`` for every genome of a generation."""
    from terravolve.imageio import write_png

    written = []
    for path in layout.genome_files(generation):
        picture = layout.picture_file(path.stem)
        write_png(picture, landscape(read_genome(path), size))
        written.append(picture)
    return written


def next_generation(layout: Layout, generation: int, measure: str = "gcf",
                    user_ranks: list[str] | None = None, elite: int = 1) -> None:
    """Rank a painted and scored generation (by the user when ``user_ranks``) and breed from it."""
    if user_ranks:
        write_user_ranking(layout, generation, user_ranks)
    breed_next(layout, generation, elite=elite)


def make_report_run(root: Path, population: int = 16, generations: int = 3,
                    person_ranked: tuple[int, ...] = (1,), measure: str = "gcf",
                    seed: int = 3, size: tuple[int, int] = SIZE) -> Layout:
    """A run of ``generations`` painted and scored generations; the last is not bred from.

    Generations in ``person_ranked`` get the user's top three (the three lowest
    measure scores, so the user's choice visibly differs from the measure's).
    """
    layout, _, _ = init_run(root, "experiment1", population, seed)
    for number in range(generations):
        paint_generation(layout, number, size)
        table = score_generation(layout, number, measure, jobs=1)
        if number == generations - 1:
            break
        picks = list(reversed(table.ranked_ids()))[:3] if number in person_ranked else None
        next_generation(layout, number, measure, picks)
    return layout
