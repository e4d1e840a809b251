"""What the studio's pages show: a generation's cards, a genome's genes against its parents."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.errors import TerravolveError, error_lines
from terravolve.genes import GeneSpec, format_value
from terravolve.genome import Genome
from terravolve.genome_xml import read_genome
from terravolve.keepers import keepers_or_none
from terravolve.paths import Layout, is_genome_id, parse_genome_id
from terravolve.report.gather import Generation, gather_generation, ranking_summary, score_parts


def picture_url(gid: str, picture: Path | None) -> str | None:
    """The picture's address: by id, with a version from its file so a browser may cache it for good."""
    if picture is None:
        return None
    try:
        stat = picture.stat()
    except OSError:
        return None
    return f"/picture/{gid}?v={stat.st_mtime_ns:x}-{stat.st_size:x}"


@dataclass(frozen=True)
class Card:
    """One picture of a generation's grid."""

    id: str
    src: str | None
    file_name: str | None
    #: The place the user gave it (renamed, tagged, ranking.txt), if any.
    user_rank: int | None
    #: Its place in the ranking shown (the user's, then the measure's hint).
    rank: int | None
    decided_by: str
    measure_rank: int | None
    scores: list[tuple[str, str]]
    parents: tuple[str, ...]
    #: A favourite of the person's (renders/keep.txt, ``terravolve keep``).
    kept: bool = False


@dataclass(frozen=True)
class GenerationPage:
    number: int
    generations: list[int]
    latest: int
    #: Not bred from yet: the user can still rank it.
    editable: bool
    summary: str
    measure: str | None
    problems: list[str]
    cards: list[Card]
    #: How far the measures and the taste model agree with the person (None: nothing ranked by a person).
    agreement: str | None = None


def _card(g: Generation, gid: str, kept: set[str] | frozenset[str] = frozenset()) -> Card:
    picture = g.pictures.get(gid)
    entry = g.ranking.entries.get(gid)
    by_user = entry is not None and entry.decider.by_person
    return Card(gid, picture_url(gid, picture), None if picture is None else picture.name,
                entry.rank if entry is not None and by_user else None,
                entry.rank if entry is not None else None,
                "" if entry is None else entry.decider.label,
                g.scores.rank_of(gid) if g.scores is not None and gid in g.scores.ids else None,
                score_parts(g, gid), g.parents.get(gid, ()), gid in kept)


def generation_page(layout: Layout, number: int) -> GenerationPage:
    """A generation's grid: in id order while it can be ranked (cards stay put), else best first."""
    g = gather_generation(layout, number)
    generations = layout.generations()
    editable = not layout.decision_file(number).is_file()
    order = list(g.ids) if editable else g.ordered_ids()
    problems = [line for problem in g.problems for line in error_lines(problem)]
    kept, keep_problem = keepers_or_none(layout)
    if keep_problem is not None:
        problems += error_lines(keep_problem)
    return GenerationPage(number, generations, generations[-1], editable, ranking_summary(g),
                          None if g.scores is None else g.scores.measure, problems,
                          [_card(g, gid, kept) for gid in order], agreement_line(layout))


def agreement_line(layout: Layout) -> str | None:
    """One line on how far each measure, and the taste model, agree with the person's rankings.

    Kendall's τ (-1..1) averaged over the generations the person ranked; the
    taste model predicts each of them from the others. None when the person
    ranked nothing (or a ranking cannot be read: the page shows that problem).
    """
    from terravolve.taste import agreement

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


@dataclass(frozen=True)
class ParentGene:
    id: str
    code: int | None
    differs: bool


@dataclass(frozen=True)
class GeneRow:
    name: str
    unit: str
    value: str
    code: int
    range: str
    static: bool
    parents: list[ParentGene]

    @property
    def changed(self) -> bool:
        """Differs from every parent it has: a mutation, not a crossover."""
        return bool(self.parents) and all(p.differs for p in self.parents)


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


def _range(spec: GeneSpec) -> str:
    if spec.static:
        return f"static {format_value(spec.minimum)}"
    return f"{format_value(spec.minimum)} … {format_value(spec.maximum)}"


def _genome_or_none(layout: Layout, gid: str) -> Genome | None:
    path = layout.genome_file(gid)
    return read_genome(path) if path.is_file() else None


def gene_rows(genome: Genome, parents: Sequence[tuple[str, Genome | None]]) -> list[GeneRow]:
    """Each gene's value, code and range, with each parent's code and whether it differs."""
    rows = []
    for spec, code in zip(genome.specs, genome.codes):
        # by name: a parent of another profile may lack a gene (no code to compare)
        codes = [None if parent is None or spec.name not in parent.gene_names else parent.code(spec.name)
                 for _, parent in parents]
        compared = [ParentGene(pid, parent_code, parent_code is not None and parent_code != code)
                    for (pid, _), parent_code in zip(parents, codes)]
        rows.append(GeneRow(spec.name, spec.unit, format_value(genome.values[spec.name]), code,
                            _range(spec), spec.static, compared))
    return rows


def _children(layout: Layout, gid: str, generation: int) -> list[str]:
    if generation + 1 not in layout.generations():
        return []
    return sorted(child.id for path in layout.genome_files(generation + 1)
                  if is_genome_id(path.stem) and gid in (child := read_genome(path)).origin.parents)


def genome_page(layout: Layout, gid: str) -> GenomePage:
    """A genome's genes against its parents, with links to parents and children.

    Raises:
        LayoutError, GenomeError: no such genome, or an unreadable file.
    """
    generation, _ = parse_genome_id(gid)
    genome = read_genome(layout.genome_file(gid))
    parent_ids = list(dict.fromkeys(genome.origin.parents))
    parents = [(pid, _genome_or_none(layout, pid)) for pid in parent_ids]
    pictures = layout.pictures_by_id(generation)
    generations = layout.generations()
    operations = [op.name + (" (" + ", ".join(f"{k}={v}" for k, v in op.params) + ")" if op.params else "")
                  for op in genome.origin.operations]
    return GenomePage(gid, generation, generations, generations[-1], genome.origin.kind,
                      genome.origin.seed, operations, picture_url(gid, pictures.get(gid)), parent_ids,
                      _children(layout, gid, generation), gene_rows(genome, parents))


@dataclass(frozen=True)
class ComparePage:
    left: GenomePage
    right: GenomePage
    genes: list[GeneRow]
    generations: list[int]
    latest: int


def compare_page(layout: Layout, left: str, right: str) -> ComparePage:
    """Two genomes side by side: pictures, and the genes of the left against the right."""
    a, b = genome_page(layout, left), genome_page(layout, right)
    rows = gene_rows(read_genome(layout.genome_file(left)),
                     [(right, read_genome(layout.genome_file(right)))])
    return ComparePage(a, b, rows, a.generations, a.latest)
