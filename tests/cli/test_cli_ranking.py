"""The rank command: the effective ranking, ranking by ids, and conflicts."""

from __future__ import annotations

import pytest

from tests.helpers.cli import invoke
from tests.helpers.runs import TAGS, _root, place_pictures, rename, set_xattr, write_scores
from tests.helpers.runs import layout  # noqa: F401 (a fixture: a run of 8 genomes)


def test_rank_prints_the_effective_ranking_with_scores(layout):
    pictures = place_pictures(layout)
    rename(pictures["g0000-03"], "1-")
    write_scores(layout, 0, {f"g0000-{i:02d}": float(i) for i in range(8)})
    result = invoke("rank", *_root(layout))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split() == ["rank", "id", "decided", "by", "score"]
    assert lines[1].split() == ["1", "g0000-03", "user", "3"]
    assert lines[2].split() == ["2", "g0000-07", "gcf", "7"]
    assert len(lines) == 9


def test_rank_of_a_named_generation_without_scores(layout):
    result = invoke("rank", "0", *_root(layout))
    assert result.exit_code == 0
    assert result.output.splitlines()[1].split() == ["1", "g0000-00", "id"]


def test_rank_with_ids_writes_ranking_txt(layout):
    result = invoke("rank", "g0000-06", "g0000-01", *_root(layout))
    assert result.exit_code == 0, result.output
    text = layout.ranking_file(0).read_text()
    assert [line for line in text.splitlines() if not line.startswith("#")] == ["g0000-06", "g0000-01"]
    shown = invoke("rank", *_root(layout)).output.splitlines()
    assert shown[1].split()[1:3] == ["g0000-06", "user"] and shown[2].split()[1:3] == ["g0000-01", "user"]
    assert invoke("rank", "0", "g0000-02", *_root(layout)).exit_code == 0


@pytest.mark.parametrize("ids", [["g0000-06", "g0000-66"], ["g0000-06", "g0000-06"], ["g0001-01"]])
def test_rank_refuses_bad_ids(layout, ids):
    result = invoke("rank", *ids, *_root(layout))
    assert result.exit_code in (1, 3) and "error" in result.output
    assert not layout.ranking_file(0).exists()


def test_rank_conflict_exits_3_naming_the_files_and_writes_nothing(layout):
    pictures = place_pictures(layout)
    renamed = rename(pictures["g0000-02"], "1-")
    set_xattr(pictures["g0000-05"], TAGS, "rank1")
    result = invoke("rank", *_root(layout))
    assert result.exit_code == 3
    assert "1-g0000-02.png" in result.output and "g0000-05.png (tag rank1)" in result.output
    result = invoke("rank", "g0000-04", *_root(layout))
    assert result.exit_code == 3 and not layout.ranking_file(0).exists()
    result = invoke("breed", *_root(layout))
    assert result.exit_code == 3 and renamed.name in result.output
    assert not layout.generation_dir(1).exists() and not layout.decision_file(0).exists()
