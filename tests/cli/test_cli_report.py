"""The report and history commands."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import COMMAND_MODULES, cli
from terravolve.core.paths import Layout
from tests.helpers.report import make_report_run


def test_the_commands_are_registered(runner: CliRunner) -> None:
    assert "report" in COMMAND_MODULES
    result = runner.invoke(cli, ["--help"])
    assert result.exit_code == 0
    assert "report" in result.output and "history" in result.output


@pytest.mark.parametrize("option", ["--run", "--root"])
def test_report_writes_the_files_it_names(runner: CliRunner, small_report_run: Layout, option: str) -> None:
    result = runner.invoke(cli, ["report", option, str(small_report_run.root)])
    assert result.exit_code == 0, result.output
    for path in (small_report_run.gallery_page, small_report_run.fitness_plot, small_report_run.history_table,
                 small_report_run.contact_sheet(1)):
        assert path.is_file()
        assert str(path) in result.output
    assert small_report_run.gallery_page.resolve().as_uri() in result.output


def test_a_second_report_says_nothing_was_written(runner: CliRunner, small_report_run: Layout) -> None:
    runner.invoke(cli, ["report", "--run", str(small_report_run.root)])
    result = runner.invoke(cli, ["report", "--run", str(small_report_run.root), "-v"])
    assert result.exit_code == 0
    assert "(0 of 5 files written" in result.output
    assert "gen-0000.png  up to date" in result.output


def test_report_quiet_prints_nothing(runner: CliRunner, small_report_run: Layout) -> None:
    result = runner.invoke(cli, ["report", "--run", str(small_report_run.root), "-q"])
    assert result.exit_code == 0 and result.output == ""


def test_report_of_a_folder_without_a_run_fails(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(cli, ["report", "--run", str(tmp_path)])
    assert result.exit_code == 1
    assert "no generation yet" in result.output
    assert not (tmp_path / "renders").exists()


def test_report_refuses_an_unknown_measure(runner: CliRunner, small_report_run: Layout) -> None:
    result = runner.invoke(cli, ["report", "--run", str(small_report_run.root), "--measure", "beauty"])
    assert result.exit_code == 2
    assert "beauty" in result.output


def test_report_plots_the_measures_asked_for(runner: CliRunner, tmp_path: Path) -> None:
    from terravolve.core.images import image_size

    layout = make_report_run(tmp_path / "run", population=4, generations=1)
    runner.invoke(cli, ["report", "--run", str(layout.root)])
    _, one = image_size(layout.fitness_plot)
    result = runner.invoke(cli, ["report", "--run", str(layout.root),
                                 "--measure", "gcf", "--measure", "kolmogorov"])
    assert result.exit_code == 0
    _, two = image_size(layout.fitness_plot)
    assert two > 1.6 * one  # a panel per measure


def test_history_prints_a_line_per_generation(runner: CliRunner, small_report_run: Layout) -> None:
    result = runner.invoke(cli, ["history", "--root", str(small_report_run.root)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0].split() == ["gen", "pop", "new", "measure", "best", "mean", "worst", "diversity", "g/p",
                                "decided", "by"]
    assert [line.split()[0] for line in lines[1:]] == ["0", "1"]
    assert lines[1].split()[3] == "gcf" and max(map(len, lines)) <= 100
    assert lines[1].endswith("gcf") and lines[2].endswith("not yet")


def test_history_json(runner: CliRunner, small_report_run: Layout) -> None:
    result = runner.invoke(cli, ["history", "--run", str(small_report_run.root), "--json"])
    assert result.exit_code == 0
    data = json.loads(result.output)
    assert [d["decider"] for d in data] == ["measure", "undecided"]
    assert data[0]["raw"]["gcf"]["best"] >= data[0]["raw"]["gcf"]["mean"]


def test_history_of_a_folder_without_a_run_fails(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(cli, ["history", "--root", str(tmp_path)])
    assert result.exit_code == 1 and "no generation yet" in result.output
