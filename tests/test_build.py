"""The run report: contact sheets, the fitness plot, the gallery page (in a real browser), redraws."""

from __future__ import annotations

import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from terravolve.errors import LayoutError
from terravolve.report.history import MEASURE, PERSON, UNDECIDED, run_history
from terravolve.paths import Layout
from terravolve.report import sheets
from terravolve.report.sheets import BACKGROUND, GAP, LABEL_HEIGHT, PERSON_COLOUR, THUMB_WIDTH, TITLE_HEIGHT
from terravolve.report.plot import PLOT_PERSON, fitness_series
from terravolve.report.gather import best_lineage, gather_generation
from terravolve.report.build import write_report
from terravolve.scores import read_scores
from report_helpers import make_report_run

THUMB_HEIGHT = THUMB_WIDTH * 3 // 4  # the test pictures are 4:3


def rgb(path: Path) -> npt.NDArray[np.uint8]:
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    pixels = buf.get_pixels(oiio.UINT8)
    assert pixels is not None, buf.geterror()
    return np.asarray(pixels)[:, :, :3]


def colour8(colour: tuple[float, float, float]) -> npt.NDArray[np.int64]:
    return np.round(np.array(colour) * 255).astype(np.int64)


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


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """16 genomes, 3 generations: 0 ranked by gcf, 1 by a person (top three), 2 not bred from."""
    layout = make_report_run(tmp_path_factory.mktemp("report") / "run", population=16,
                             generations=3)
    write_report(layout)
    return layout


@pytest.fixture
def own_run(run: Layout, tmp_path: Path) -> Layout:
    """A copy of the module's run, to change."""
    target = tmp_path / "run"
    shutil.copytree(run.root, target)
    layout = Layout(target)
    write_report(layout)
    return layout


def page_of(layout: Layout) -> Page:
    return Page(layout.gallery_page.read_text(encoding="utf-8"))


# -- contact sheets ------------------------------------------------------------------------------

@pytest.mark.parametrize("population, rows", [(16, 4), (7, 2)])
def test_contact_sheet_size_and_cells(tmp_path: Path, population: int, rows: int) -> None:
    layout = make_report_run(tmp_path / "run", population=population, generations=1)
    paths = write_report(layout)
    sheet = rgb(paths.sheets[0])
    cell_height = THUMB_HEIGHT + LABEL_HEIGHT + GAP
    assert sheet.shape[:2] == (TITLE_HEIGHT + rows * cell_height, 4 * THUMB_WIDTH + 5 * GAP)
    table = read_scores(layout, 0)
    assert table is not None
    for index, gid in enumerate(table.ranked_ids()):  # best first, row-major
        row, column = divmod(index, 4)
        x, y = GAP + column * (THUMB_WIDTH + GAP), TITLE_HEIGHT + row * cell_height
        thumb = sheet[y:y + THUMB_HEIGHT, x:x + THUMB_WIDTH]
        source = rgb(layout.picture_file(gid))
        assert thumb.std() > 5, f"cell {index} ({gid}) is blank"
        assert np.allclose(thumb.mean(axis=(0, 1)), source.mean(axis=(0, 1)), atol=4), gid
        label = sheet[y + THUMB_HEIGHT:y + THUMB_HEIGHT + LABEL_HEIGHT, x:x + THUMB_WIDTH]
        assert near(label, (242, 242, 242), 30) > 40, f"cell {index} has no label text"
    for index in range(population, rows * 4):  # the cells left over stay background
        row, column = divmod(index, 4)
        x, y = GAP + column * (THUMB_WIDTH + GAP), TITLE_HEIGHT + row * cell_height
        empty = sheet[y:y + cell_height - GAP, x:x + THUMB_WIDTH]
        assert near(empty, colour8(BACKGROUND), 1) == empty.shape[0] * empty.shape[1]


def test_a_small_population_gets_a_narrower_sheet(tmp_path: Path) -> None:
    layout = make_report_run(tmp_path / "run", population=3, generations=1)
    sheet = rgb(write_report(layout).sheets[0])
    assert sheet.shape[1] == 3 * THUMB_WIDTH + 4 * GAP


