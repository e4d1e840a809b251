"""One description of each measure (terravolve.score.measures.measure_description), for
``terravolve measures`` and the comment lines of scores.tsv."""

from __future__ import annotations

import json

import pytest

from terravolve.score.measures import COMBINATIONS, LEARNED, MEASURES, measure_description, measure_names
from terravolve.score.scores import build_table, format_scores
from tests.helpers.cli import invoke


def test_every_name_measure_accepts_has_one_description() -> None:
    for name in MEASURES:
        assert measure_description(name) == MEASURES[name].description
    assert measure_description("taste") == LEARNED["taste"]
    assert measure_description("both") == "mean of the normalised gcf and kolmogorov"
    assert set(COMBINATIONS) <= set(measure_names())
    with pytest.raises(KeyError):
        measure_description("nothing")


def test_the_listing_and_scores_tsv_say_the_same() -> None:
    rows = json.loads(invoke("measures", "--json").output)
    assert {row["name"]: row["description"] for row in rows} == {name: measure_description(name)
                                                                  for name in measure_names()}
    ids = ["g0000-00", "g0000-01"]
    text = format_scores(build_table(0, "gcf", ids, {name: [0.1, 0.2] for name in MEASURES}))
    described = text.splitlines()[2]
    assert described == "# " + "; ".join(f"{name}: {measure_description(name)}" for name in MEASURES)
