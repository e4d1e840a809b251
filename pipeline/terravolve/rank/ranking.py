"""The person's ranking of a generation, read from files, merged with the measure's hint.

In ``renders/gen-N/`` a person ranks pictures by any mix of:

1. renaming a picture with a rank prefix: ``g0003-07.png`` → ``1-g0003-07.png``
   (``-``, ``_`` or ``.`` after the number);
2. a freedesktop tag ``rank1``, ``rank2``, … in the ``user.xdg.tags`` extended
   attribute (a comma-separated tag list, as file managers write it);
3. a star rating in ``user.baloo.rating`` (0–10, as KDE Dolphin writes it);
4. ``ranking.txt``: ids best first, one a line, ``#`` starts a comment.

Sources 1, 2 and 4 give *explicit ranks* (line k of ``ranking.txt`` is rank k).
Ranks may leave gaps (1, 2, 5 is the order 1st, 2nd, 3rd). Ratings give a
coarser order: rating 0 or no rating means *not rated*; a higher rating is
better; equal ratings mean "equally good", which is not a contradiction, so
such ties are ordered by the measure's score, then by id.

Explicitly ranked genomes come first, then rated-only genomes best rating
first, then everybody else by the measure's score (a hint), or by id where no
score exists. It is an error (RankingError, exit 3) when:

- one genome gets two different ranks or two different ratings;
- two genomes get the same rank;
- a rank or rating names an id that is not in the generation, or a renamed
  picture's name holds no id of the generation;
- ratings contradict the ranks: a genome rated higher than an explicitly
  ranked, rated genome must itself be explicitly ranked, and ranked before it.

generation_ranking merges the person's sources with ``scores.tsv``; every stage
ranks a generation through it. A ranking's Decider says who decided its places.
"""

from __future__ import annotations

import math
import os
import re
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import NoReturn

from terravolve.core import atomic, tables
from terravolve.core.errors import MultipleErrors, RankingError, TerravolveError, shown
from terravolve.core.paths import ID_TEXT, Layout, format_id_lines, id_lines, is_genome_id, parse_ranked_picture
from terravolve.score.measures import best_first, best_first_key
from terravolve.score.scores import Learner, measure_totals

TAGS_ATTRIBUTE = "user.xdg.tags"
RATING_ATTRIBUTE = "user.baloo.rating"
RATING_MAX = 10
RANK_TAG = re.compile(r"rank(?P<rank>[0-9]+)", re.IGNORECASE)
#: A rating as Dolphin writes it: ASCII digits only (str.isdigit takes "²", which int() refuses).
RATING_TEXT = re.compile(r"[0-9]{1,3}")
#: More digits than any rank in a generation has (populations stop at run.MAX_POPULATION).
MAX_RANK_DIGITS = 6

#: ``decided_by`` of a place the person chose, and of one no score could order.
#: A place decided by the person: written ``user`` in ranking.tsv (format 1) and in deciders.
BY_PERSON = "user"
BY_ID = "id"
#: ``decided_by`` for scores whose measure has no name.
UNNAMED_MEASURE = "measure"


class DeciderKind(StrEnum):
    """Kinds of decider (Decider.kind), as the history and the report mark them."""

    PERSON = "person"  # the person placed anybody
    MEASURE = "measure"  # a measure placed the rest
    ID_ORDER = "id"  # nobody: id order
    UNDECIDED = "undecided"  # no decider yet: a generation not bred from (the history's, the report's)


PERSON, MEASURE, ID_ORDER = DeciderKind.PERSON, DeciderKind.MEASURE, DeciderKind.ID_ORDER

DECISION_COLUMNS = ("rank", "id", "decided_by", "score")
#: Joins the deciders of a ranking in its text form (``user+gcf``).
DECIDER_SEPARATOR = "+"


