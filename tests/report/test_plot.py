"""Tests of terravolve.report.plot: the fitness series, who ranked each generation, redrawing only on change."""

from __future__ import annotations

import math
from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.report.build import write_report
from terravolve.report.history import MEASURE, PERSON, UNDECIDED, run_history
from terravolve.report.plot import PLOT_PERSON, fitness_series, write_fitness_plot
from terravolve.run.autopilot import breed_next
from tests.helpers.report import hex_colour, make_report_run, near, page_of, rgb


def test_a_person_ranked_generation_is_marked_apart(reported_run: Layout, tmp_path: Path) -> None:
    history = run_history(reported_run)
    series = fitness_series(history, "gcf")
    assert series.deciders == (MEASURE, PERSON, UNDECIDED)
    assert series.generations_decided_by(PERSON) == (1,)
    tsv = reported_run.history_table.read_text(encoding="utf-8").splitlines()
    header = tsv[1].split("\t")
    assert [row.split("\t")[header.index("decider")] for row in tsv[2:]] == [MEASURE, PERSON, UNDECIDED]
    page = page_of(reported_run)
    assert "decided-measure" in page.sections["gen-0000"].split()
    assert "decided-person" in page.sections["gen-0001"].split()
    assert "decided-undecided" in page.sections["gen-0002"].split()
    user_figures = [i for i, a in page.ids.items() if "by-user" in a.get("class", "").split()]
    assert sorted(user_figures) == sorted(read_decision_user(reported_run, 1))
    # The plot shows the person's colour only when a person ranked a generation.
    assert near(rgb(reported_run.fitness_plot), hex_colour(PLOT_PERSON), 12) > 30
    measured = make_report_run(tmp_path / "measured", population=6, generations=2, person_ranked=())
    write_report(measured)
    assert near(rgb(measured.fitness_plot), hex_colour(PLOT_PERSON), 12) == 0
    assert [c.split()[1] for c in page_of(measured).sections.values()] == [
        "decided-undecided", "decided-measure"]  # newest first


def read_decision_user(layout: Layout, generation: int) -> tuple[str, ...]:
    from terravolve.rank.ranking import read_bred_ranking

    decision = read_bred_ranking(layout, generation)
    assert decision is not None
    return decision.person_ranked


def test_an_unscored_generation_is_a_gap_in_the_series(tmp_path: Path) -> None:
    layout = make_report_run(tmp_path / "run", population=4, generations=2, person_ranked=())
    breed_next(layout, 1)  # generation 2: bred, not painted or scored yet
    series = fitness_series(run_history(layout), "gcf")
    assert series.generations == (0, 1, 2) and series.deciders == (MEASURE, MEASURE, UNDECIDED)
    assert all(math.isfinite(v) for v in (*series.best[:2], *series.mean[:2], *series.worst[:2]))
    assert math.isnan(series.best[2]) and math.isnan(series.mean[2]) and math.isnan(series.worst[2])
    assert series.best[0] >= series.mean[0] >= series.worst[0]
    assert series.generations_decided_by(MEASURE) == (0, 1) and series.generations_decided_by(PERSON) == ()


def test_the_plot_is_drawn_again_only_when_its_numbers_change(tmp_path: Path) -> None:
    layout = make_report_run(tmp_path / "run", population=4, generations=1)
    history = run_history(layout)
    assert write_fitness_plot(layout, history) is True
    assert write_fitness_plot(layout, history) is False
    assert write_fitness_plot(layout, history, ["gcf", "kolmogorov"]) is True  # a panel more
    assert write_fitness_plot(layout, history, ["gcf", "kolmogorov"]) is False
