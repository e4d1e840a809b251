"""The one order by score (terravolve.score.measures.best_first_key): scores.tsv's ranks and the
ranking's hint agree on it."""

from __future__ import annotations

import math

import numpy as np

from terravolve.score.measures import best_first, best_first_key, ranks


def test_higher_first_then_id_and_the_unscored_last() -> None:
    scores = {"g0000-03": 0.5, "g0000-01": 0.9, "g0000-02": 0.5, "g0000-04": math.nan}
    ids = ["g0000-04", "g0000-03", "g0000-02", "g0000-01", "g0000-00"]
    assert best_first(ids, scores) == ["g0000-01", "g0000-02", "g0000-03", "g0000-00", "g0000-04"]
    assert best_first_key("g0000-00", None) == best_first_key("g0000-00", math.nan) == (1, 0.0, "g0000-00")
    assert best_first_key("g0000-00", 0.25) == (0, -0.25, "g0000-00")


def test_ranks_follow_the_same_order() -> None:
    ids = ("g0000-00", "g0000-01", "g0000-02", "g0000-03", "g0000-04")
    totals = [0.5, math.nan, 0.5, 1.0, -math.inf]
    assert list(ranks(totals, ids)) == [2, 5, 3, 1, 4]
    order = best_first(ids, dict(zip(ids, totals, strict=True)))
    assert [ids.index(gid) for gid in order] == np.argsort(ranks(totals, ids)).tolist()


def test_ranks_agree_with_a_lexical_sort_of_many_totals() -> None:
    rng = np.random.default_rng(3)
    ids = tuple(f"g0000-{i:02d}" for i in range(60))
    totals = rng.choice([0.0, -0.0, 0.25, 0.5, math.nan, 1.0], size=60)
    expected = np.empty(60, dtype=np.int64)
    expected[np.lexsort((np.asarray(ids), -totals))] = np.arange(1, 61)
    assert list(ranks(totals, ids)) == expected.tolist()