@dataclass(frozen=True)
class Decider:
    """Who decided a ranking's places, in rank order: the person, measures, id order.

    ``parts`` holds ``user`` (BY_PERSON), measure names and ``id`` (BY_ID), each once.
    Its text form, as ranking.tsv and ``terravolve rank`` show it, joins them
    with ``+``: ``user``, ``gcf``, ``user+gcf``, ``gcf+id`` …
    """

    parts: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> Decider:
        """The decider of a text form (``user+gcf`` …); the empty text is nobody."""
        return cls(tuple(text.split(DECIDER_SEPARATOR)) if text else ())

    @classmethod
    def of(cls, names: Iterable[str]) -> Decider:
        """The decider of places decided by ``names`` in rank order (repeats dropped)."""
        return cls(tuple(dict.fromkeys(names)))

    def __str__(self) -> str:
        return DECIDER_SEPARATOR.join(self.parts)

    @property
    def by_person(self) -> bool:
        """True when the person placed anybody."""
        return BY_PERSON in self.parts

    @property
    def others(self) -> tuple[str, ...]:
        """The parts besides the person: measures and id order, in rank order."""
        return tuple(part for part in self.parts if part != BY_PERSON)

    @property
    def kind(self) -> DeciderKind:
        """PERSON when the person placed anybody, MEASURE when a measure did the rest, else ID_ORDER."""
        if self.by_person:
            return PERSON
        if any(part != BY_ID for part in self.parts):
            return MEASURE
        return ID_ORDER

    @property
    def label(self) -> str:
        """As the report says it: ``you``, ``gcf``, ``you + gcf``, ``id order`` …"""
        names = {BY_PERSON: "you", BY_ID: "id order"}
        return " + ".join(names.get(part, part) for part in self.parts)


@dataclass(frozen=True)
class RankEntry:
    """One place of a ranking: who is there, who put them there, their score."""

    rank: int
    id: str
    decided_by: str
    score: float | None = None

    @property
    def decider(self) -> Decider:
        """Who decided this place (one part: BY_PERSON, a measure or BY_ID)."""
        return Decider((self.decided_by,))


@dataclass(frozen=True)
class Ranking:
    """A generation's effective ranking, best first (rank 1, 2, … without gaps)."""

    generation: int
    entries: tuple[RankEntry, ...]

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(e.id for e in self.entries)

    @property
    def person_ranked(self) -> tuple[str, ...]:
        """The ids the person placed, in their order."""
        return tuple(e.id for e in self.entries if e.decided_by == BY_PERSON)

    @property
    def decider(self) -> Decider:
        """Who decided, in rank order."""
        return Decider.of(e.decided_by for e in self.entries)

    @property
    def decided_by(self) -> str:
        """Who decided, as text: ``user``, ``gcf``, ``user+gcf``, ``id`` … (str of decider)."""
        return str(self.decider)

    def to_dict(self) -> dict[str, object]:
        """The ranking for ``rank --json``."""
        return {"generation": self.generation, "decided_by": self.decided_by,
                "ranking": [{"rank": e.rank, "id": e.id, "decided_by": e.decided_by, "score": e.score}
                            for e in self.entries]}

    def entry(self, gid: str) -> RankEntry:
        for e in self.entries:
            if e.id == gid:
                return e
        raise KeyError(gid)


@dataclass(frozen=True)
class Claim:
    """One statement of the person's: this id has this rank, or this rating."""

    id: str
    where: str
    rank: int | None = None
    rating: int | None = None


# -- reading the sources -------------------------------------------------------------------------

def _tag_claims(path: Path, gid: str) -> list[Claim]:
    raw = atomic.user_attribute(path, TAGS_ATTRIBUTE)
    if raw is None:
        return []
    tags = [t.strip() for t in raw.decode("utf-8", errors="replace").split(",")]
    claims = []
    for tag in tags:
        match = RANK_TAG.fullmatch(tag)
        if match is None:
            continue
        if len(match["rank"]) > MAX_RANK_DIGITS:  # int() refuses 4300+ digits; no rank has 7
            raise RankingError(f"{path.name}: tag {tag[:20]}… holds a rank of "
                               f"{len(match['rank'])} digits, not a position in the generation")
        claims.append(Claim(gid, f"{path.name} (tag {tag})", rank=int(match["rank"])))
    return claims


def _rating_claims(path: Path, gid: str) -> tuple[list[Claim], list[TerravolveError]]:
    raw = atomic.user_attribute(path, RATING_ATTRIBUTE)
    if raw is None:
        return [], []
    text = raw.decode("utf-8", errors="replace").strip()
    if not text:
        return [], []
    if RATING_TEXT.fullmatch(text) is None or int(text) > RATING_MAX:
        return [], [RankingError(f"{path.name}: rating {shown(text)} is not a whole number 0..{RATING_MAX}")]
    rating = int(text)
    if rating == 0:  # Dolphin's "no stars": not rated
        return [], []
    return [Claim(gid, f"{path.name} (rating {rating})", rating=rating)], []


#: A picture name that starts like a rank but is not one (``1 g0001-02.png``, ``#2-g0001-02.png``).
LOOKS_RANKED = re.compile(rf"\W*(?P<rank>[0-9]+)\W*(?P<id>{ID_TEXT})\b.*")


