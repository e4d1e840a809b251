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
from terravolve.rank.ranking import Ranking, generation_ranking, parse_ranking_text, write_person_ranking


def current_order(layout: Layout, generation: int) -> list[str]:
    """The ids the person has placed, best first; only ``ranking.txt``'s when the sources conflict."""
    try:
        return list(generation_ranking(layout, generation).person_ranked)
    except TerravolveError:
        path = layout.person_ranking_file(generation)
        if not path.is_file():
            return []
        claims, _ = parse_ranking_text(atomic.read_regular(path).decode("utf-8", errors="replace"))
        return [claim.id for claim in claims]


def placed(order: list[str], gid: str, place: int) -> list[str]:
    """``order`` with ``gid`` moved to ``place`` (1-based; past the end: last)."""
    if place < 1:
        raise RankingError(f"place {place} (ranks start at 1)")
    rest = [other for other in order if other != gid]
    rest.insert(min(place - 1, len(rest)), gid)
    return rest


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
            before = current_order(self.layout, generation)
            return self._write(generation, before, placed(before, gid, place))

    def remove(self, generation: int, gid: str) -> Ranking:
        """Take ``gid`` out of ``ranking.txt`` (a rank from a rename or tag stays: it is in its file)."""
        with self._lock:
            self._check_open(generation)
            before = current_order(self.layout, generation)
            return self._write(generation, before, [other for other in before if other != gid])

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
