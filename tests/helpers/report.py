"""Helpers of the report tests: small runs with synthetic pictures painted from the genes, and
readers of the report's pictures and page (the reported run itself: conftest's ``reported_run``)."""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core.paths import Layout
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.rank.ranking import write_person_ranking
from terravolve.report.sheets import THUMB_WIDTH
from terravolve.run.autopilot import breed_next
from terravolve.run.breeding import resolve_breed_settings
from terravolve.run.settings import init_run
from terravolve.score.scores import score_generation

SIZE = (64, 48)  # width, height: small, so a run of a few generations takes well under a second
THUMB_HEIGHT = THUMB_WIDTH * 3 // 4  # the test pictures are 4:3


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
    painted: npt.NDArray[np.uint8] = np.clip((picture + texture) * 255 + 0.5, 0, 255).astype(np.uint8)
    return painted


def paint_generation(layout: Layout, generation: int, size: tuple[int, int] = SIZE) -> list[Path]:
    """Write ``renders/gen-N/<id>.png`` for every genome of a generation."""
    from terravolve.core.images import write_png

    written = []
    for path in layout.genome_files(generation):
        picture = layout.picture_file(path.stem)
        write_png(picture, landscape(read_genome(path), size))
        written.append(picture)
    return written


def next_generation(layout: Layout, generation: int, measure: str = "gcf",
                    person_ranks: list[str] | None = None, elite: int = 1) -> None:
    """Rank a painted and scored generation (by the user when ``person_ranks``) and breed from it."""
    if person_ranks:
        write_person_ranking(layout, generation, person_ranks)
    breed_next(layout, generation, settings=resolve_breed_settings(layout, generation, elite=elite))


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


# -- what a reported run's pictures and page show ----------------------------------------------

def page_of(layout: Layout) -> Page:
    return Page(layout.gallery_page.read_text(encoding="utf-8"))


def rgb(path: Path) -> npt.NDArray[np.uint8]:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    pixels = buf.get_pixels(oiio.UINT8)
    assert pixels is not None, buf.geterror()
    return np.asarray(pixels)[:, :, :3]


def colour8(colour: tuple[float, float, float]) -> npt.NDArray[np.int64]:
    levels: npt.NDArray[np.int64] = np.round(np.array(colour) * 255).astype(np.int64)
    return levels


def near(pixels: npt.NDArray[np.uint8], colour: npt.ArrayLike, tolerance: int = 24) -> int:
    """How many pixels lie within ``tolerance`` of ``colour`` in every channel."""
    difference = np.abs(pixels.astype(np.int64) - np.asarray(colour, dtype=np.int64))
    return int(np.all(difference <= tolerance, axis=-1).sum())


def hex_colour(text: str) -> list[int]:
    return [int(text[i:i + 2], 16) for i in (1, 3, 5)]


class Page(HTMLParser):
    """The parts of the gallery the tests look at: elements with ids, links, images, sections."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.ids: dict[str, dict[str, str]] = {}
        self.links: list[str] = []
        self.images: list[str] = []
        self.sections: dict[str, str] = {}
        self.figures: dict[str, list[str]] = {}  # figure id -> the # links inside it
        self._figure: str | None = None
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = {k: v or "" for k, v in attrs}
        if "id" in values:
            self.ids[values["id"]] = values
        if tag == "section" and "generation" in values.get("class", "").split():
            self.sections[values["id"]] = values["class"]
        if tag == "figure":
            self._figure = values["id"]
            self.figures[self._figure] = []
        if tag == "a" and "href" in values:
            self.links.append(values["href"])
            if self._figure and values["href"].startswith("#"):
                self.figures[self._figure].append(values["href"][1:])
        if tag == "img":
            self.images.append(values["src"])

    def handle_endtag(self, tag: str) -> None:
        if tag == "figure":
            self._figure = None