def _picture_claims(path: Path) -> tuple[list[Claim], list[TerravolveError]]:
    """Claims of one picture: its rank prefix, rank tags and rating.

    A name that looks ranked but cannot be read (a space after the number, say) is
    a problem, not silently no rank: the person meant something by it.
    """
    ranked = parse_ranked_picture(path.name)
    if ranked is None and not is_genome_id(path.stem):
        looks = LOOKS_RANKED.fullmatch(path.stem)
        if looks is not None:
            return [], [RankingError(f"{path.name} looks like rank {int(looks['rank'])} but is not a rank name: "
                                     f"rename it {int(looks['rank'])}-{looks['id']}.png (a -, _ or . after the "
                                     "number)", path.parent)]
    if ranked is None:
        gid = path.stem
        claims: list[Claim] = []
    else:
        rank, gid = ranked
        claims = [Claim(gid, path.name, rank=rank)]
    ratings, errors = _rating_claims(path, gid)
    return claims + _tag_claims(path, gid) + ratings, errors


def parse_ranking_text(text: str, where: str = "ranking.txt") -> tuple[list[Claim], list[TerravolveError]]:
    """Claims of a ``ranking.txt``: the k-th id listed has rank k."""
    listed, bad = id_lines(text)
    claims = [Claim(gid, f"{where} line {number}", rank=rank) for rank, (number, gid) in enumerate(listed, start=1)]
    errors: list[TerravolveError] = [
        RankingError(f"{where} line {number}: {shown(entry)} is not a genome id (like g0003-07)")
        for number, entry in bad]
    return claims, errors


def read_claims(layout: Layout, generation: int,
                ranking_text: str | None = None) -> tuple[list[Claim], list[TerravolveError]]:
    """Every claim of the person's on a generation, and the problems found reading them.

    Args:
        layout: the run folder.
        generation: whose pictures to read.
        ranking_text: the content of ``ranking.txt`` to use instead of the file's
            (to check a ranking before it is written).
    """
    claims: list[Claim] = []
    errors: list[TerravolveError] = []
    for picture in layout.all_pictures(generation):
        found, problems = _picture_claims(picture)
        claims += found
        errors += problems
    person_ranking_file = layout.person_ranking_file(generation)
    where = f"new {person_ranking_file.name}" if ranking_text is not None else person_ranking_file.name
    if ranking_text is None and os.path.lexists(person_ranking_file):  # a FIFO or folder is refused
        try:
            ranking_text = atomic.read_text(person_ranking_file)
        except (OSError, UnicodeDecodeError) as exc:
            raise RankingError(f"cannot read: {exc}", person_ranking_file) from None
    if ranking_text is not None:
        found, problems = parse_ranking_text(ranking_text, where)
        claims += found
        errors += problems
    return claims, errors


# -- merging them --------------------------------------------------------------------------------

def _fail(errors: list[TerravolveError], folder: Path | None) -> NoReturn:
    """Raise every problem at once, each located in the generation's render folder."""
    located = [RankingError(e.message, folder) if isinstance(e, RankingError) and e.path is None
               else e for e in errors]
    raise located[0] if len(located) == 1 else MultipleErrors(located)


def _check_ids(claims: Iterable[Claim], known: set[str]) -> list[TerravolveError]:
    errors: list[TerravolveError] = []
    for claim in claims:
        if claim.id not in known:
            what = f"rank {claim.rank}" if claim.rank is not None else f"rating {claim.rating}"
            if is_genome_id(claim.id):
                errors.append(RankingError(f"{claim.where}: {what} for {claim.id}, "
                                           "which is not in this generation"))
            else:
                errors.append(RankingError(f"{claim.where}: {what} for {shown(claim.id)}, "
                                           "which is not a genome id of this generation"))
        elif claim.rank is not None and claim.rank < 1:
            errors.append(RankingError(f"{claim.where}: rank {claim.rank} (ranks start at 1)"))
    return errors


def _agreed(claims: list[Claim], field: str) -> tuple[dict[str, int], list[TerravolveError]]:
    """One value of ``field`` (rank or rating) per id, or an error where sources disagree."""
    by_id: dict[str, list[Claim]] = defaultdict(list)
    for claim in claims:
        if getattr(claim, field) is not None:
            by_id[claim.id].append(claim)
    agreed: dict[str, int] = {}
    errors: list[TerravolveError] = []
    for gid, said in by_id.items():
        values = {getattr(c, field) for c in said}
        if len(values) > 1:
            listing = ", ".join(f"{c.where} says {field} {getattr(c, field)}" for c in said)
            errors.append(RankingError(f"sources disagree on {gid}: {listing}"))
        else:
            agreed[gid] = values.pop()
    return agreed, errors


