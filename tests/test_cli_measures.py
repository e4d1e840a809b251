"""The score, gcf and complexity commands, through click's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.imageio import read_grey8, write_png
from terravolve.measures import gcf, gcf_levels, kolmogorov, measure_names
from terravolve.paths import Layout
from terravolve.run import init_run
from terravolve.scores import read_scores
from synthetic import checkerboard, noise, ramp


def invoke(*args: str | Path) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture()
def run(tmp_path: Path) -> tuple[Layout, list[str]]:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, seed=9)
    ids = [p.stem for p in layout.genome_files(0)]
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), noise(i, (24, 32, 3)) // (i + 1))
    return layout, ids


@pytest.fixture()
def images(tmp_path: Path) -> list[Path]:
    paths = [tmp_path / "board.png", tmp_path / "ramp.png"]
    write_png(paths[0], checkerboard(2, 40, 60))
    write_png(paths[1], ramp(40, 60))
    return paths


@pytest.mark.parametrize("measure", measure_names())
def test_score_with_every_registered_measure(run: tuple[Layout, list[str]], measure: str) -> None:
    layout, ids = run
    result = invoke("score", "--measure", measure, "--root", layout.root)
    assert result.exit_code == 0, result.output
    assert f"by {measure}" in result.output
    table = read_scores(layout, 0)
    assert table is not None and table.measure == measure and table.ids == tuple(ids)
    assert f"# measure: {measure} " in layout.scores_file(0).read_text()


def test_score_defaults_to_the_latest_generation_and_gcf(run: tuple[Layout, list[str]]) -> None:
    layout, _ = run
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 0, result.output
    assert "4 measured, 0 unchanged" in result.output
    assert read_scores(layout, 0).measure == "gcf"  # type: ignore[union-attr]
    again = invoke("score", "gen-0000", "--root", layout.root)
    assert again.exit_code == 0 and "0 measured, 4 unchanged" in again.output


def test_score_names_the_best_three(run: tuple[Layout, list[str]]) -> None:
    layout, _ = run
    result = invoke("score", "0", "--measure", "both", "--root", layout.root)
    best = read_scores(layout, 0).ranked_ids()[:3]  # type: ignore[union-attr]
    listed = [line.split()[1] for line in result.output.splitlines()[1:]]
    assert listed == best


def test_score_refuses_an_unknown_measure(run: tuple[Layout, list[str]]) -> None:
    result = invoke("score", "--measure", "beauty", "--root", run[0].root)
    assert result.exit_code == 2
    assert not run[0].scores_file(0).exists()


def test_score_of_a_missing_generation(run: tuple[Layout, list[str]]) -> None:
    result = invoke("score", "7", "--root", run[0].root)
    assert result.exit_code == 1
    assert "generation 7 does not exist" in result.output


def test_score_names_a_missing_picture(run: tuple[Layout, list[str]]) -> None:
    layout, ids = run
    layout.picture_file(ids[1]).unlink()
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 1
    assert f"{ids[1]}.png: no picture" in result.output
    assert not layout.scores_file(0).exists()


@pytest.mark.parametrize("cut", [0, 100])
def test_score_of_an_empty_or_truncated_picture_exits_3(run: tuple[Layout, list[str]],
                                                        cut: int) -> None:
    layout, ids = run
    path = layout.picture_file(ids[2])
    path.write_bytes(path.read_bytes()[:cut])
    result = invoke("score", "--root", layout.root)
    assert result.exit_code == 3
    assert f"{path}: cannot read image" in result.output
    assert "Traceback" not in result.output


def test_gcf_prints_path_and_value(images: list[Path]) -> None:
    result = invoke("gcf", *images)
    assert result.exit_code == 0, result.output
    lines = [line.split("\t") for line in result.output.splitlines()]
    assert [line[0] for line in lines] == [str(p) for p in images]
    for path, line in zip(images, lines):
        assert len(line) == 2
        assert float(line[1]) == pytest.approx(gcf(read_grey8(path)), abs=1e-6)


def test_gcf_levels(images: list[Path]) -> None:
    result = invoke("gcf", "--levels", images[0])
    fields = result.output.strip().split("\t")
    assert len(fields) == 11
    assert [float(f) for f in fields[2:]] == pytest.approx(
        gcf_levels(read_grey8(images[0])).tolist(), abs=1e-6)


def test_gcf_json(images: list[Path]) -> None:
    result = invoke("gcf", "--json", "--levels", *images)
    data = json.loads(result.output)
    assert [d["path"] for d in data] == [str(p) for p in images]
    assert data[1]["gcf"] == gcf(read_grey8(images[1]))
    assert len(data[1]["levels"]) == 9


def test_complexity_prints_path_and_value(images: list[Path]) -> None:
    result = invoke("complexity", *images)
    assert result.exit_code == 0, result.output
    for path, line in zip(images, result.output.splitlines()):
        name, value = line.split("\t")
        assert name == str(path)
        assert float(value) == pytest.approx(kolmogorov(read_grey8(path)), abs=1e-6)
    data = json.loads(invoke("complexity", "--json", images[0]).output)
    assert data == [{"path": str(images[0]), "kolmogorov": kolmogorov(read_grey8(images[0]))}]


@pytest.mark.parametrize("command", ["gcf", "complexity"])
def test_bad_images_exit_3_naming_them_after_the_good_ones(tmp_path: Path, images: list[Path],
                                                           command: str) -> None:
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    truncated = tmp_path / "cut.png"
    truncated.write_bytes(images[0].read_bytes()[:50])
    result = invoke(command, empty, images[0], truncated)
    assert result.exit_code == 3
    assert f"{images[0]}\t" in result.output
    assert f"{empty}: cannot read image" in result.output
    assert f"{truncated}: cannot read image" in result.output


def test_gcf_needs_an_image() -> None:
    assert invoke("gcf").exit_code == 2


def test_gcf_of_a_16_bit_png_equals_its_8_bit_original(tmp_path: Path) -> None:
    rgb = noise(3, (30, 40, 3))
    write_png(tmp_path / "8.png", rgb)
    write_png(tmp_path / "16.png", rgb.astype(np.uint16) * 257)
    values = [line.split("\t")[1] for line in
              invoke("gcf", tmp_path / "8.png", tmp_path / "16.png").output.splitlines()]
    assert values[0] == values[1]


def test_score_json_lists_the_pictures_best_first(run: tuple[Layout, list[str]]) -> None:
    import json

    layout, ids = run
    result = invoke("score", "--measure", "both", "--json", "--root", layout.root)
    assert result.exit_code == 0, result.output
    table = json.loads(result.output)
    assert table["measure"] == "both" and table["measured"] == 4
    assert [p["rank"] for p in table["pictures"]] == [1, 2, 3, 4]
    assert [p["id"] for p in table["pictures"]] == read_scores(layout, 0).ranked_ids()  # type: ignore[union-attr]
    assert {"gcf", "kolmogorov", "score"} <= set(table["pictures"][0])
