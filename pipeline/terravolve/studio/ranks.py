"""The studio's ranking edits: place a picture, take it out, undo; written as ``terravolve rank`` writes.

The studio keeps no ranking of its own. Every edit starts from the generation's
effective ranking as the files say it now (renamed and tagged pictures and
``ranking.txt``), changes the person's order, and writes it back to ``ranking.txt``
through ranking.write_person_ranking, which refuses (and writes nothing) when the
new file would contradict the file manager's renames or tags.
"""

from __future__ import annotations

import threading

from terravolve.core import atomic
from terravolve.core.errors import BusyError, LayoutError, RankingError, TerravolveError
from terravolve.core.paths import Layout
from terravolve.rank.ranking import (
    Ranking,
    generation_ranking,
    parse_ranking_text,
    read_claims,
    write_person_ranking,
)


def file_ranks(layout: Layout, generation: int) -> dict[int, str]:
    """The ranks the pictures' own names and tags hold (rank → id): the file manager's, which
    ``ranking.txt`` must agree with. A rank claimed twice keeps its first claim (the write
    that follows refuses the contradiction)."""
    claims, _ = read_claims(layout, generation, ranking_text="")
    fixed: dict[int, str] = {}
    for claim in claims:
        if claim.rank is not None and claim.rank >= 1:
            fixed.setdefault(claim.rank, claim.id)
    return fixed


def current_order(layout: Layout, generation: int) -> tuple[list[str], dict[int, str]]:
    """The ids the person has placed, best first, and the ranks the file manager holds (file_ranks);
    when the sources conflict, only ``ranking.txt``'s ids and no held ranks: the edit is then
    written as asked, and refused while the conflict lasts (never resolved by a guess)."""
    try:
        return list(generation_ranking(layout, generation).person_ranked), file_ranks(layout, generation)
    except TerravolveError:
        path = layout.person_ranking_file(generation)
        if not path.is_file():
            return [], {}
        claims, _ = parse_ranking_text(atomic.read_regular(path).decode("utf-8", errors="replace"))
        return [claim.id for claim in claims], {}


def laid_out(fixed: dict[int, str], free: list[str]) -> list[str]:
    """The lines of a ``ranking.txt``: each id the file manager ranked on the line of its rank, the
    ``free`` ids in order on the lines between; it ends with the last free id (a file manager's
    rank past it needs no line, and a gap before it stays a gap)."""
    lines: list[str] = []
    rest = list(free)
    while rest:
        fixed_here = fixed.get(len(lines) + 1)
        lines.append(fixed_here if fixed_here is not None else rest.pop(0))
    return lines


def placed(fixed: dict[int, str], order: list[str], gid: str, place: int) -> list[str]:
    """The ``ranking.txt`` lines with ``gid`` moved to ``place`` (1-based; past the end: last; a
    place the file manager holds: the next free one), every file manager's rank kept."""
    if place < 1:
        raise RankingError(f"place {place} (ranks start at 1)")
    held = {fixed_id: rank for rank, fixed_id in fixed.items()}
    if gid in held:
        raise RankingError(f"{gid} has rank {held[gid]} from its picture's name or tag; "
                           "rename or retag the picture to move it")
    free = [other for other in order if other != gid and other not in held]
    before = sum(1 for rank in range(1, place) if rank not in fixed)
    free.insert(min(before, len(free)), gid)
    return laid_out(fixed, free)


def without(fixed: dict[int, str], order: list[str], gid: str) -> list[str]:
    """The ``ranking.txt`` lines without ``gid`` (a rank from a rename or tag stays: it is in its file)."""
    held = set(fixed.values())
    return laid_out(fixed, [other for other in order if other != gid and other not in held])


class RankBook:
    """Edits of the person's rankings, with an undo history per generation (lost when the studio stops)."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self._history: dict[int, list[list[str]]] = {}
        self._lock = threading.Lock()
        self._frozen: int | None = None

    def freeze(self, generation: int | None) -> None:
        """Refuse edits of ``generation`` and every later one (a breed runs from it), or, given None,
        take them again. Waits for an edit being written, so a breed that starts after this
        reads the ranking as it will stay."""
        with self._lock:
            self._frozen = generation

    @property
    def frozen(self) -> int | None:
        """The generation whose ranks are frozen (and every later one's), if any."""
        return self._frozen

    def _check_open(self, generation: int) -> None:
        if self._frozen is not None and generation >= self._frozen:
            raise BusyError(f"generation {generation}'s ranks are frozen while a breed runs from "
                            f"generation {self._frozen}; rank again when it is done")
        if self.layout.bred_ranking_file(generation).is_file():
            raise LayoutError(f"generation {generation} was bred from already; its ranking is kept "
                              "as it was", self.layout.bred_ranking_file(generation))

    def _write(self, generation: int, before: list[str], after: list[str]) -> Ranking:
        ranking = write_person_ranking(self.layout, generation, after)
        if after != before:
            self._history.setdefault(generation, []).append(before)
        return ranking

    def place(self, generation: int, gid: str, place: int) -> Ranking:
        """Put ``gid`` at ``place`` of the person's ranking (the others keep their order)."""
        with self._lock:
            self._check_open(generation)
            before, fixed = current_order(self.layout, generation)
            return self._write(generation, before, placed(fixed, before, gid, place))

    def remove(self, generation: int, gid: str) -> Ranking:
        """Take ``gid`` out of ``ranking.txt`` (a rank from a rename or tag stays: it is in its file)."""
        with self._lock:
            self._check_open(generation)
            before, fixed = current_order(self.layout, generation)
            return self._write(generation, before, without(fixed, before, gid))

    def undo(self, generation: int) -> Ranking:
        """Go back to the ranking before the studio's last edit of this generation."""
        with self._lock:
            self._check_open(generation)
            history = self._history.get(generation)
            if not history:
                raise RankingError(f"nothing to undo in generation {generation}")
            ranking = write_person_ranking(self.layout, generation, history[-1])
            history.pop()
            return ranking