def _rank_collisions(ranks: Mapping[str, int], claims: list[Claim]) -> list[TerravolveError]:
    by_rank: dict[int, list[str]] = defaultdict(list)
    for gid, rank in ranks.items():
        by_rank[rank].append(gid)
    errors: list[TerravolveError] = []
    for rank, ids in sorted(by_rank.items()):
        if len(ids) > 1:
            wheres = [c.where for c in claims if c.id in ids and c.rank == rank]
            errors.append(RankingError(f"{len(ids)} genomes have rank {rank} "
                                       f"({', '.join(sorted(ids))}): {', '.join(wheres)}"))
    return errors


def _rating_conflicts(ranks: Mapping[str, int], ratings: Mapping[str, int],
                      claims: list[Claim]) -> list[TerravolveError]:
    """Ratings must not put anybody above an explicitly ranked genome it was not ranked above."""
    def where(gid: str, field: str) -> str:
        return next(c.where for c in claims if c.id == gid and getattr(c, field) is not None)

    errors: list[TerravolveError] = []
    for ranked, rank in sorted(ranks.items(), key=lambda kv: kv[1]):
        if ranked not in ratings:
            continue
        for other, rating in sorted(ratings.items()):
            if rating <= ratings[ranked]:
                continue
            if other not in ranks:
                errors.append(RankingError(
                    f"ratings contradict ranks: {where(other, 'rating')} is rated above "
                    f"{where(ranked, 'rating')}, yet {where(ranked, 'rank')} puts {ranked} at "
                    f"rank {rank} and {other} has no rank"))
            elif ranks[other] > rank:
                errors.append(RankingError(
                    f"ratings contradict ranks: {where(other, 'rating')} is rated above "
                    f"{where(ranked, 'rating')}, but {where(other, 'rank')} ranks it below "
                    f"{where(ranked, 'rank')}"))
    return errors


def claimed_order(claims: list[Claim], ids: Sequence[str], scores: Mapping[str, float],
               *, folder: Path | None = None) -> list[str]:
    """The ids the person placed, best first; raises on any contradiction.

    Args:
        claims: everything the person said (read_claims).
        ids: the generation's genome ids.
        scores: measure scores (higher better), to order equal ratings.
        folder: named in errors (the generation's render folder).
    """
    known = set(ids)
    errors = _check_ids(claims, known)
    valid = [c for c in claims if c.id in known and (c.rank is None or c.rank >= 1)]
    ranks, rank_errors = _agreed(valid, "rank")
    ratings, rating_errors = _agreed(valid, "rating")
    errors += rank_errors + rating_errors + _rank_collisions(ranks, valid)
    errors += _rating_conflicts(ranks, ratings, valid)
    if errors:
        _fail(errors, folder)
    explicit = sorted(ranks, key=lambda gid: ranks[gid])
    rated = sorted((gid for gid in ratings if gid not in ranks),
                   key=lambda gid: (-ratings[gid], *best_first_key(gid, scores.get(gid))))
    return explicit + rated


def effective_ranking(layout: Layout, generation: int, *, scores: Mapping[str, float] | None = None,
                      measure_name: str | None = None, ranking_text: str | None = None) -> Ranking:
    """The ranking to breed from: the person's picks first, then the measure's order, then ids.

    Args:
        layout: the run folder.
        generation: the generation to rank.
        scores: id → the measure's total score (higher better); None when nothing is scored.
        measure_name: who the scores are from (``gcf``, ``both``, …), recorded as decider.
        ranking_text: a ``ranking.txt`` content to use instead of the file's.

    Raises:
        RankingError: when the person's sources contradict each other or name unknown ids.
    """
    ids = layout.genome_ids(generation)
    if not ids:
        raise RankingError("generation holds no genomes", layout.generation_dir(generation))
    scores = dict(scores or {})
    claims, errors = read_claims(layout, generation, ranking_text)
    if errors:
        _fail(errors, layout.render_dir(generation))
    chosen = claimed_order(claims, ids, scores, folder=layout.render_dir(generation))
    by_person = set(chosen)
    rest = best_first((gid for gid in ids if gid not in by_person), scores)
    measure = measure_name or UNNAMED_MEASURE
    entries = []
    for rank, gid in enumerate(chosen + rest, start=1):
        score = scores.get(gid)
        if score is not None and math.isnan(score):
            score = None
        decided_by = BY_PERSON if gid in by_person else (measure if score is not None else BY_ID)
        entries.append(RankEntry(rank, gid, decided_by, score))
    return Ranking(generation, tuple(entries))


