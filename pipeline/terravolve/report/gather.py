"""What the report shows of a run: each generation's genomes, pictures, scores and ranking."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

from terravolve.core.errors import LayoutError, TerravolveError
from terravolve.core.paths import Layout, generation_name, is_genome_id
from terravolve.model.genome import Genome, Origin
from terravolve.model.genome_xml import read_genome
from terravolve.rank.ranking import (
    ID_ORDER,
    Decider,
    DeciderKind,
    RankEntry,
    Ranking,
    generation_ranking,
    read_bred_ranking,
)
from terravolve.report.history import UNDECIDED, GenerationStats, generation_stats
from terravolve.score.scores import ScoreTable, read_scores


class RankingStatus(StrEnum):
    """How a generation's shown ranking came about."""

    DECIDED = "decided"  # bred from: renders/gen-N/ranking.tsv
    PENDING = "pending"  # the person has ranked, not bred from yet
    HINT = "hint"  # only the measure's order so far
    UNRANKED = "unranked"  # neither scores nor the person's ranks


DECIDED, PENDING, HINT = RankingStatus.DECIDED, RankingStatus.PENDING, RankingStatus.HINT
UNRANKED = RankingStatus.UNRANKED


@dataclass(frozen=True)
class ShownRanking:
    """The ranking a generation is shown with, and how it came about."""

    status: RankingStatus
    entries: Mapping[str, RankEntry] = field(default_factory=dict)
    ranked_by: Decider | None = None
    problem: str | None = None

    @property
    def ordered_ids(self) -> list[str]:
        return sorted(self.entries, key=lambda gid: self.entries[gid].rank)

    @property
    def kind(self) -> DeciderKind:
        """PERSON, MEASURE or UNDECIDED, for marking (a pending ranking is not decided yet)."""
        if self.status != DECIDED or self.ranked_by is None:
            return UNDECIDED
        return self.ranked_by.kind

    @property
    def label(self) -> str:
        """Who ranked it, as the report says it (``you + gcf`` …); empty when nobody did."""
        return "" if self.ranked_by is None else self.ranked_by.label


@dataclass(frozen=True)
class Generation:
    """Everything the report shows of one generation."""

    number: int
    stats: GenerationStats
    ids: tuple[str, ...]
    pictures: Mapping[str, Path]
    scores: ScoreTable | None
    ranking: ShownRanking
    #: Each genome's parents in this run (a branch's parent is in another: see ``branches``).
    parents: Mapping[str, tuple[str, ...]]
    origins: Mapping[str, str]
    problems: tuple[str, ...] = ()
    #: The origins of the genomes copied from outside the run (``terravolve branch``, ``init --from``).
    branches: Mapping[str, Origin] = field(default_factory=dict)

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
        if entry is None or entry.decider.kind == ID_ORDER:
            return None
        return entry


def _shown_ranking(layout: Layout, number: int, scores: ScoreTable | None) -> ShownRanking:
    decision = read_bred_ranking(layout, number)
    if decision is not None:
        return _from_ranking(DECIDED, decision)
    try:
        pending = generation_ranking(layout, number)
    except TerravolveError as exc:
        hint = ShownRanking(UNRANKED) if scores is None else ShownRanking(HINT, {
            gid: RankEntry(scores.rank_of(gid), gid, scores.measure, scores.total_of(gid))
            for gid in scores.ids}, Decider((scores.measure,)))
        return ShownRanking(hint.status, hint.entries, hint.ranked_by, str(exc))
    if pending.person_ranked:
        return _from_ranking(PENDING, pending)
    if scores is None:
        return ShownRanking(UNRANKED)
    return _from_ranking(HINT, pending)


def _from_ranking(status: RankingStatus, ranking: Ranking) -> ShownRanking:
    return ShownRanking(status, {e.id: e for e in ranking.entries}, ranking.decider)


def generation_pictures(layout: Layout, number: int) -> tuple[dict[str, Path], list[str]]:
    """Id → picture, tolerating a conflict of renamed pictures (shown as a problem)."""
    try:
        return layout.pictures_by_id(number), []
    except LayoutError as exc:
        plain = {p.stem: p for p in layout.all_pictures(number) if is_genome_id(p.stem)}
        return plain, [str(exc)]


def gather_generation(layout: Layout, number: int,
                      read: Callable[[Path], Genome] = read_genome, *, diversity: bool = True) -> Generation:
    """Read one generation's genomes (with ``read``), pictures, scores and ranking for the report
    (and its diversity, unless not ``diversity``: report.history.generation_stats).

    Raises:
        GenomeError: a genome file cannot be read.
        LayoutError: a damaged scores.tsv or renders.tsv.
    """
    parents: dict[str, tuple[str, ...]] = {}
    origins: dict[str, str] = {}
    branches: dict[str, Origin] = {}
    for path in layout.genome_files(number):
        if not is_genome_id(path.stem):
            continue
        genome = read(path)
        origins[genome.id] = genome.origin.kind
        if genome.origin.kind == "branch":
            branches[genome.id] = genome.origin
            parents[genome.id] = ()
        else:
            parents[genome.id] = genome.origin.parents
    scores = read_scores(layout, number)
    pictures, problems = generation_pictures(layout, number)
    ranking = _shown_ranking(layout, number, scores)
    if ranking.problem:
        problems.append(ranking.problem)
    return Generation(number, generation_stats(layout, number, diversity=diversity), tuple(sorted(parents)),
                      pictures, scores, ranking, parents, origins, tuple(problems), branches)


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


# -- text shared by the sheets and the page ------------------------------------------------------

def format_score(value: float) -> str:
    """A score as shown: four decimals (GCF runs about 1..20, the others 0..1)."""
    return f"{value:.4f}" if math.isfinite(value) else "n/a"


def ranking_summary(g: Generation) -> str:
    """One phrase: who ranked the generation, and whether it was bred from."""
    ranking = g.ranking
    if ranking.status == DECIDED:
        return f"ranked by {ranking.label}, bred from"
    if ranking.status == PENDING:
        return f"ranked by {ranking.label}, not bred from yet"
    if ranking.status == HINT:
        return f"not ranked yet, ordered by {ranking.ranked_by}"
    return "not scored or ranked yet"


def score_parts(g: Generation, gid: str) -> list[tuple[str, str]]:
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
