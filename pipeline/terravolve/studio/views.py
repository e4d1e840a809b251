"""What the studio's pages show: a generation's cards, a genome's genes against its parents,
two pictures side by side, the favourites and the exports."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from markupsafe import Markup

from terravolve.core.errors import TerravolveError, error_lines
from terravolve.core.paths import Layout, is_genome_id, parse_genome_id
from terravolve.export.picture import Export, list_exports, list_flyovers
from terravolve.model.genes import GeneSpec, display_value, step_value
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.model.sharecode import share_code_or_none
from terravolve.rank.favourites import favourites_or_none
from terravolve.render.settings import format_size
from terravolve.report.gather import Generation, gather_generation, ranking_summary, score_parts
from terravolve.report.history import diversity_text, generation_stats
from terravolve.report.lineage import ancestry, descendants, lineage_svg
from terravolve.studio.pictures import (
    SHEET_CELLS,
    Cell,
    picture_version,
    sheet_cell,
    sheet_pictures,
    sheet_version,
    versioned,
)

#: Reads a genome file (the studio passes one that keeps what it read).
GenomeReader = Callable[[Path], Genome]


def picture_url(gid: str, picture: Path | None) -> str | None:
    """The picture's address: by id, with a version from its file so a browser may cache it for good."""
    return versioned(f"/picture/{gid}", picture_version(picture))


def thumbnail_url(gid: str, picture: Path | None) -> str | None:
    """The address of the picture's thumbnail (the same version as the picture's)."""
    return versioned(f"/thumbnail/{gid}", picture_version(picture))


def export_url(export: Export) -> str | None:
    """An export's address: by its name in exports/ (looked up there, never opened as a path)."""
    return versioned(f"/export/{export.path.name}", picture_version(export.path))


@dataclass(frozen=True)
class Card:
    """One picture of a generation's grid."""

    id: str
    src: str | None
    #: The thumbnail the grid shows (``src`` is the picture, for the large view).
    thumb: str | None
    file_name: str | None
    #: The place the person gave it (renamed, tagged, ranking.txt), if any.
    user_rank: int | None
    #: Its place in the ranking shown (the person's, then the measure's hint).
    rank: int | None
    decided_by: str
    measure_rank: int | None
    scores: list[tuple[str, str]]
    parents: tuple[str, ...]
    #: A favourite of the person's (renders/keep.txt, ``terravolve keep``).
    kept: bool = False
    #: The grid shows the thumbnail as this cell of the sheet at ``sheet`` (None: no picture).
    cell: Cell | None = None
    sheet: str | None = None
    #: The quality it was rendered in (renders.tsv), so the large view scales a draft's pixels crisply.
    quality: str | None = None


@dataclass(frozen=True)
class GenerationPage:
    number: int
    generations: list[int]
    latest: int
    #: Not bred from yet: the person can still rank it.
    editable: bool
    summary: str
    measure: str | None
    problems: list[str]
    cards: list[Card]
    #: The generation's gene and picture diversity, as a line (None: not measured).
    diversity: str | None = None
    #: The generation whose ranks are frozen while a breed runs from it (and those after it).
    frozen: bool = False
    #: The cards after the first ``eager`` load their pictures only when scrolled near (a 1366x900
    #: window shows 10 to 15 cards): they do not hold up the first page's load.
    eager: int = SHEET_CELLS


def sheet_url(generation: int, block: int, version: str | None) -> str | None:
    """The address of a generation's sheet of thumbnails ``block``, with its version."""
    return versioned(f"/sheet/{generation}/{block}", version)


#: Whether sheet ``block`` of a generation is made at a version (studio.pictures.Sheets.ready).
SheetReady = Callable[[int, int, str], bool]


def sheets_of(g: Generation, ready: SheetReady | None = None) -> dict[str, tuple[Cell, str]]:
    """Genome id → its cell and the address of its sheet, for the ids that have a picture (and, given
    ``ready``, whose sheet is made: a card of a sheet not made yet shows its picture itself, so a
    page never waits for a sheet to be made)."""
    found: dict[str, tuple[Cell, str]] = {}
    urls: dict[int, str | None] = {}
    for index, gid in enumerate(g.ids):
        cell = sheet_cell(index)
        if cell.block not in urls:
            version = sheet_version(sheet_pictures(g.ids, g.pictures, cell.block))
            made = version is not None and (ready is None or ready(g.number, cell.block, version))
            urls[cell.block] = sheet_url(g.number, cell.block, version) if made else None
        url = urls[cell.block]
        if url is not None and picture_version(g.pictures.get(gid)) is not None:
            found[gid] = (cell, url)
    return found


