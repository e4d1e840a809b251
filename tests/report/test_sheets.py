"""Tests of terravolve.report.sheets: a generation's contact sheet."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from terravolve.core.paths import Layout
from terravolve.report import sheets
from terravolve.report.build import write_report
from terravolve.report.sheets import BACKGROUND, GAP, LABEL_HEIGHT, PERSON_COLOUR, THUMB_WIDTH, TITLE_HEIGHT
from terravolve.score.scores import read_scores
from tests.helpers.report import THUMB_HEIGHT, colour8, make_report_run, near, page_of, rgb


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


def test_the_persons_picks_are_framed_on_the_sheet(reported_run: Layout) -> None:
    sheet = rgb(reported_run.contact_sheet(1))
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
