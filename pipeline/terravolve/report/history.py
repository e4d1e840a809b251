"""The run history: per generation, the spread of every measure, who ranked it, what was rendered.

Read from the files the stages leave behind: ``scores.tsv`` (the measures),
``ranking.tsv`` (the ranking a generation was bred from, and who decided it),
``renders.tsv`` (the render manifest), the genome files and pictures (its diversity: the
mean pairwise gene distance, ga.diversity, and picture distance, score.diversity). A
generation not bred from yet is *undecided*; one whose render stage wrote no manifest has
unknown render counts; one without two readable genomes (pictures) has no gene (picture)
diversity.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from terravolve.core import atomic, tables
from terravolve.core.errors import TerravolveError
from terravolve.core.filestat import file_version
from terravolve.core.paths import Layout

# Kinds of decider, as the report marks them: Decider.kind (re-exported here),
# or UNDECIDED for a generation not bred from yet.
from terravolve.rank.ranking import ID_ORDER as ID_ORDER
from terravolve.rank.ranking import MEASURE as MEASURE
from terravolve.rank.ranking import PERSON as PERSON
from terravolve.rank.ranking import Decider, DeciderKind, read_bred_ranking
from terravolve.render.manifest import MANIFEST_STATUSES, RenderCounts, count_renders, read_render_manifest
from terravolve.score.measures import MEASURES, components
from terravolve.score.scores import read_scores

UNDECIDED = DeciderKind.UNDECIDED

#: 2: with the gene and picture diversity columns.
HISTORY_VERSION = 2


@dataclass(frozen=True)
class Spread:
    """Best (highest), mean and worst (lowest) of one value over a generation."""

    best: float
    mean: float
    worst: float

    @classmethod
    def of(cls, values: Iterable[float]) -> Spread | None:
        """The spread of the finite values (the mean rounded once, math.fsum's), or None when
        there are none."""
        finite = [float(v) for v in values if math.isfinite(v)]
        if not finite:
            return None
        return cls(max(finite), math.fsum(finite) / len(finite), min(finite))


@dataclass(frozen=True)
class GenerationStats:
    """One generation's line of the run history.

    Attributes:
        generation: its number.
        population: how many genome files it holds.
        measure: the measure its scores.tsv was scored with (None: not scored).
        raw: per registered measure, the spread of its raw values (empty: not scored).
        total: the spread of the scoring measure's total (None: not scored).
        ranked_by: who decided the ranking it was bred from; None while it is not bred from.
        person_ranked: how many places of that ranking the person chose.
        renders: what the render stage did (None: it left no manifest).
        gene_diversity: the mean pairwise gene distance of its genomes, 0..1 (ga.diversity).
        picture_diversity: the mean pairwise distance of its pictures' thumbnails, 0..1
            (score.diversity); None while it has fewer than two pictures.
        immigrants: how many of its genomes the diversity guard put in.
    """

    generation: int
    population: int
    measure: str | None = None
    raw: Mapping[str, Spread] = field(default_factory=dict)
    total: Spread | None = None
    ranked_by: Decider | None = None
    person_ranked: int = 0
    renders: RenderCounts | None = None
    gene_diversity: float | None = None
    picture_diversity: float | None = None
    immigrants: int = 0

    @property
    def decided_by(self) -> str | None:
        """ranked_by as ranking.tsv writes it (``user``, ``gcf``, ``user+gcf`` …), or None."""
        return None if self.ranked_by is None else str(self.ranked_by)

    @property
    def decider(self) -> DeciderKind:
        """PERSON, MEASURE, ID_ORDER or UNDECIDED."""
        return UNDECIDED if self.ranked_by is None else self.ranked_by.kind

    @property
    def new_renders(self) -> int | None:
        """Pictures rendered afresh for this generation (None: unknown)."""
        return None if self.renders is None else self.renders.rendered

    def to_dict(self) -> dict[str, Any]:
        """A plain, JSON-ready form."""
        def spread(s: Spread | None) -> dict[str, float] | None:
            return None if s is None else {"best": s.best, "mean": s.mean, "worst": s.worst}

        renders: dict[str, float] | None = None if self.renders is None else {
            **self.renders.by_status(), "seconds": self.renders.seconds}
        return {"generation": self.generation, "population": self.population,
                "measure": self.measure, "raw": {n: spread(s) for n, s in self.raw.items()},
                "total": spread(self.total), "decided_by": self.decided_by,
                "decider": self.decider, "person_ranked": self.person_ranked, "renders": renders,
                "diversity": {"genes": self.gene_diversity, "pictures": self.picture_diversity,
                              "immigrants": self.immigrants}}


def generation_stats(layout: Layout, generation: int, *, diversity: bool = True) -> GenerationStats:
    """The history line of one generation (without its diversity unless ``diversity``: that reads
    every genome and picture).

    Raises:
        LayoutError: a damaged scores.tsv or renders.tsv.
        RankingError: a damaged ranking.tsv.
    """
    population = len(layout.genome_ids(generation))
    table = read_scores(layout, generation)
    decision = read_bred_ranking(layout, generation)
    records = read_render_manifest(layout, generation)
    raw: dict[str, Spread] = {}
    total = None
    if table is not None:
        for name in MEASURES:
            if name in table.raw and (spread := Spread.of(table.raw[name])) is not None:
                raw[name] = spread
        total = Spread.of(table.total)
    genes, immigrants, pictures = _diversity(layout, generation) if diversity else (None, 0, None)
    return GenerationStats(
        generation, population,
        measure=None if table is None else table.measure, raw=raw, total=total,
        ranked_by=None if decision is None else decision.decider,
        person_ranked=0 if decision is None else len(decision.person_ranked),
        renders=None if records is None else count_renders(records),
        gene_diversity=genes, immigrants=immigrants, picture_diversity=pictures)


def diversity_text(stats: GenerationStats) -> str | None:
    """One line on a generation's diversity, for the report and the studio (None: not measured)."""
    if stats.gene_diversity is None and stats.picture_diversity is None:
        return None
    parts = []
    if stats.gene_diversity is not None:
        parts.append(f"genes {stats.gene_diversity:.3f} (a random generation: about 0.33)")
    if stats.picture_diversity is not None:
        parts.append(f"pictures {stats.picture_diversity:.3f}")
    text = "diversity: " + ", ".join(parts)
    if stats.immigrants:
        text += f"; {stats.immigrants} random immigrant{'s' if stats.immigrants > 1 else ''} of the diversity guard"
    return text


#: Bumped when the picture distance changes, so older cached figures are measured again.
DIVERSITY_CACHE_VERSION = 2

#: A cache key: each file's name, size and modification time, in id order.
FileKey = list[list[object]]


def _diversity(layout: Layout, generation: int) -> tuple[float | None, int, float | None]:
    """The generation's gene diversity, its immigrants and its picture diversity, from the
    generation's cache while the files each was measured on are unchanged (name, size,
    modification time: a tag keeps it, and so does a copy that keeps the times). A figure
    measured afresh is written back when the generation has a work folder."""
    cache_file = layout.diversity_cache_file(generation)
    cache = _read_cache(cache_file)
    fresh = dict(cache)
    genome_key = _key(layout.genome_files(generation))
    if cache.get("genomes") == genome_key and _is_gene_part(cache):
        genes, immigrants = cache["genes"], cache["immigrants"]
    else:
        genes, immigrants = _gene_diversity(layout, generation)
        fresh.update(genomes=genome_key, genes=genes, immigrants=immigrants)
    try:
        pictures = layout.pictures_by_id(generation)
        ids = set(layout.genome_ids(generation))
        paths = [path for gid, path in sorted(pictures.items()) if gid in ids]
        picture_key = _key(paths)
    except TerravolveError:
        return genes, immigrants, None
    if cache.get("pictures") == picture_key and _is_number(cache.get("diversity")):
        picture_diversity = cache["diversity"]
    else:
        picture_diversity = _picture_diversity(paths)
        fresh.update(pictures=picture_key, diversity=picture_diversity)
    if fresh != cache and cache_file.parent.is_dir():
        try:
            atomic.write_if_changed(cache_file, (json.dumps({**fresh, "version": DIVERSITY_CACHE_VERSION}) + "\n")
                                    .encode("utf-8"))
        except TerravolveError:  # a read-only run: the figures are measured again next time
            pass
    return genes, immigrants, picture_diversity


def _gene_diversity(layout: Layout, generation: int) -> tuple[float | None, int]:
    """The generation's gene diversity and its immigrants (None, 0 when a genome cannot be read:
    ``validate`` says why)."""
    from terravolve.ga.diversity import gene_diversity, is_immigrant  # numpy: only when measured
    from terravolve.model.genome_xml import read_genome

    try:
        genomes = [read_genome(path) for path in layout.genome_files(generation)]
        diversity = gene_diversity(genomes)
    except (TerravolveError, ValueError):  # a bad file, genes differing within the generation
        return None, 0
    return diversity, sum(1 for g in genomes if is_immigrant(g))


def _picture_diversity(paths: Sequence[Path]) -> float | None:
    """The pictures' diversity (None below two pictures, or when one cannot be read)."""
    from terravolve.score.diversity import picture_diversity  # reads pictures: only when needed

    try:
        return picture_diversity(paths)
    except TerravolveError:
        return None


def _key(paths: Iterable[Path]) -> FileKey:
    return [[path.name, *_version(path)] for path in paths]


def _version(path: Path) -> tuple[int, int]:
    version = file_version(path)
    return (0, 0) if version is None else (version.size, version.mtime_ns)


def _is_number(value: object) -> bool:
    """A figure as the cache holds it: a finite float, or None (not measurable)."""
    return value is None or (isinstance(value, float | int) and not isinstance(value, bool)
                             and math.isfinite(value))


def _is_gene_part(cache: Mapping[str, Any]) -> bool:
    immigrants = cache.get("immigrants")
    return (_is_number(cache.get("genes")) and isinstance(immigrants, int) and not isinstance(immigrants, bool)
            and immigrants >= 0)


def _read_cache(path: Path) -> dict[str, Any]:
    """The cache's figures and keys, or {} when it is missing, damaged or of another version."""
    try:
        data = json.loads(atomic.read_text(path))
    except (OSError, TerravolveError, ValueError, RecursionError):
        return {}  # missing or damaged: measured again
    if not isinstance(data, dict) or data.get("version") != DIVERSITY_CACHE_VERSION:
        return {}
    data.pop("version")
    return data


def run_history(layout: Layout) -> list[GenerationStats]:
    """Every generation's history line, oldest first (empty before ``init``)."""
    return [generation_stats(layout, generation) for generation in layout.generations()]


def plotted_measures(history: Iterable[GenerationStats]) -> list[str]:
    """The raw measures the run was scored by (a combination counts as its parts), registry order."""
    used: set[str] = set()
    for stats in history:
        if stats.measure is not None:
            used.update(components(stats.measure))
    return [name for name in MEASURES if name in used]


# -- as text -------------------------------------------------------------------------------------

def _number(value: float | None, digits: int = 4) -> str:
    return "" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def history_columns(names: Sequence[str]) -> list[str]:
    """Header of history.tsv for the raw measures ``names``."""
    spreads = [f"{n}_{part}" for n in [*names, "total"] for part in ("best", "mean", "worst")]
    return ["generation", "population", "measure", "decider", "decided_by", "person_ranked",
            *spreads, "gene_diversity", "picture_diversity", "immigrants", *MANIFEST_STATUSES, "render_seconds"]


def format_history(history: Sequence[GenerationStats]) -> str:
    """The run history as TSV (empty cells where a value is unknown), oldest first."""
    names = list(MEASURES)
    comment = (f"# terravolve run history, format {HISTORY_VERSION}: best = highest, worst = lowest; "
               "decider: person, measure, id or undecided (not bred from yet)")
    rows = []
    for s in history:
        cells = [str(s.generation), str(s.population), s.measure or "", s.decider,
                 s.decided_by or "", str(s.person_ranked)]
        for spread in [*(s.raw.get(n) for n in names), s.total]:
            cells += ["", "", ""] if spread is None else [
                repr(spread.best), repr(spread.mean), repr(spread.worst)]
        cells += [_number(s.gene_diversity), _number(s.picture_diversity), str(s.immigrants)]
        r = s.renders
        cells += [""] * (len(MANIFEST_STATUSES) + 1) if r is None else [
            *(str(count) for count in r.by_status().values()), f"{r.seconds:.3f}"]
        rows.append(cells)
    return tables.format_table(history_columns(names), rows, [comment])


def _decided_text(stats: GenerationStats) -> str:
    decider = stats.ranked_by
    if decider is None:
        return "not yet"
    others = " + ".join(decider.others)
    if not decider.by_person:
        return others
    rest = f", the rest by {others}" if others else ""
    return f"person: top {stats.person_ranked}{rest}"


def format_history_table(history: Sequence[GenerationStats]) -> str:
    """The run history as an aligned table for a terminal, a line of about 100 characters at most
    per generation: the best, mean and worst of the measure it was scored by, the diversity, and
    who ranked it (every measure's figures are in ``--json`` and ``renders/report/history.tsv``)."""
    spread_width = 22
    header = [f"{'gen':>4}", f"{'pop':>4}", f"{'new':>4}", f"{'measure':<11}",
              f"{'best    mean    worst':<{spread_width}}", f"{'diversity g/p':<13}", "decided by"]
    lines = ["  ".join(header)]
    for s in history:
        new = "?" if s.new_renders is None else str(s.new_renders)
        name = s.measure if s.measure in s.raw else next(iter(s.raw), None)
        spread = s.raw.get(name) if name is not None else None
        text = "" if spread is None else "  ".join(f"{_number(v):<6}" for v in (spread.best, spread.mean, spread.worst))
        diversity = f"{_number(s.gene_diversity, 3) or '?'}/{_number(s.picture_diversity, 3) or '?'}"
        if s.immigrants:
            diversity += f" +{s.immigrants}"
        row = [f"{s.generation:>4}", f"{s.population:>4}", f"{new:>4}", f"{name or '-':<11}",
               f"{text:<{spread_width}}", f"{diversity:<13}", _decided_text(s)]
        lines.append("  ".join(row).rstrip())
    return "\n".join(lines) + "\n"