def _card(g: Generation, gid: str, kept: set[str] | frozenset[str] = frozenset(),
          sheets: dict[str, tuple[Cell, str]] | None = None, qualities: dict[str, str] | None = None) -> Card:
    picture = g.pictures.get(gid)
    entry = g.ranking.entries.get(gid)
    by_person = entry is not None and entry.decider.by_person
    cell, sheet = (sheets or {}).get(gid, (None, None))
    return Card(gid, picture_url(gid, picture), thumbnail_url(gid, picture), None if picture is None else picture.name,
                entry.rank if entry is not None and by_person else None,
                entry.rank if entry is not None else None,
                "" if entry is None else entry.decider.label,
                g.scores.rank_of(gid) if g.scores is not None and gid in g.scores.ids else None,
                score_parts(g, gid), g.parents.get(gid, ()), gid in kept, cell, sheet,
                (qualities or {}).get(gid))


def rendered_qualities(layout: Layout, generation: int) -> dict[str, str]:
    """Genome id → the quality its picture was rendered in, as the render manifest records it (none
    when it records none: no manifest, one of format 1, a damaged one)."""
    from terravolve.render.manifest import read_render_manifest

    try:
        entries = read_render_manifest(layout, generation) or []
    except TerravolveError:
        return {}
    return {entry.id: entry.quality for entry in entries if entry.quality}


def generation_page(layout: Layout, number: int, *, read: GenomeReader = read_genome,
                    ready: SheetReady | None = None, frozen: int | None = None,
                    diversity: Callable[[Layout, int], str | None] | None = None) -> GenerationPage:
    """A generation's grid: in id order while it can be ranked (cards stay put), else best first.

    The agreement line is not on it (it fits taste models: the page fetches it afterwards,
    agreement_line); ``frozen`` is the generation a breed runs from, whose ranks (and those of
    every later one) cannot change until it ends; ``diversity`` makes the diversity line (the
    studio passes one that keeps it)."""
    g = gather_generation(layout, number, read, diversity=False)
    generations = layout.generations()
    editable = not layout.bred_ranking_file(number).is_file()
    order = list(g.ids) if editable else g.ordered_ids()
    problems = [line for problem in g.problems for line in error_lines(problem)]
    kept, keep_problem = favourites_or_none(layout)
    if keep_problem is not None:
        problems += error_lines(keep_problem)
    sheets = sheets_of(g, ready)
    qualities = rendered_qualities(layout, number)
    return GenerationPage(number, generations, generations[-1], editable, ranking_summary(g),
                          None if g.scores is None else g.scores.measure, problems,
                          [_card(g, gid, kept, sheets, qualities) for gid in order],
                          (diversity or diversity_line)(layout, number),
                          editable and frozen is not None and number >= frozen)


def diversity_line(layout: Layout, number: int) -> str | None:
    """The generation's diversity as the history measures it, one line (None: not measured)."""
    return diversity_text(generation_stats(layout, number))


def diversity_inputs(layout: Layout, number: int) -> list[Path]:
    """The folders a generation's diversity is read from: its genomes and its pictures."""
    return [layout.generation_dir(number), layout.render_dir(number)]


@dataclass(frozen=True)
class LineageNode:
    """One genome of a family tree, as the page lists it under the drawing."""

    id: str
    generation: int
    summary: str
    href: str


@dataclass(frozen=True)
class LineagePage:
    id: str
    generation: int
    generations: list[int]
    latest: int
    #: ANCESTRY or DESCENDANTS.
    direction: str
    svg: Markup
    nodes: list[LineageNode]
    missing: list[str]


