"""The run report ``renders/report/``: fitness plot, contact sheets, history table, gallery page.

``write_report`` writes, each file atomically:

- ``fitness.png``: best, mean and worst of each measure the run was scored by,
  per generation (the paper's Fig. 9 and 12); generations ranked by a person
  are marked apart from those ranked by a measure (matplotlib, Agg);
- ``history.tsv``: the numbers behind it (pipeline.history);
- ``gen-NNNN.png``: a contact sheet per generation, pictures best first in a
  4-column grid, each labelled with id, rank and scores (OpenImageIO);
- ``index.html``: a static gallery to open from ``file://`` (templates/gallery.html.j2).

Only what changed is redrawn: the plot and each sheet carry a digest of their
inputs in a PNG text chunk, and are skipped when it matches. An unchanged
output older than the run's newest input is touched, so make sees it up to date.

Rankings shown: a generation bred from shows the ranking it was bred from
(``ranking.tsv``). The latest, not yet bred from, shows its effective ranking
as it stands: the user's picks so far (*pending*), the rest in the measure's
order; a ranking the user got wrong is shown as a problem, not raised.

The best genome of the run is rank 1 of the latest ranked generation (scores
of different generations need not compare: a person's taste moves, and the
``both`` measure is normalised per generation).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

from . import atomic
from .errors import EvoscapeError, LayoutError
from .genome_xml import read_genome
from .history import (MEASURE, PERSON, UNDECIDED, GenerationStats, Spread, decider_kind,
                      format_history, generation_stats, plotted_measures)
from .imageio import image_size
from .paths import GALLERY_TEMPLATE, TEMPLATES_DIR, Layout, generation_name, is_genome_id
from .ranking import BY_ID, USER, RankEntry, Ranking, effective_ranking, read_decision
from .scores import ScoreTable, read_scores

#: Bumped whenever the drawing changes, so existing plots and sheets are redrawn.
DRAWING_VERSION = "2"
#: PNG text chunk holding the digest of an image's inputs.
INPUTS_KEY = "evoscape:inputs"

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

# Fitness plot colours (matplotlib names / hex), shared with the page's CSS.
PLOT_PERSON = "#f59e0b"
PLOT_MEASURE = "#2563eb"
PLOT_UNDECIDED = "#6b7280"

# How a generation's shown ranking came about.
DECIDED = "decided"  # bred from: renders/gen-N/ranking.tsv
PENDING = "pending"  # the user has ranked, not bred from yet
HINT = "hint"  # only the measure's order so far
UNRANKED = "unranked"  # neither scores nor user ranks


@dataclass(frozen=True)
class ReportPaths:
    """Where the report is, and which of its files this call wrote."""

    folder: Path
    index: Path
    fitness: Path
    history: Path
    sheets: Mapping[int, Path]
    written: tuple[Path, ...] = ()


# -- gathering -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class ShownRanking:
    """The ranking a generation is shown with, and how it came about."""

    status: str
    entries: Mapping[str, RankEntry] = field(default_factory=dict)
    decided_by: str | None = None
    problem: str | None = None

    @property
    def ordered_ids(self) -> list[str]:
        return sorted(self.entries, key=lambda gid: self.entries[gid].rank)

    @property
    def kind(self) -> str:
        """PERSON, MEASURE or UNDECIDED, for marking (a pending ranking is not decided yet)."""
        return decider_kind(self.decided_by) if self.status == DECIDED else UNDECIDED


@dataclass(frozen=True)
class Generation:
    """Everything the report shows of one generation."""

    number: int
    stats: GenerationStats
    ids: tuple[str, ...]
    pictures: Mapping[str, Path]
    scores: ScoreTable | None
    ranking: ShownRanking
    parents: Mapping[str, tuple[str, ...]]
    origins: Mapping[str, str]
    problems: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return generation_name(self.number)

    def ordered_ids(self) -> list[str]:
        """Ids best first where ranked, else in id order."""
        if self.ranking.status == UNRANKED:
            return list(self.ids)
        ranked = [gid for gid in self.ranking.ordered_ids if gid in self.ids]
        return ranked + [gid for gid in self.ids if gid not in ranked]

    def entry(self, gid: str) -> RankEntry | None:
        entry = self.ranking.entries.get(gid)
        if entry is None or entry.decided_by == BY_ID:
            return None
        return entry


def _shown_ranking(layout: Layout, number: int, scores: ScoreTable | None) -> ShownRanking:
    decision = read_decision(layout, number)
    if decision is not None:
        return _from_ranking(DECIDED, decision)
    totals = None if scores is None else {gid: scores.total_of(gid) for gid in scores.ids}
    measure = None if scores is None else scores.measure
    try:
        pending = effective_ranking(layout, number, totals, measure)
    except EvoscapeError as exc:
        hint = ShownRanking(UNRANKED) if scores is None else ShownRanking(HINT, {
            gid: RankEntry(scores.rank_of(gid), gid, scores.measure, scores.total_of(gid))
            for gid in scores.ids}, scores.measure)
        return ShownRanking(hint.status, hint.entries, hint.decided_by, str(exc))
    if pending.user_ranked:
        return _from_ranking(PENDING, pending)
    if scores is None:
        return ShownRanking(UNRANKED)
    return _from_ranking(HINT, pending)


def _from_ranking(status: str, ranking: Ranking) -> ShownRanking:
    return ShownRanking(status, {e.id: e for e in ranking.entries}, ranking.decided_by)


def _pictures(layout: Layout, number: int) -> tuple[dict[str, Path], list[str]]:
    """Id → picture, tolerating a conflict of renamed pictures (shown as a problem)."""
    try:
        return layout.pictures_by_id(number), []
    except LayoutError as exc:
        plain = {p.stem: p for p in layout.all_pictures(number) if is_genome_id(p.stem)}
        return plain, [str(exc)]


def gather_generation(layout: Layout, number: int) -> Generation:
    """Read one generation's genomes, pictures, scores and ranking for the report.

    Raises:
        GenomeError: a genome file cannot be read.
        LayoutError: a damaged scores.tsv or renders.tsv.
    """
    parents: dict[str, tuple[str, ...]] = {}
    origins: dict[str, str] = {}
    for path in layout.genome_files(number):
        if not is_genome_id(path.stem):
            continue
        genome = read_genome(path)
        parents[genome.id] = genome.origin.parents
        origins[genome.id] = genome.origin.kind
    scores = read_scores(layout, number)
    pictures, problems = _pictures(layout, number)
    ranking = _shown_ranking(layout, number, scores)
    if ranking.problem:
        problems.append(ranking.problem)
    return Generation(number, generation_stats(layout, number), tuple(sorted(parents)),
                      pictures, scores, ranking, parents, origins, tuple(problems))


def best_lineage(generations: Sequence[Generation]) -> tuple[str, list[tuple[int, list[str]]]] | None:
    """The best genome of the run and its ancestors: (generation, ids) pairs, newest first.

    The best is rank 1 of the latest ranked generation; None when nothing is ranked.
    """
    by_number = {g.number: g for g in generations}
    ranked = [g for g in generations if g.ranking.status != UNRANKED and g.ranking.entries]
    if not ranked:
        return None
    latest = ranked[-1]
    best = latest.ranking.ordered_ids[0]
    levels: list[tuple[int, list[str]]] = []
    current = [best]
    number = latest.number
    while current and number in by_number:
        levels.append((number, sorted(current)))
        parents = {p for gid in current for p in by_number[number].parents.get(gid, ())}
        number -= 1
        current = sorted(p for p in parents if number in by_number and p in by_number[number].parents)
    return best, levels


# -- keys: only redraw what changed --------------------------------------------------------------

def _digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _file_stamp(path: Path | None) -> list[Any] | None:
    if path is None:
        return None
    try:
        stat = path.stat()
    except OSError:
        return None
    return [path.name, stat.st_size, stat.st_mtime_ns]


def stored_key(path: Path) -> str | None:
    """The inputs digest an image written here carries, or None (no file, no key)."""
    if not path.is_file():
        return None
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    if image is None:
        oiio.geterror()  # a damaged old output is simply redrawn
        return None
    try:
        value = image.spec().getattribute(INPUTS_KEY)
    finally:
        image.close()
    return value if isinstance(value, str) else None


def _keep_newer(path: Path, newest_input_ns: int) -> None:
    """Touch an unchanged output older than an input, so make sees it up to date."""
    if path.stat().st_mtime_ns < newest_input_ns:
        os.utime(path)


def _newest_input(layout: Layout, generations: Sequence[Generation]) -> int:
    newest = 0
    for g in generations:
        candidates = [*g.pictures.values(), layout.scores_file(g.number),
                      layout.decision_file(g.number), layout.ranking_file(g.number),
                      layout.render_manifest(g.number), layout.generation_dir(g.number),
                      layout.render_dir(g.number)]
        for path in candidates:
            try:
                newest = max(newest, path.stat().st_mtime_ns)
            except OSError:
                continue
    return newest


# -- text shared by the sheets and the page ------------------------------------------------------

def format_score(value: float) -> str:
    """A score as shown: four decimals (GCF runs about 1..20, the others 0..1)."""
    return f"{value:.4f}" if math.isfinite(value) else "n/a"


def decider_label(decided_by: str | None) -> str:
    """``you``, ``gcf``, ``you + gcf`` … for a Ranking.decided_by value."""
    if decided_by is None:
        return "nobody yet"
    parts = ["you" if p == USER else ("id order" if p == BY_ID else p) for p in decided_by.split("+")]
    return " + ".join(parts)


def ranking_summary(g: Generation) -> str:
    """One phrase: who ranked the generation, and whether it was bred from."""
    ranking = g.ranking
    if ranking.status == DECIDED:
        return f"ranked by {decider_label(ranking.decided_by)}, bred from"
    if ranking.status == PENDING:
        return f"ranked by {decider_label(ranking.decided_by)}, not bred from yet"
    if ranking.status == HINT:
        return f"not ranked yet, ordered by {ranking.decided_by}"
    return "not scored or ranked yet"


def _score_parts(g: Generation, gid: str) -> list[tuple[str, str]]:
    """(name, value) of the scoring measure's total first, then of every raw measure."""
    table = g.scores
    if table is None or gid not in table.ids:
        return []
    parts = [(name, format_score(table.raw_of(gid, name))) for name in table.raw]
    if table.measure not in table.raw:
        parts.insert(0, (table.measure, format_score(table.total_of(gid))))
    else:
        parts.sort(key=lambda p: p[0] != table.measure)
    return parts


