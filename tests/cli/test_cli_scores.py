"""The score command, through click's CliRunner."""

from __future__ import annotations

import os

import pytest

from terravolve.core.paths import Layout
from terravolve.score.measures import LEARNED, measure_names
from terravolve.score.scores import read_scores
from tests.helpers.cli import invoke_catching as invoke
from tests.helpers.cli import invoke_process


@pytest.mark.parametrize("measure", [m for m in measure_names() if m not in LEARNED])  # taste: tests/rank/test_taste.py
def test_score_with_every_registered_measure(noise_run: tuple[Layout, list[str]], measure: str) -> None:
    layout, ids = noise_run
    result = invoke("score", "--measure", measure, "--root", layout.root)
    assert result.exit_code == 0, result.output
    assert f"by {measure}" in result.output
    table = read_scores(layout, 0)
    assert table is not None and table.measure == measure and table.ids == tuple(ids)
    assert f"# measure: {measure} " in layout.scores_file(0).read_text()


def test_score_defaults_to_the_latest_generation_and_gcf(noise_run: tuple[Layout, list[str]]) -> None:
    layout, _ = noise_run
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 0, result.output
    assert "4 measured, 0 unchanged" in result.output
    scored = read_scores(layout, 0)
    assert scored is not None and scored.measure == "gcf"
    again = invoke("score", "gen-0000", "--root", layout.root)
    assert again.exit_code == 0 and "0 measured, 4 unchanged" in again.output


def test_score_names_the_best_three(noise_run: tuple[Layout, list[str]]) -> None:
    layout, _ = noise_run
    result = invoke("score", "0", "--measure", "both", "--root", layout.root)
    scored = read_scores(layout, 0)
    assert scored is not None
    best = scored.ranked_ids()[:3]
    listed = [line.split()[1] for line in result.output.splitlines()[1:]]
    assert listed == best


def test_score_refuses_an_unknown_measure(noise_run: tuple[Layout, list[str]]) -> None:
    result = invoke("score", "--measure", "beauty", "--root", noise_run[0].root)
    assert result.exit_code == 2
    assert not noise_run[0].scores_file(0).exists()


def test_score_of_a_missing_generation(noise_run: tuple[Layout, list[str]]) -> None:
    result = invoke("score", "7", "--root", noise_run[0].root)
    assert result.exit_code == 1
    assert "generation 7 does not exist" in result.output


def test_score_names_a_missing_picture(noise_run: tuple[Layout, list[str]]) -> None:
    layout, ids = noise_run
    layout.picture_file(ids[1]).unlink()
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 1
    assert f"{ids[1]}.png: no picture" in result.output
    assert not layout.scores_file(0).exists()


@pytest.mark.parametrize("cut", [0, 100])
def test_score_of_an_empty_or_truncated_picture_exits_3(noise_run: tuple[Layout, list[str]],
                                                        cut: int) -> None:
    layout, ids = noise_run
    path = layout.picture_file(ids[2])
    path.write_bytes(path.read_bytes()[:cut])
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 3
    assert f"{path}: cannot read image" in result.output
    assert "Traceback" not in result.output


def test_score_json_lists_the_pictures_best_first(noise_run: tuple[Layout, list[str]]) -> None:
    import json

    layout, ids = noise_run
    result = invoke("score", "--measure", "both", "--json", "--root", layout.root)
    assert result.exit_code == 0, result.output
    table = json.loads(result.output)
    assert table["measure"] == "both" and table["measured"] == 4
    assert [p["rank"] for p in table["pictures"]] == [1, 2, 3, 4]
    scored = read_scores(layout, 0)
    assert scored is not None
    assert [p["id"] for p in table["pictures"]] == scored.ranked_ids()
    assert {"gcf", "kolmogorov", "score"} <= set(table["pictures"][0])


@pytest.mark.parametrize("command", [["score", "--root", "{root}"], ["gcf", "{picture}"]])
def test_a_fifo_named_like_a_picture_is_refused_at_once(noise_run: tuple[Layout, list[str]],
                                                        command: list[str]) -> None:
    layout, ids = noise_run
    picture = layout.picture_file(ids[1])
    picture.unlink()
    os.mkfifo(picture)
    result = invoke_process(*(part.format(picture=picture, root=layout.root) for part in command))
    assert result.returncode == 3, result.stderr
    [line] = result.stderr.splitlines()
    assert line == f"terravolve: error: {picture}: cannot read image: is a FIFO, not a regular file"