def lineage_page(layout: Layout, gid: str, *, down: bool = False) -> LineagePage:
    """A genome's ancestry (or, ``down``, its descendants) drawn as a tree of thumbnails.

    Raises:
        LayoutError, GenomeError: no such genome, or an unreadable file on the way.
    """
    family = descendants(layout, gid) if down else ancestry(layout, gid)
    pictures: dict[str, Path] = {}
    for number in sorted({s.generation for s in family.steps.values()}):
        pictures.update(layout.pictures_by_id(number))
    svg = lineage_svg(family, link=lambda g: f"/genome/{g}",
                      image=lambda g: thumbnail_url(g, pictures.get(g)),
                      has_picture=lambda g: picture_version(pictures.get(g)) is not None)
    generation, _ = parse_genome_id(gid)
    generations = layout.generations()
    nodes = [LineageNode(step.id, step.generation, step.summary, f"/genome/{step.id}")
             for _, ids in family.rows() for step in (family.steps[i] for i in ids)]
    return LineagePage(gid, generation, generations, generations[-1], family.direction,
                       Markup(svg), nodes, list(family.missing))


def agreement_line(layout: Layout) -> str | None:
    """One line on how far each measure, and the taste model, agree with the person's rankings.

    Kendall's τ (-1..1) averaged over the generations the person ranked; the
    taste model predicts each of them from the others. None when the person
    ranked nothing (or a ranking cannot be read: the page shows that problem).
    """
    from terravolve.rank.taste import agreement

    try:
        results = agreement(layout)
    except TerravolveError:
        return None
    if not results:
        return None

    def mean(values: list[float | None]) -> float | None:
        known = [v for v in values if v is not None]
        return sum(known) / len(known) if known else None

    names = list(dict.fromkeys(name for r in results for name in r.measures))
    taus = {name: mean([r.measures.get(name) for r in results]) for name in names}
    parts = [f"{name} τ = {tau:+.2f}" for name, tau in sorted(
        ((n, t) for n, t in taus.items() if t is not None), key=lambda item: -item[1])]
    taste = mean([r.taste for r in results])
    count = f"the {len(results)} generations you ranked" if len(results) > 1 else "the generation you ranked"
    line = f"Over {count}, the measures agree with you (Kendall's τ, −1..1): " + ", ".join(parts or ["none scored"])
    if taste is not None:
        line += f"; your taste model, predicting each from the others: τ = {taste:+.2f}"
    return line + "."


def agreement_inputs(layout: Layout) -> list[Path]:
    """The folders the agreement line is read from: every generation's genomes and render folder
    (pictures renamed or tagged, ranking.txt, ranking.tsv, scores.tsv)."""
    generations = layout.generations()
    return [layout.generation_dir(n) for n in generations] + [layout.render_dir(n) for n in generations]


@dataclass(frozen=True)
class ParentGene:
    id: str
    code: int | None
    differs: bool


#: What a genes table marks on a gene, from the genome's recorded origin, and how it says it.
MARK_LABELS = {"crossed": "from the other parent", "mutated": "mutated", "swept": "swept",
               "locked": "locked"}


@dataclass(frozen=True)
class GeneRow:
    name: str
    unit: str
    value: str
    code: int
    range: str
    static: bool
    parents: list[ParentGene]
    #: What the genome's origin records of this gene (keys of MARK_LABELS), on a genome's page.
    marks: tuple[str, ...] = ()
    #: Locked now, for every later breeding (genomes/locks.toml).
    locked: bool = False

    @property
    def changed(self) -> bool:
        """Differs from every parent it has (a comparison of values; the marks read the origin)."""
        return bool(self.parents) and all(p.differs for p in self.parents)


def origin_marks(genome: Genome, parents: Sequence[Genome | None]) -> dict[str, tuple[str, ...]]:
    """Each gene's marks from the genome's recorded origin: ``crossed`` (a crossover took bits of
    it from the second parent that differ from the first's), ``mutated`` (a mutation changed a
    bit of it; ``swept`` for a sweep's gene), ``locked`` (locked when it was made)."""
    from terravolve.ga.breed import recorded_locks
    from terravolve.ga.crossover import recorded_swap
    from terravolve.ga.mutation import locked_mask, parse_flips

    marks: dict[str, list[str]] = {name: [] for name in genome.gene_names}
    locked = recorded_locks(genome.origin)
    evolved = genome.evolved_mask() & ~locked_mask(genome, locked)
    own = parents[0] if parents else None
    other = parents[1] if len(parents) > 1 else None
    for operation in genome.origin.operations:
        try:
            if operation.name == "crossover":
                swap = recorded_swap(operation, evolved).tolist()
                for index, name in enumerate(genome.gene_names):
                    differs = (own is None or other is None or name not in other.gene_names
                               or (own.code(name) ^ other.code(name)) & swap[index])
                    if swap[index] and differs:
                        marks[name].append("crossed")
            elif operation.name == "mutation":
                kind = "swept" if operation.param("kind") == "sweep" else "mutated"
                for index, _ in parse_flips(operation.param("bits") or "", genome.gene_names):
                    if kind not in marks[genome.gene_names[index]]:
                        marks[genome.gene_names[index]].append(kind)
        except ValueError:
            continue  # a record this version cannot read marks nothing
    for name in locked:
        marks[name].append("locked")
    return {name: tuple(found) for name, found in marks.items()}


