"""The rank command: the effective ranking, ranking by ids, and conflicts."""

from __future__ import annotations

import pytest

from terravolve.core.paths import Layout
from tests.helpers.cli import invoke
from tests.helpers.runs import TAGS, place_pictures, rename, root_args, set_xattr, write_scores


def test_rank_prints_the_effective_ranking_with_scores(run_of_eight: Layout) -> None:
    pictures = place_pictures(run_of_eight)
    rename(pictures["g0000-03"], "1-")
    write_scores(run_of_eight, 0, {f"g0000-{i:02d}": float(i) for i in range(8)})
    result = invoke("rank", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split() == ["rank", "id", "decided", "by", "score"]
    assert lines[1].split() == ["1", "g0000-03", "user", "3"]
    assert lines[2].split() == ["2", "g0000-07", "gcf", "7"]
    assert len(lines) == 9


def test_rank_of_a_named_generation_without_scores(run_of_eight: Layout) -> None:
    result = invoke("rank", "0", *root_args(run_of_eight))
    assert result.exit_code == 0
    assert result.output.splitlines()[1].split() == ["1", "g0000-00", "id"]


def test_rank_with_ids_writes_ranking_txt(run_of_eight: Layout) -> None:
    result = invoke("rank", "g0000-06", "g0000-01", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    text = run_of_eight.person_ranking_file(0).read_text()
    assert [line for line in text.splitlines() if not line.startswith("#")] == ["g0000-06", "g0000-01"]
    shown = invoke("rank", *root_args(run_of_eight)).output.splitlines()
    assert shown[1].split()[1:3] == ["g0000-06", "user"] and shown[2].split()[1:3] == ["g0000-01", "user"]
    assert invoke("rank", "0", "g0000-02", *root_args(run_of_eight)).exit_code == 0


# README's exit codes: 3 for a bad ranking, an id of a generation the run does not have included.
@pytest.mark.parametrize("ids", [["g0000-06", "g0000-66"], ["g0000-06", "g0000-06"],
                                 ["g0001-01"]])
def test_rank_refuses_bad_ids(run_of_eight: Layout, ids: list[str]) -> None:
    result = invoke("rank", *ids, *root_args(run_of_eight))
    assert "error" in result.output
    assert not run_of_eight.person_ranking_file(0).exists()
    assert result.exit_code == 3, result.output


def test_rank_conflict_exits_3_naming_the_files_and_writes_nothing(run_of_eight: Layout) -> None:
    pictures = place_pictures(run_of_eight)
    renamed = rename(pictures["g0000-02"], "1-")
    set_xattr(pictures["g0000-05"], TAGS, "rank1")
    result = invoke("rank", *root_args(run_of_eight))
    assert result.exit_code == 3
    assert "1-g0000-02.png" in result.output and "g0000-05.png (tag rank1)" in result.output
    result = invoke("rank", "g0000-04", *root_args(run_of_eight))
    assert result.exit_code == 3 and not run_of_eight.person_ranking_file(0).exists()
    result = invoke("breed", *root_args(run_of_eight))
    assert result.exit_code == 3 and renamed.name in result.output
    assert not run_of_eight.generation_dir(1).exists() and not run_of_eight.bred_ranking_file(0).exists()
