"""The run report ``renders/report/``: fitness plot, contact sheets, history table, gallery page.

``write_report`` writes, each file atomically:

- ``fitness.png``: best, mean and worst of each measure the run was scored by,
  per generation (the paper's Fig. 9 and 12); generations ranked by a person
  are marked apart from those ranked by a measure (matplotlib, Agg);
- ``history.tsv``: the numbers behind it (terravolve.report.history);
- ``gen-NNNN.png``: a contact sheet per generation, pictures best first in a
  4-column grid, each labelled with id, rank and scores (OpenImageIO);
- ``index.html``: a static gallery to open from ``file://`` (templates/gallery.html.j2);
- ``pictures/ID.png``: the gallery's links to the pictures, one per genome id (hard links, or
  copies where the filesystem has none), so a picture renamed to rank it keeps its place in
  the page until the next ``report``.

Only what changed is redrawn: the plot and each sheet carry a digest of their
inputs in a PNG text chunk, and are skipped when it matches. An unchanged
output older than the run's newest input is touched, so make sees it up to date.

Rankings shown: a generation bred from shows the ranking it was bred from
(``ranking.tsv``). The latest, not yet bred from, shows its effective ranking
as it stands: the person's picks so far (*pending*), the rest in the measure's
order; a ranking the person got wrong is shown as a problem, not raised.

The best genome of the run is rank 1 of the latest ranked generation (scores
of different generations need not compare: a person's taste moves, and the
``both`` measure is normalised per generation).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.core import atomic, tables
from terravolve.core.errors import LayoutError, TerravolveError
from terravolve.core.paths import Layout
from terravolve.rank.taste import agreement
from terravolve.report.gallery import render_gallery
from terravolve.report.gather import Generation, gather_generation
from terravolve.report.history import format_history
from terravolve.report.plot import write_agreement_plot, write_fitness_plot
from terravolve.report.sheets import THUMB_WIDTH, write_contact_sheet
from terravolve.report.stamps import newest_input


@dataclass(frozen=True)
class ReportPaths:
    """Where the report is, and which of its files this call wrote."""

    folder: Path
    index: Path
    fitness: Path
    history: Path
    sheets: Mapping[int, Path]
    written: tuple[Path, ...] = ()
    #: Every file the report is made of (what was written and what was up to date).
    files: tuple[Path, ...] = ()


def link_pictures(layout: Layout, generations: Sequence[Generation]) -> bool:
    """Bring ``report/pictures/`` to one link per picture of the run (by genome id); True when
    something changed. Links of pictures that are gone are removed."""
    changed = False
    wanted: set[str] = set()
    for g in generations:
        for gid, picture in g.pictures.items():
            if not picture.is_file() or picture.is_symlink():
                continue
            wanted.add(layout.report_picture(gid).name)
            changed |= atomic.link_file(picture, layout.report_picture(gid))
    folder = layout.report_pictures_dir
    if folder.is_dir() and not folder.is_symlink():
        for old in folder.iterdir():
            if old.name not in wanted:
                old.unlink(missing_ok=True)
                changed = True
    return changed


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
        raise LayoutError("no generation yet (run `terravolve init` first)", layout.genomes_dir)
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
    try:
        agreed = agreement(layout)
    except TerravolveError:  # a ranking that contradicts itself: the gallery shows the problem
        agreed = []
    if write_agreement_plot(layout, agreed):
        written.append(layout.agreement_plot)
    if tables.write_table(layout.history_table, format_history(history)):
        written.append(layout.history_table)
    link_pictures(layout, generations)  # links, not drawn: not among what was written
    page = render_gallery(layout, generations)
    if atomic.write_if_changed(layout.gallery_page, page.encode("utf-8")):
        written.append(layout.gallery_page)
    newest = newest_input(layout, generations)
    plots = [layout.fitness_plot, *([layout.agreement_plot] if agreed else [])]
    files = [*sheets.values(), *plots, layout.history_table, layout.gallery_page]
    for path in files:
        if path not in written:
            atomic.stamp_not_older(path, newest)
    return ReportPaths(layout.report_dir, layout.gallery_page, layout.fitness_plot,
                       layout.history_table, sheets, tuple(written), tuple(files))