@dataclass(frozen=True)
class ExportLink:
    """One exported picture of a genome, as the pages list it."""

    id: str
    name: str
    href: str | None
    size: str
    quality: str


@dataclass(frozen=True)
class GenomePage:
    id: str
    generation: int
    generations: list[int]
    latest: int
    origin: str
    seed: int | None
    operations: list[str]
    src: str | None
    parents: list[str]
    children: list[str]
    genes: list[GeneRow]
    #: A favourite (renders/keep.txt).
    kept: bool = False
    #: Its exports (``terravolve export``), and whether one is final to compare the picture with.
    exports: tuple[ExportLink, ...] = ()
    has_final: bool = False
    #: ``g0003-07 of run /runs/a`` for a genome copied from outside the run (a branch).
    branched: str | None = None
    #: Its share code (model.sharecode; None for a profile without one).
    share_code: str | None = None
    #: The locks file's problem, if it cannot be read (the genes table then shows no locks).
    locks_problem: str | None = None
    #: The gene a sweep varied to make it (its generation is then a sweep's row), else None.
    swept: str | None = None
    #: The quality its picture was rendered in (None: unknown).
    quality: str | None = None


def _range(spec: GeneSpec) -> str:
    if spec.static:
        return f"static {display_value(spec.minimum)}"
    return f"{display_value(spec.minimum)} … {display_value(spec.maximum)}"


def _genome_or_none(layout: Layout, gid: str, read: GenomeReader) -> Genome | None:
    path = layout.genome_file(gid)
    return read(path) if path.is_file() else None


def gene_rows(genome: Genome, parents: Sequence[tuple[str, Genome | None]], *,
              marks: dict[str, tuple[str, ...]] | None = None, locks: Sequence[str] = ()) -> list[GeneRow]:
    """Each gene's value, code and range, with each parent's code and whether it differs, the
    origin's ``marks`` (origin_marks) and whether it is locked now."""
    rows = []
    for spec, code in zip(genome.specs, genome.codes, strict=True):
        # by name: a parent of another profile may lack a gene (no code to compare)
        codes = [None if parent is None or spec.name not in parent.gene_names else parent.code(spec.name)
                 for _, parent in parents]
        compared = [ParentGene(pid, parent_code, parent_code is not None and parent_code != code)
                    for (pid, _), parent_code in zip(parents, codes, strict=True)]
        rows.append(GeneRow(spec.name, spec.unit, step_value(genome.values[spec.name], spec), code,
                            _range(spec), spec.static, compared, (marks or {}).get(spec.name, ()),
                            spec.name in locks))
    return rows


def _children(layout: Layout, gid: str, generation: int, read: GenomeReader,
              branch: bool = False) -> list[str]:
    """The genomes bred from ``gid``: in the next generation, and beside a branch's copy in its own."""
    found = [generation + 1] + ([generation] if branch else [])
    return sorted(child.id for number in found if number in layout.generations()
                  for path in layout.genome_files(number)
                  if is_genome_id(path.stem) and gid in (child := read(path)).origin.parents
                  and child.origin.kind != "branch")  # a branch's parent is in another run


def _export_link(export: Export) -> ExportLink:
    return ExportLink(export.id, export.path.name, export_url(export), format_size(export.size), export.quality)