def test_the_persons_picks_are_framed_on_the_sheet(run: Layout) -> None:
    sheet = rgb(run.contact_sheet(1))
    frame = colour8(PERSON_COLOUR)
    for index in range(4):  # the user's three first, then the measure's best
        x = GAP + index * (THUMB_WIDTH + GAP)
        beside = sheet[TITLE_HEIGHT + 10:TITLE_HEIGHT + 100, x - 3:x - 1]
        assert (near(beside, frame, 8) == beside.size // 3) == (index < 3), index


def test_missing_and_unreadable_pictures_get_placeholders(own_run: Layout) -> None:
    table = read_scores(own_run, 2)
    assert table is not None
    first, second = table.ranked_ids()[:2]
    own_run.picture_file(first).unlink()
    own_run.picture_file(second).write_bytes(b"not a picture")
    paths = write_report(own_run)
    assert paths.sheets[2] in paths.written
    sheet = rgb(paths.sheets[2])
    for index in range(2):
        x = GAP + index * (THUMB_WIDTH + GAP)
        cell = sheet[TITLE_HEIGHT:TITLE_HEIGHT + THUMB_HEIGHT, x:x + THUMB_WIDTH]
        assert near(cell, colour8(sheets.CELL_BACKGROUND), 2) > 0.9 * cell.shape[0] * cell.shape[1]
    page = page_of(own_run)
    assert not any(first in src for src in page.images)
    assert "no picture yet" in own_run.gallery_page.read_text(encoding="utf-8")


# -- marking who ranked --------------------------------------------------------------------------

def test_a_person_ranked_generation_is_marked_apart(run: Layout, tmp_path: Path) -> None:
    history = run_history(run)
    series = fitness_series(history, "gcf")
    assert series.deciders == (MEASURE, PERSON, UNDECIDED)
    assert series.generations_decided_by(PERSON) == (1,)
    tsv = run.history_table.read_text(encoding="utf-8").splitlines()
    header = tsv[1].split("\t")
    assert [row.split("\t")[header.index("decider")] for row in tsv[2:]] == [MEASURE, PERSON, UNDECIDED]
    page = page_of(run)
    assert "decided-measure" in page.sections["gen-0000"].split()
    assert "decided-person" in page.sections["gen-0001"].split()
    assert "decided-undecided" in page.sections["gen-0002"].split()
    user_figures = [i for i, a in page.ids.items() if "by-user" in a.get("class", "").split()]
    assert sorted(user_figures) == sorted(read_decision_user(run, 1))
    # The plot shows the person's colour only when a person ranked a generation.
    assert near(rgb(run.fitness_plot), hex_colour(PLOT_PERSON), 12) > 30
    measured = make_report_run(tmp_path / "measured", population=6, generations=2, person_ranked=())
    write_report(measured)
    assert near(rgb(measured.fitness_plot), hex_colour(PLOT_PERSON), 12) == 0
    assert [c.split()[1] for c in page_of(measured).sections.values()] == [
        "decided-undecided", "decided-measure"]  # newest first


def read_decision_user(layout: Layout, generation: int) -> tuple[str, ...]:
    from terravolve.ranking import read_decision

    decision = read_decision(layout, generation)
    assert decision is not None
    return decision.user_ranked


def test_pending_user_ranks_show_before_breeding(own_run: Layout) -> None:
    table = read_scores(own_run, 2)
    assert table is not None
    worst = table.ranked_ids()[-1]
    picture = own_run.picture_file(worst)
    picture.rename(picture.with_name(f"1-{picture.name}"))
    paths = write_report(own_run)
    assert set(paths.written) == {own_run.contact_sheet(2), own_run.gallery_page}
    page = page_of(own_run)
    assert "pending" in page.sections["gen-0002"].split()
    assert "by-user" in page.ids[worst]["class"].split()
    assert page.ids[worst]["data-rank"] == "1"
    assert f"../gen-0002/1-{worst}.png" in page.images


def test_a_contradictory_ranking_is_shown_not_raised(own_run: Layout) -> None:
    ids = own_run.genome_ids(2)
    picture = own_run.picture_file(ids[0])
    picture.rename(picture.with_name(f"1-{picture.name}"))
    own_run.ranking_file(2).write_text(f"{ids[1]}\n", encoding="utf-8")
    write_report(own_run)
    text = own_run.gallery_page.read_text(encoding="utf-8")
    assert 'class="problem"' in text and "2 genomes have rank 1" in text


# -- the page ------------------------------------------------------------------------------------

def test_every_link_and_picture_of_the_page_resolves(run: Layout) -> None:
    page = page_of(run)
    for href in page.links:
        if href.startswith("#"):
            assert href[1:] in page.ids, href
        else:
            assert (run.report_dir / href).is_file(), href
    assert len(page.images) > 48
    for src in page.images:
        assert (run.report_dir / src).is_file(), src
    assert not any(src.startswith(("http:", "https:", "/")) for src in page.images + page.links)


def test_every_child_links_to_its_parents(run: Layout) -> None:
    from terravolve.genome_xml import read_genome

    page = page_of(run)
    for generation in (1, 2):
        for path in run.genome_files(generation):
            parents = read_genome(path).origin.parents
            assert parents, path
            assert set(parents) <= set(page.figures[path.stem]), path.stem
            for parent in parents:
                assert page.ids[parent]["class"].startswith("genome")


def test_the_lineage_of_the_best_goes_back_to_generation_zero(run: Layout) -> None:
    from terravolve.genome_xml import read_genome

    generations = [gather_generation(run, n) for n in run.generations()]
    found = best_lineage(generations)
    assert found is not None
    best, levels = found
    table = read_scores(run, 2)
    assert table is not None and best == table.ranked_ids()[0]  # generation 2 is ranked by gcf
    assert [number for number, _ in levels] == [2, 1, 0]
    for (_, children), (_, parents) in zip(levels, levels[1:]):
        expected = {p for gid in children for p in read_genome(run.genome_file(gid)).origin.parents}
        assert set(parents) == expected
    page = page_of(run)
    assert "lineage" in page.ids
    assert all("in-lineage" in page.ids[gid]["class"] for _, ids in levels for gid in ids)


def test_text_from_files_is_escaped(own_run: Layout) -> None:
    own_run.ranking_file(2).write_text("<script>alert(1)</script>\n", encoding="utf-8")
    write_report(own_run)
    text = own_run.gallery_page.read_text(encoding="utf-8")
    assert "<script>alert" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text


# -- redrawing only what changed -----------------------------------------------------------------

def test_a_second_report_writes_nothing(own_run: Layout) -> None:
    before = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in own_run.report_dir.iterdir()}
    paths = write_report(own_run)
    assert paths.written == ()
    assert {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in own_run.report_dir.iterdir()} == before