# -- contact sheets ------------------------------------------------------------------------------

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


def _sheet_cells(g: Generation) -> list[Cell]:
    cells = []
    for gid in g.ordered_ids():
        entry = g.entry(gid)
        if entry is None:
            heading = "unranked"
        else:
            who = "you" if entry.decided_by == USER else entry.decided_by
            heading = f"#{entry.rank} {who}"
        detail = "   ".join(f"{n} {v}" for n, v in _score_parts(g, gid))
        if gid not in g.pictures:
            detail = "no picture yet"
        cells.append(Cell(gid, g.pictures.get(gid), heading, detail,
                          entry is not None and entry.decided_by == USER))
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
        except EvoscapeError:
            continue
    return sizes.most_common(1)[0][0] if sizes else None


class _Canvas:
    """An RGB ImageBuf drawn on with ImageBufAlgo (fill, paste, render_text)."""

    def __init__(self, width: int, height: int) -> None:
        import OpenImageIO as oiio

        self.oiio = oiio
        self.iba = oiio.ImageBufAlgo
        self.buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, "uint8"))
        self.fill(BACKGROUND, 0, 0, width, height)

    def fill(self, colour: tuple[float, float, float], x: int, y: int, width: int, height: int) -> None:
        roi = self.oiio.ROI(x, x + width, y, y + height, 0, 1, 0, 3)
        self.iba.fill(self.buf, colour, roi)

    def text_width(self, text: str, size: int, font: str) -> int:
        roi = self.iba.text_size(text, size, font)
        return int(roi.width) if roi.defined else len(text) * size

    def fitted(self, text: str, width: int, size: int, font: str) -> str:
        """``text``, shortened with an ellipsis until it fits ``width`` pixels."""
        if self.text_width(text, size, font) <= width:
            return text
        while len(text) > 1 and self.text_width(text + "…", size, font) > width:
            text = text[:-1]
        return text.rstrip() + "…"

    def text(self, x: int, baseline: int, text: str, size: int, font: str,
             colour: tuple[float, float, float]) -> int:
        """Draw text with its baseline at ``baseline``; returns the x after it."""
        if not text:
            return x
        if not self.iba.render_text(self.buf, x, baseline, text, size, font, colour):
            raise EvoscapeError(f"cannot draw text with font {font!r}: "
                                f"{self.buf.geterror() or self.oiio.geterror()}")
        return x + self.text_width(text, size, font)

    def picture(self, path: Path, x: int, y: int, width: int, height: int) -> bool:
        """Paste a picture fitted (letterboxed) into the box; False when it cannot be read."""
        source = self.oiio.ImageBuf(str(path))
        if source.has_error or source.spec().nchannels < 1:
            source.geterror()
            return False
        channels = source.spec().nchannels
        rgb = self.iba.channels(source, (0, 1, 2) if channels >= 3 else (0, 0, 0))
        roi = self.oiio.ROI(0, width, 0, height, 0, 1, 0, 3)
        fitted = self.iba.fit(rgb, filtername=THUMB_FILTER, roi=roi, fillmode="letterbox")
        if fitted.has_error or source.has_error:
            source.geterror()
            fitted.geterror()
            return False
        return bool(self.iba.paste(self.buf, x, y, 0, 0, fitted))

    def write(self, path: Path, key: str) -> None:
        self.buf.specmod().attribute(INPUTS_KEY, key)
        with atomic.replacing(path, suffix=".tmp.png") as tmp:
            if not self.buf.write(str(tmp)):
                raise EvoscapeError(f"cannot write contact sheet: {self.buf.geterror()}", path)