def genome_page(layout: Layout, gid: str, read: GenomeReader = read_genome) -> GenomePage:
    """A genome's genes against its parents, with links to parents, children and exports.

    Raises:
        LayoutError, GenomeError: no such genome, or an unreadable file.
    """
    generation, _ = parse_genome_id(gid)
    genome = read(layout.genome_file(gid))
    branched = genome.origin.branched_from()  # its parent is in another run
    parent_ids = [] if branched else list(dict.fromkeys(genome.origin.parents))
    parents = [(pid, _genome_or_none(layout, pid, read)) for pid in parent_ids]
    pictures = layout.pictures_by_id(generation)
    generations = layout.generations()
    operations = [op.name + (" (" + ", ".join(f"{k}={v}" for k, v in op.params) + ")" if op.params else "")
                  for op in genome.origin.operations]
    kept, _ = favourites_or_none(layout)
    exports = [e for e in list_exports(layout) if e.id == gid]
    locks, locks_problem = _locks_or_problem(layout)
    return GenomePage(gid, generation, generations, generations[-1], genome.origin.kind,
                      genome.origin.seed, operations, picture_url(gid, pictures.get(gid)), parent_ids,
                      _children(layout, gid, generation, read, branched is not None),
                      gene_rows(genome, parents, marks=origin_marks(genome, [p for _, p in parents]), locks=locks),
                      gid in kept, tuple(_export_link(e) for e in exports),
                      final_export(exports, pictures.get(gid)) is not None and gid in pictures, branched,
                      share_code_or_none(genome), locks_problem, swept_gene(genome),
                      rendered_quality(layout, gid))


def swept_gene(genome: Genome) -> str | None:
    from terravolve.run.steering import swept_gene as swept

    return swept(genome)


def _locks_or_problem(layout: Layout) -> tuple[tuple[str, ...], str | None]:
    from terravolve.run.locks import read_locks

    try:
        return read_locks(layout), None
    except TerravolveError as exc:
        return (), " ".join(error_lines(exc))


@dataclass(frozen=True)
class Side:
    """One picture of a side-by-side view."""

    id: str
    src: str | None
    label: str
    #: The quality of the picture (None: unknown), for the large view's scaling.
    quality: str | None = None


@dataclass(frozen=True)
class ComparePage:
    title: str
    sides: tuple[Side, Side]
    #: The left genome's genes against the right's (none when both sides are one genome).
    genes: list[GeneRow]
    generations: list[int]
    latest: int
    #: The generation the pages belong to (the bar marks it).
    generation: int


def compare_page(layout: Layout, left: str, right: str, *, read: GenomeReader = read_genome) -> ComparePage:
    """Two genomes side by side: pictures, and the genes of the left against the right."""
    a, b = genome_page(layout, left, read), genome_page(layout, right, read)
    rows = gene_rows(read(layout.genome_file(left)), [(right, read(layout.genome_file(right)))])
    return ComparePage(f"{left} and {right}", (Side(left, a.src, left, a.quality), Side(right, b.src, right, b.quality)),
                       rows, a.generations, a.latest, a.generation)


def final_export(exports: Sequence[Export], picture: Path | None) -> Export | None:
    """The final-quality export to set beside a picture: one at the picture's size if there is,
    else the smallest; None when the genome has no final export."""
    from terravolve.core.images import image_size

    finals = [e for e in exports if e.quality == "final"]
    if not finals:
        return None
    try:
        size = image_size(picture) if picture is not None else None
    except TerravolveError:
        size = None
    return min(finals, key=lambda e: (e.size != size, e.size[0] * e.size[1]))


def rendered_quality(layout: Layout, gid: str) -> str | None:
    """The quality the genome's picture was rendered in, as the render manifest records it; None when
    it records none (no manifest, one of format 1, a failed render, or a damaged manifest)."""
    return rendered_qualities(layout, parse_genome_id(gid)[0]).get(gid)


def final_page(layout: Layout, gid: str, read: GenomeReader = read_genome) -> ComparePage | None:
    """A genome's picture as evolved beside its final export (None: not both exist)."""
    from terravolve.core.images import image_size

    generation, _ = parse_genome_id(gid)
    read(layout.genome_file(gid))  # a genome of the run, readable
    picture = layout.pictures_by_id(generation).get(gid)
    final = final_export([e for e in list_exports(layout) if e.id == gid], picture)
    if picture is None or final is None:
        return None
    quality = rendered_quality(layout, gid)
    try:
        size = image_size(picture)
        evolved = f"as evolved{'' if quality is None else f' ({quality})'}, {format_size(size)}"
    except TerravolveError as exc:
        evolved = f"as evolved ({exc.message})"
    generations = layout.generations()
    return ComparePage(f"{gid}: as evolved and final",
                       (Side(gid, picture_url(gid, picture), evolved, quality),
                        Side(gid, export_url(final), f"final export, {format_size(final.size)}", final.quality)),
                       [], generations, generations[-1], generation)