def test_a_changed_picture_redraws_only_its_sheet(own_run: Layout) -> None:
    from terravolve.imageio import write_png

    gid = own_run.genome_ids(1)[4]
    write_png(own_run.picture_file(gid), np.zeros((48, 64, 3), dtype=np.uint8))
    paths = write_report(own_run)
    assert paths.written == (own_run.contact_sheet(1),)


def test_unchanged_outputs_are_kept_newer_than_their_inputs(own_run: Layout) -> None:
    scores = own_run.scores_file(0)
    future = own_run.fitness_plot.stat().st_mtime_ns + 10**9
    os.utime(scores, ns=(future, future))
    paths = write_report(own_run)
    assert own_run.fitness_plot not in paths.written
    for path in [own_run.fitness_plot, own_run.gallery_page, *paths.sheets.values()]:
        assert path.stat().st_mtime_ns >= future, path.name


def test_no_temporary_files_are_left(run: Layout) -> None:
    assert sorted(p.name for p in run.report_dir.iterdir()) == [
        "fitness.png", "gen-0000.png", "gen-0001.png", "gen-0002.png", "history.tsv", "index.html"]


def test_a_run_without_generations_has_no_report(tmp_path: Path) -> None:
    with pytest.raises(LayoutError, match="no generation yet"):
        write_report(Layout(tmp_path))
    assert not (tmp_path / "renders").exists()


def test_an_unscored_run_still_gets_a_report(tmp_path: Path) -> None:
    from terravolve.run import init_run

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 5, 2)
    paths = write_report(layout)
    assert paths.fitness.is_file() and paths.sheets[0].is_file()
    page = page_of(layout)
    assert page.images == ["fitness.png"]  # no pictures rendered yet: no broken images
    assert "undecided" in page.sections["gen-0000"]


# -- in a real browser ---------------------------------------------------------------------------

def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    reason = "no chromium on the PATH (Debian: apt-get install chromium); the gallery was not opened"
    print(reason)
    pytest.skip(reason)


def headless(browser: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    command = [browser, "--headless", "--no-sandbox", "--disable-gpu",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--no-first-run", "--hide-scrollbars", f"--user-data-dir={profile}", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)


def test_the_gallery_opens_in_a_browser_with_every_picture_loaded(run: Layout, tmp_path: Path) -> None:
    browser = chromium()
    url = run.gallery_page.resolve().as_uri()
    result = headless(browser, tmp_path / "profile", "--virtual-time-budget=10000", "--dump-dom", url)
    assert result.returncode == 0, result.stderr[-2000:]

    class Body(HTMLParser):
        attrs: dict[str, str] = {}
        loaded: list[str] = []

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            values = {k: v or "" for k, v in attrs}
            if tag == "body":
                Body.attrs = values
            if tag == "img":
                Body.loaded.append(values.get("data-loaded", "unchecked"))

    Body().feed(result.stdout)
    expected = len(page_of(run).images)
    assert Body.attrs.get("data-images") == str(expected), "the page's load check did not run"
    assert Body.attrs.get("data-broken") == "0"
    assert Body.loaded == ["yes"] * expected

    shot = tmp_path / "gallery.png"
    result = headless(browser, tmp_path / "profile", "--window-size=1280,2400",
                      f"--screenshot={shot}", url)
    assert result.returncode == 0 and shot.is_file(), result.stderr[-2000:]
    pixels = rgb(shot)
    assert pixels.shape[:2] == (2400, 1280)
    assert pixels.std() > 20  # pictures and text, not a blank page
    print(f"screenshot of the gallery: {shot}")
