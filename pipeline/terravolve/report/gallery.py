"""The gallery page: a static index.html to open from file://."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from markupsafe import Markup

from terravolve.core.errors import TerravolveError
from terravolve.core.paths import FLYOVER_MOVIE, GALLERY_TEMPLATE, Layout
from terravolve.core.templates import template_environment
from terravolve.model.genome import Origin
from terravolve.rank.favourites import favourites_or_none
from terravolve.render.settings import format_size
from terravolve.report.gather import PENDING, Generation, best_lineage, format_score, ranking_summary, score_parts
from terravolve.report.history import MEASURE, PERSON, UNDECIDED, diversity_text
from terravolve.report.lineage import ancestry, lineage_svg
from terravolve.report.plot import PLOT_MEASURE, PLOT_PERSON, PLOT_UNDECIDED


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
    by_person: bool
    scores: list[tuple[str, str]]
    origin: str
    parents: tuple[str, ...]
    in_lineage: bool
    #: A favourite of the person's (renders/keep.txt).
    kept: bool = False
    #: Where a genome copied from outside the run came from (``terravolve branch``).
    branched: BranchView | None = None


@dataclass(frozen=True)
class BranchView:
    """The genome a branch copied: its id, the run (or file) it is in, and a link to it."""

    id: str
    where: str
    name: str
    path: str
    href: str | None


def _branch_view(origin: Origin, folder: Path) -> BranchView:
    """A branch's source; the link goes to the gallery of its run, at the genome."""
    gid = origin.parents[0]
    if origin.source_run is not None:
        source = Layout(Path(origin.source_run))
        return BranchView(gid, "run", source.root.name, origin.source_run,
                          f"{_link(source.gallery_page, folder)}#{gid}")
    path = Path(origin.source_file or "")
    return BranchView(gid, "file", path.name, str(path), _link(path, folder))


@dataclass(frozen=True)
class ExportView:
    """One exported picture (exports/), linked from the gallery."""

    id: str
    href: str
    name: str
    size: str
    quality: str


@dataclass(frozen=True)
class FlyoverView:
    """One fly-over video (exports/), played in the gallery."""

    id: str
    href: str
    name: str
    size: tuple[int, int]
    quality: str
    seconds: str
    fps: str


def _flyover_timing(path: Path) -> tuple[str, str]:
    """A fly-over's seconds and frame rate, as its name gives them."""
    match = FLYOVER_MOVIE.fullmatch(path.name)
    return (match["seconds"], match["fps"]) if match is not None else ("?", "?")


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
    #: Its gene and picture diversity, one line (None: not measured).
    diversity: str | None = None


def _picture_view(layout: Layout, g: Generation, gid: str, folder: Path, lineage: set[str],
                  kept: frozenset[str] = frozenset()) -> PictureView:
    picture = g.pictures.get(gid)
    entry = g.entry(gid)
    # by id (report/pictures/), so that renaming the picture later breaks no link
    linked = layout.report_picture(gid)
    src = None if picture is None else _link(linked if linked.is_file() else picture, folder)
    return PictureView(
        gid, src,
        None if picture is None else picture.name,
        None if entry is None else entry.rank,
        None if entry is None else entry.decider.label,
        entry is not None and entry.decider.by_person, score_parts(g, gid),
        g.origins.get(gid, ""), g.parents.get(gid, ()), gid in lineage, gid in kept,
        _branch_view(g.branches[gid], folder) if gid in g.branches else None)


def _generation_view(layout: Layout, g: Generation, lineage: set[str],
                     kept: frozenset[str] = frozenset()) -> GenerationView:
    folder = layout.report_dir
    spreads = [(name, f"best {format_score(s.best)} · mean {format_score(s.mean)} · worst {format_score(s.worst)}")
        for name, s in g.stats.raw.items()]
    sheet = layout.contact_sheet(g.number)
    kind: str = g.ranking.kind
    if g.ranking.status == PENDING:
        kind = PENDING
    return GenerationView(
        g.number, g.name, g.name, kind, g.ranking.status, ranking_summary(g), spreads,
        _link(sheet, folder) if g.ids else None,
        Path(os.path.relpath(layout.render_dir(g.number), layout.root)).as_posix(),
        [_picture_view(layout, g, gid, folder, lineage, kept) for gid in g.ordered_ids()],
        g.problems, g.stats.new_renders, diversity_text(g.stats))


def _tree_svg(layout: Layout, best: str | None, by_id: dict[str, PictureView]) -> Markup | None:
    """The family tree of the best, each node its picture, linked to it (None: no best, or its
    genome cannot be read: the generation's own problems say why)."""
    if best is None:
        return None
    try:
        family = ancestry(layout, best)
    except TerravolveError:
        return None

    def src(gid: str) -> str | None:
        view = by_id.get(gid)
        return None if view is None else view.src
    return Markup(lineage_svg(family, link=lambda g: src(g) or f"#{g}", image=src,
                              has_picture=lambda g: src(g) is not None))


def render_gallery(layout: Layout, generations: Sequence[Generation]) -> str:
    """The HTML text of index.html."""
    found = best_lineage(generations)
    best, levels = found if found is not None else (None, [])
    lineage = {gid for _, ids in levels for gid in ids}
    kept, keep_problem = favourites_or_none(layout)
    views = [_generation_view(layout, g, lineage, frozenset(kept)) for g in generations]
    exports = [ExportView(gid, _link(path, layout.report_dir), path.name, format_size(size), quality)
               for path, gid, size, quality in layout.export_files()]
    flyovers = [FlyoverView(gid, _link(path, layout.report_dir), path.name, size, quality, *_flyover_timing(path))
                for path, gid, size, quality in layout.flyover_files()]
    by_id = {p.id: p for v in views for p in v.pictures}
    latest = views[-1] if views else None
    template = template_environment(html=True).get_template(GALLERY_TEMPLATE)
    return template.render(
        run_name=layout.root.resolve().name, generations=list(reversed(views)), latest=latest,
        best=best, tree=_tree_svg(layout, best, by_id), kept=sorted(kept), keep_problem=keep_problem, exports=exports,
        flyovers=flyovers, lineage=[(number, [by_id[gid] for gid in ids if gid in by_id])
                            for number, ids in levels],
        fitness=_link(layout.fitness_plot, layout.report_dir),
        agreement=_link(layout.agreement_plot, layout.report_dir) if layout.agreement_plot.is_file() else None,
        history=_link(layout.history_table, layout.report_dir),
        colours={PERSON: PLOT_PERSON, MEASURE: PLOT_MEASURE, UNDECIDED: PLOT_UNDECIDED})