def generation_ranking(layout: Layout, generation: int, measure: str | None = None, *,
                       ranking_text: str | None = None, learner: Learner | None = None) -> Ranking:
    """A generation's effective ranking from its files: the person's picks, then the measure's order.

    The one place that merges the person's sources with ``renders/gen-N/scores.tsv``;
    ``rank``, ``select``, ``breed``, the autopilot and the report all rank through it.

    Args:
        layout: the run folder.
        generation: the generation to rank.
        measure: whose totals order the genomes the person left unranked (any registered
            measure, rebuilt from the raw values); None: the one scores.tsv was scored
            with. A generation never scored is ordered by id.
        ranking_text: a ``ranking.txt`` content to use instead of the file's.
        learner: the taste values, needed when ``measure`` is a learned one other than the
            one scores.tsv was scored with (terravolve.rank.taste.taste_learner).

    Raises:
        RankingError: when the person's sources contradict each other or name unknown ids.
        LayoutError: a damaged scores.tsv.
    """
    found = measure_totals(layout, generation, measure, learner=learner)
    scores, name = found if found is not None else (None, None)
    return effective_ranking(layout, generation, scores=scores, measure_name=name, ranking_text=ranking_text)


# -- the person's ranking.txt, the decision file, scores.tsv ---------------------------------------

def format_ranking_text(generation: int, ids: Sequence[str]) -> str:
    """The content of a ``ranking.txt`` listing ``ids`` best first."""
    header = f"# Ranking of generation {generation}, best first; one id a line, '#' starts a comment.\n"
    return format_id_lines(header, ids)


def write_person_ranking(layout: Layout, generation: int, ids: Sequence[str],
                       measure: str | None = None, *, learner: Learner | None = None) -> Ranking:
    """Write ``ranking.txt`` (ids best first) once it agrees with the person's other sources.

    Args:
        measure: orders the genomes left unranked, as in generation_ranking.

    Returns:
        The effective ranking with the new file; nothing is written on error.
    """
    known = set(layout.genome_ids(generation))
    errors: list[TerravolveError] = []
    seen: set[str] = set()
    for gid in ids:
        if gid not in known:
            errors.append(RankingError(f"{gid} is not a genome of generation {generation}",
                                       layout.generation_dir(generation)))
        elif gid in seen:
            errors.append(RankingError(f"{gid} is listed twice", layout.person_ranking_file(generation)))
        seen.add(gid)
    if errors:
        _fail(errors, None)
    text = format_ranking_text(generation, ids)
    ranking = generation_ranking(layout, generation, measure, ranking_text=text, learner=learner)
    atomic.write_if_changed(layout.person_ranking_file(generation), text.encode("utf-8"))
    return ranking


def _format_score(score: float | None) -> str:
    return "" if score is None else repr(float(score))


def bred_ranking_text(ranking: Ranking) -> str:
    """The TSV form of a ranking: rank, id, decided_by, score (empty when none)."""
    return tables.format_table(DECISION_COLUMNS, [(str(e.rank), e.id, e.decided_by, _format_score(e.score))
                                                  for e in ranking.entries])


def write_bred_ranking(layout: Layout, generation: int, ranking: Ranking) -> Path:
    """Record in ``renders/gen-N/ranking.tsv`` the ranking a generation was bred from."""
    if ranking.generation != generation:
        raise ValueError(f"ranking of generation {ranking.generation}, not {generation}")
    path = layout.bred_ranking_file(generation)
    tables.write_table(path, bred_ranking_text(ranking))
    return path


def read_bred_ranking(layout: Layout, generation: int) -> Ranking | None:
    """The ranking recorded by write_bred_ranking, or None when the generation has none.

    Raises:
        RankingError: the file is unreadable or malformed.
        InputError: it is not a regular file (a FIFO, a folder).
    """
    path = layout.bred_ranking_file(generation)
    table = tables.read_run_table(path, RankingError, DECISION_COLUMNS)
    if table is None:
        return None
    try:
        entries = tuple(RankEntry(int(r["rank"]), r["id"], r["decided_by"],
                                  float(r["score"]) if r["score"] else None) for r in table.records())
    except ValueError as exc:
        raise RankingError(f"bad row: {exc}", path) from None
    return Ranking(generation, entries)