def _placeholder(canvas: _Canvas, text: str, x: int, y: int, width: int, height: int) -> None:
    canvas.fill(CELL_BACKGROUND, x, y, width, height)
    shown = canvas.fitted(text, width - 2 * GAP, LABEL_FONT_SIZE, FONT)
    text_x = x + (width - canvas.text_width(shown, LABEL_FONT_SIZE, FONT)) // 2
    canvas.text(text_x, y + height // 2 + LABEL_FONT_SIZE // 3, shown, LABEL_FONT_SIZE, FONT, DIM_TEXT)


def draw_contact_sheet(cells: Sequence[Cell], title: str, path: Path, key: str,
                       thumb_width: int = THUMB_WIDTH) -> SheetGeometry:
    """Draw a contact sheet of ``cells`` (in order, row-major) into ``path``."""
    geometry = sheet_geometry(len(cells), _common_size([c.picture for c in cells if c.picture]),
                              thumb_width)
    canvas = _Canvas(geometry.width, geometry.height)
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
        elif not canvas.picture(cell.picture, x, y, w, h):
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
    canvas.write(path, key)
    return geometry


def write_contact_sheet(layout: Layout, g: Generation, thumb_width: int = THUMB_WIDTH) -> bool:
    """Draw a generation's contact sheet unless an up-to-date one exists; True when drawn."""
    cells = _sheet_cells(g)
    title = _sheet_title(g)
    key = _digest({"version": DRAWING_VERSION, "thumb": thumb_width, "title": title,
                   "cells": [[c.id, _file_stamp(c.picture), c.heading, c.detail, c.chosen]
                             for c in cells]})
    path = layout.contact_sheet(g.number)
    if stored_key(path) == key:
        return False
    draw_contact_sheet(cells, title, path, key, thumb_width)
    return True


# -- the fitness plot ----------------------------------------------------------------------------

@dataclass(frozen=True)
class FitnessSeries:
    """What the fitness plot draws for one measure: per generation best, mean, worst, decider."""

    measure: str
    generations: tuple[int, ...]
    best: tuple[float, ...]
    mean: tuple[float, ...]
    worst: tuple[float, ...]
    deciders: tuple[str, ...]

    def generations_decided_by(self, kind: str) -> tuple[int, ...]:
        return tuple(g for g, d in zip(self.generations, self.deciders) if d == kind)


def fitness_series(history: Sequence[GenerationStats], measure: str) -> FitnessSeries:
    """The plotted values of ``measure`` (NaN where a generation has no score)."""
    nan = Spread(math.nan, math.nan, math.nan)
    spreads = [s.raw.get(measure, nan) for s in history]
    return FitnessSeries(measure, tuple(s.generation for s in history),
                         tuple(s.best for s in spreads), tuple(s.mean for s in spreads),
                         tuple(s.worst for s in spreads), tuple(s.decider for s in history))


MARKERS = {
    PERSON: dict(marker="*", markersize=15, color=PLOT_PERSON, label="ranked by a person"),
    MEASURE: dict(marker="o", markersize=7, color=PLOT_MEASURE, label="ranked by a measure"),
    UNDECIDED: dict(marker="o", markersize=7, color="white", markeredgecolor=PLOT_UNDECIDED,
                    label="not ranked yet"),
}


def draw_fitness(series: Sequence[FitnessSeries], path: Path, key: str) -> None:
    """Plot each series in its own panel into ``path`` (PNG, atomically)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    panels = max(1, len(series))
    figure = Figure(figsize=(9.0, 3.6 * panels + 0.6), dpi=110, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(panels, 1, squeeze=False)[:, 0]
    if not series:
        axes[0].text(0.5, 0.5, "no generation scored yet", ha="center", va="center",
                     transform=axes[0].transAxes, fontsize=14, color=PLOT_UNDECIDED)
        axes[0].set_axis_off()
    for number, (ax, s) in enumerate(zip(axes, series)):
        x = list(s.generations)
        for g in s.generations_decided_by(PERSON):  # a band behind every person-ranked generation
            ax.axvspan(g - 0.4, g + 0.4, color=PLOT_PERSON, alpha=0.15, linewidth=0)
        ax.fill_between(x, s.worst, s.best, color=PLOT_MEASURE, alpha=0.10, linewidth=0)
        ax.plot(x, s.best, color="#15803d", linewidth=1.6, label="best")
        ax.plot(x, s.mean, color=PLOT_MEASURE, linewidth=2.2, label="mean")
        ax.plot(x, s.worst, color="#b91c1c", linewidth=1.6, label="worst")
        for kind, style in MARKERS.items():
            points = [(g, m) for g, m, d in zip(s.generations, s.mean, s.deciders) if d == kind]
            if points:
                ax.plot([p[0] for p in points], [p[1] for p in points], linestyle="none",
                        zorder=3, **style)  # type: ignore[arg-type]
        ax.set_title(f"{s.measure}: best, mean and worst per generation", loc="left", fontsize=12)
        ax.set_xlabel("generation")
        ax.set_ylabel(s.measure)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if len(x) == 1:
            ax.set_xlim(x[0] - 1, x[0] + 1)
        ax.grid(True, alpha=0.3)
        if number == 0:  # one legend serves every panel
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=9)
    data = io.BytesIO()
    figure.savefig(data, format="png", metadata={"Software": None, INPUTS_KEY: key})
    atomic.write_bytes(path, data.getvalue())


def write_fitness_plot(layout: Layout, history: Sequence[GenerationStats],
                       measures: Sequence[str] | None = None) -> bool:
    """Draw fitness.png unless an up-to-date one exists; True when drawn."""
    names = list(measures) if measures is not None else plotted_measures(history)
    series = [fitness_series(history, name) for name in names]
    key = _digest({"version": DRAWING_VERSION, "series": [vars(s) for s in series]})
    if stored_key(layout.fitness_plot) == key:
        return False
    draw_fitness(series, layout.fitness_plot, key)
    return True


# -- the gallery page ----------------------------------------------------------------------------

def _link(target: Path, folder: Path) -> str:
    """A relative URL from ``folder`` to ``target`` (works from file://)."""
    return quote(Path(os.path.relpath(target, folder)).as_posix())


@dataclass(frozen=True)
class PictureView:
    id: str
    src: str | None
    file_name: str | None
    rank: int | None
    decided_by: str | None
    by_user: bool
    scores: list[tuple[str, str]]
    origin: str
    parents: tuple[str, ...]
    in_lineage: bool


@dataclass(frozen=True)
class GenerationView:
    number: int
    name: str
    anchor: str
    kind: str
    status: str
    summary: str
    spreads: list[tuple[str, str]]
    sheet: str | None
    folder: str
    pictures: list[PictureView]
    problems: tuple[str, ...]
    new_renders: int | None


def _picture_view(g: Generation, gid: str, folder: Path, lineage: set[str]) -> PictureView:
    picture = g.pictures.get(gid)
    entry = g.entry(gid)
    return PictureView(
        gid, None if picture is None else _link(picture, folder),
        None if picture is None else picture.name,
        None if entry is None else entry.rank,
        None if entry is None else decider_label(entry.decided_by),
        entry is not None and entry.decided_by == USER, _score_parts(g, gid),
        g.origins.get(gid, ""), g.parents.get(gid, ()), gid in lineage)


def _generation_view(layout: Layout, g: Generation, lineage: set[str]) -> GenerationView:
    folder = layout.report_dir
    spreads = [(name, "best {} · mean {} · worst {}".format(
        format_score(s.best), format_score(s.mean), format_score(s.worst)))
        for name, s in g.stats.raw.items()]
    sheet = layout.contact_sheet(g.number)
    kind = g.ranking.kind
    if g.ranking.status == PENDING:
        kind = "pending"
    return GenerationView(
        g.number, g.name, g.name, kind, g.ranking.status, ranking_summary(g), spreads,
        _link(sheet, folder) if g.ids else None,
        Path(os.path.relpath(layout.render_dir(g.number), layout.root)).as_posix(),
        [_picture_view(g, gid, folder, lineage) for gid in g.ordered_ids()],
        g.problems, g.stats.new_renders)


def render_gallery(layout: Layout, generations: Sequence[Generation]) -> str:
    """The HTML text of index.html."""
    from jinja2 import Environment, FileSystemLoader, StrictUndefined

    found = best_lineage(generations)
    best, levels = found if found is not None else (None, [])
    lineage = {gid for _, ids in levels for gid in ids}
    views = [_generation_view(layout, g, lineage) for g in generations]
    by_id = {p.id: p for v in views for p in v.pictures}
    latest = views[-1] if views else None
    environment = Environment(loader=FileSystemLoader(str(TEMPLATES_DIR)), autoescape=True,
                              undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                              keep_trailing_newline=True)
    template = environment.get_template(GALLERY_TEMPLATE)
    return template.render(
        run_name=layout.root.resolve().name, generations=list(reversed(views)), latest=latest,
        best=best, lineage=[(number, [by_id[gid] for gid in ids if gid in by_id])
                            for number, ids in levels],
        fitness=_link(layout.fitness_plot, layout.report_dir),
        history=_link(layout.history_table, layout.report_dir),
        colours={"person": PLOT_PERSON, "measure": PLOT_MEASURE, "undecided": PLOT_UNDECIDED})


# -- the whole report ----------------------------------------------------------------------------

def write_report(layout: Layout, measures: Sequence[str] | None = None,
                 thumb_width: int = THUMB_WIDTH) -> ReportPaths:
    """Write (or bring up to date) ``renders/report/`` for a run.

    Args:
        layout: the run folder.
        measures: the raw measures to plot (default: those the run was scored by).
        thumb_width: width of a picture on the contact sheets, in pixels.

    Returns:
        The report's paths, and which files were written.

    Raises:
        LayoutError: the run has no generation, or a damaged scores / render manifest.
        GenomeError: a genome file cannot be read.
        RankingError: a damaged ranking.tsv.
    """
    numbers = layout.generations()
    if not numbers:
        raise LayoutError("no generation yet (run `evoscape init` first)", layout.genomes_dir)
    generations = [gather_generation(layout, n) for n in numbers]
    history = [g.stats for g in generations]
    written: list[Path] = []
    sheets: dict[int, Path] = {}
    for g in generations:
        if not g.ids:
            continue
        sheets[g.number] = layout.contact_sheet(g.number)
        if write_contact_sheet(layout, g, thumb_width):
            written.append(sheets[g.number])
    if write_fitness_plot(layout, history, measures):
        written.append(layout.fitness_plot)
    if atomic.write_if_changed(layout.history_table, format_history(history).encode("utf-8")):
        written.append(layout.history_table)
    page = render_gallery(layout, generations)
    if atomic.write_if_changed(layout.gallery_page, page.encode("utf-8")):
        written.append(layout.gallery_page)
    newest = _newest_input(layout, generations)
    for path in [*sheets.values(), layout.fitness_plot, layout.history_table, layout.gallery_page]:
        if path not in written:
            _keep_newer(path, newest)
    return ReportPaths(layout.report_dir, layout.gallery_page, layout.fitness_plot,
                       layout.history_table, sheets, tuple(written))
