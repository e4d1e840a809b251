"""Contact sheets: a generation's pictures best first on one labelled image."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.core.errors import TerravolveError
from terravolve.core.images import Canvas, image_size
from terravolve.core.paths import Layout
from terravolve.report.gather import Generation, format_score, ranking_summary, score_parts
from terravolve.report.stamps import DRAWING_VERSION, INPUTS_KEY, digest, file_stamp, stored_key

# Contact sheet geometry (pixels) and look.
COLUMNS = 4
THUMB_WIDTH = 320
GAP = 16
FRAME = 4
TITLE_HEIGHT = 50
LABEL_HEIGHT = 48
TITLE_FONT_SIZE = 22
LABEL_FONT_SIZE = 16
#: Fonts shipped with OpenImageIO's wheel (share/fonts/OpenImageIO), found without system fonts.
FONT = "DroidSans"
BOLD_FONT = "DroidSans-Bold"
#: Resize filter of the thumbnails: OpenImageIO's default (lanczos3) takes 200 ms a 1024x768
#: picture on 2 cores, blackman-harris 70 ms and looks as sharp (box 26 ms, but aliases).
THUMB_FILTER = "blackman-harris"
BACKGROUND = (0.11, 0.12, 0.13)
CELL_BACKGROUND = (0.17, 0.18, 0.20)
TEXT = (0.95, 0.95, 0.95)
DIM_TEXT = (0.70, 0.72, 0.75)
PERSON_COLOUR = (0.96, 0.62, 0.04)  # amber: a person's choice
MEASURE_COLOUR = (0.45, 0.70, 0.98)  # blue: a measure's
PROBLEM_COLOUR = (0.95, 0.35, 0.30)



@dataclass(frozen=True)
class SheetGeometry:
    """Where everything goes on a contact sheet of ``count`` pictures."""

    count: int
    thumb_width: int
    thumb_height: int

    @property
    def columns(self) -> int:
        return max(1, min(COLUMNS, self.count))

    @property
    def rows(self) -> int:
        return max(1, math.ceil(self.count / self.columns))

    @property
    def width(self) -> int:
        return self.columns * self.thumb_width + (self.columns + 1) * GAP

    @property
    def height(self) -> int:
        return TITLE_HEIGHT + self.rows * (self.thumb_height + LABEL_HEIGHT + GAP)

    def cell(self, index: int) -> tuple[int, int]:
        """Top-left corner of the ``index``-th picture (row-major)."""
        row, column = divmod(index, self.columns)
        return (GAP + column * (self.thumb_width + GAP),
                TITLE_HEIGHT + row * (self.thumb_height + LABEL_HEIGHT + GAP))


def sheet_geometry(count: int, picture_size: tuple[int, int] | None,
                   thumb_width: int = THUMB_WIDTH) -> SheetGeometry:
    """The geometry for ``count`` pictures of (width, height) ``picture_size`` (None: 4:3)."""
    width, height = picture_size or (4, 3)
    return SheetGeometry(count, thumb_width, max(1, round(thumb_width * height / width)))


@dataclass(frozen=True)
class Cell:
    """One picture of a sheet and its two label lines."""

    id: str
    picture: Path | None
    heading: str
    detail: str
    chosen: bool  # placed by a person: framed


#: Scores under each picture of a contact sheet.
SHEET_SCORES = 2


def _sheet_cells(g: Generation) -> list[Cell]:
    cells = []
    for gid in g.ordered_ids():
        entry = g.entry(gid)
        if entry is None:
            heading = "unranked"
        else:
            heading = f"#{entry.rank} {entry.decider.label}"
        # the ranking measure and the next one: a label holds two at a thumbnail's width
        # (the gallery and the studio show them all)
        detail = "   ".join(f"{n} {v}" for n, v in score_parts(g, gid)[:SHEET_SCORES])
        if gid not in g.pictures:
            detail = "no picture yet"
        cells.append(Cell(gid, g.pictures.get(gid), heading, detail,
                          entry is not None and entry.decider.by_person))
    return cells


def _sheet_title(g: Generation) -> str:
    title = f"Generation {g.number}   ·   {len(g.ids)} genomes, best first   ·   {ranking_summary(g)}"
    table = g.scores
    spread = None if table is None else g.stats.raw.get(table.measure)
    if table is not None and spread is not None:
        title += f"   ·   {table.measure} best {format_score(spread.best)}, mean {format_score(spread.mean)}"
    return title


def _common_size(pictures: Sequence[Path]) -> tuple[int, int] | None:
    sizes: Counter[tuple[int, int]] = Counter()
    for path in pictures:
        try:
            sizes[image_size(path)] += 1
        except TerravolveError:
            continue
    return sizes.most_common(1)[0][0] if sizes else None


def _placeholder(canvas: Canvas, text: str, x: int, y: int, width: int, height: int) -> None:
    canvas.fill(CELL_BACKGROUND, x, y, width, height)
    shown = canvas.fitted(text, width - 2 * GAP, LABEL_FONT_SIZE, FONT)
    text_x = x + (width - canvas.text_width(shown, LABEL_FONT_SIZE, FONT)) // 2
    canvas.text(text_x, y + height // 2 + LABEL_FONT_SIZE // 3, shown, LABEL_FONT_SIZE, FONT, DIM_TEXT)


def draw_contact_sheet(cells: Sequence[Cell], title: str, path: Path, key: str,
                       *, thumb_width: int = THUMB_WIDTH) -> SheetGeometry:
    """Draw a contact sheet of ``cells`` (in order, row-major) into ``path``."""
    geometry = sheet_geometry(len(cells), _common_size([c.picture for c in cells if c.picture]),
                              thumb_width)
    canvas = Canvas(geometry.width, geometry.height, BACKGROUND)
    w, h = geometry.thumb_width, geometry.thumb_height
    canvas.text(GAP, TITLE_HEIGHT - GAP, canvas.fitted(title, geometry.width - 2 * GAP,
                                                       TITLE_FONT_SIZE, BOLD_FONT),
                TITLE_FONT_SIZE, BOLD_FONT, TEXT)
    for index, cell in enumerate(cells):
        x, y = geometry.cell(index)
        if cell.chosen:  # a frame in the gap around the picture
            canvas.fill(PERSON_COLOUR, x - FRAME, y - FRAME, w + 2 * FRAME, h + 2 * FRAME)
        if cell.picture is None:
            _placeholder(canvas, "no picture yet", x, y, w, h)
        elif not canvas.picture(cell.picture, x, y, w, h, THUMB_FILTER):
            _placeholder(canvas, f"cannot read {cell.picture.name}", x, y, w, h)
        first = y + h + LABEL_FONT_SIZE + 4
        after_id = canvas.text(x, first, cell.id, LABEL_FONT_SIZE, BOLD_FONT, TEXT)
        colour = PERSON_COLOUR if cell.chosen else MEASURE_COLOUR
        room = w - (after_id - x) - 10
        canvas.text(after_id + 10, first, canvas.fitted(cell.heading, room, LABEL_FONT_SIZE, FONT),
                    LABEL_FONT_SIZE, FONT, colour)
        detail_colour = PROBLEM_COLOUR if cell.picture is None else DIM_TEXT
        canvas.text(x, first + LABEL_FONT_SIZE + 4, canvas.fitted(cell.detail, w, LABEL_FONT_SIZE, FONT),
                    LABEL_FONT_SIZE, FONT, detail_colour)
    canvas.write(path, {INPUTS_KEY: key})
    return geometry


def write_contact_sheet(layout: Layout, g: Generation, thumb_width: int = THUMB_WIDTH) -> bool:
    """Draw a generation's contact sheet unless an up-to-date one exists; True when drawn."""
    cells = _sheet_cells(g)
    title = _sheet_title(g)
    key = digest({"version": DRAWING_VERSION, "thumb": thumb_width, "title": title,
                   "cells": [[c.id, file_stamp(c.picture), c.heading, c.detail, c.chosen]
                             for c in cells]})
    path = layout.contact_sheet(g.number)
    if stored_key(path) == key:
        return False
    draw_contact_sheet(cells, title, path, key, thumb_width=thumb_width)
    return True