@dataclass(frozen=True)
class Keeper:
    """A favourite as the keepers page shows it."""

    id: str
    thumb: str | None
    exports: tuple[ExportLink, ...]
    #: Its fly-over videos (``export --flyover``).
    flyovers: tuple[ExportLink, ...] = ()


@dataclass(frozen=True)
class KeepersPage:
    generations: list[int]
    latest: int
    keepers: list[Keeper]
    #: Exports of genomes that are not (or no longer) favourites.
    others: list[ExportLink]
    problems: list[str]
    #: Every fly-over video of the run, favourite or not.
    flyovers: list[ExportLink] = field(default_factory=list)


def keepers_page(layout: Layout) -> KeepersPage:
    """The favourites (renders/keep.txt) with their thumbnails, and every export of the run."""
    from terravolve.rank.favourites import read_favourites

    problems: list[str] = []
    try:
        kept = read_favourites(layout)
    except TerravolveError as exc:
        kept, problems = [], error_lines(exc)
    exports = [_export_link(e) for e in list_exports(layout)]
    flyovers = [_export_link(e) for e in list_flyovers(layout)]
    keepers = []
    for gid in kept:
        generation, _ = parse_genome_id(gid)
        try:
            picture = layout.pictures_by_id(generation).get(gid) if generation in layout.generations() else None
        except TerravolveError:
            picture = None
        keepers.append(Keeper(gid, thumbnail_url(gid, picture), tuple(e for e in exports if e.id == gid),
                              tuple(f for f in flyovers if f.id == gid)))
    generations = layout.generations()
    return KeepersPage(generations, generations[-1], keepers, [e for e in exports if e.id not in kept],
                       problems, flyovers)


@dataclass(frozen=True)
class SweepCell:
    """One picture of a sweep's row: the genome, its thumbnail and the swept gene's value."""

    id: str
    src: str | None
    code: int
    value: str
    user_rank: int | None


@dataclass(frozen=True)
class SweepPage:
    number: int
    generations: list[int]
    latest: int
    #: The genome swept and its gene (None: the generation is no sweep's).
    source: str | None
    gene: str | None
    unit: str
    cells: list[SweepCell]
    #: Not bred from yet: a pick can still be made.
    editable: bool
    #: Every picture rendered (a pick breeds on at once).
    rendered: bool


def sweep_page(layout: Layout, number: int, *, read: GenomeReader = read_genome) -> SweepPage:
    """A sweep's generation as one row, by the swept gene's code, each picture with its value."""
    from terravolve.run.steering import swept_gene

    g = gather_generation(layout, number, read)
    genomes = [read(layout.genome_file(gid)) for gid in g.ids]
    gene = next((found for genome in genomes if (found := swept_gene(genome)) is not None), None)
    source = genomes[0].origin.parents[0] if gene is not None and genomes[0].origin.parents else None
    swept = genomes[0].specs[genomes[0].gene_names.index(gene)] if gene is not None else None
    unit = swept.unit if swept is not None else ""
    cells = []
    for genome in sorted(genomes, key=lambda x: (x.code(gene) if gene is not None else 0, x.id)):
        entry = g.ranking.entries.get(genome.id)
        by_person = entry is not None and entry.decider.by_person
        cells.append(SweepCell(genome.id, thumbnail_url(genome.id, g.pictures.get(genome.id)),
                               genome.code(gene) if gene is not None else 0,
                               step_value(genome.values[gene], swept) if gene is not None and swept is not None
                               else "",
                               entry.rank if entry is not None and by_person else None))
    generations = layout.generations()
    return SweepPage(number, generations, generations[-1], source, gene, unit, cells,
                     not layout.bred_ranking_file(number).is_file(),
                     all(cell.src is not None for cell in cells))
