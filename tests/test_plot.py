"""Tests of terravolve.report.plot: the fitness plot marks who ranked each generation."""

from __future__ import annotations

from pathlib import Path

from terravolve.paths import Layout
from terravolve.report.build import write_report
from terravolve.report.history import MEASURE, PERSON, UNDECIDED, run_history
from terravolve.report.plot import PLOT_PERSON, fitness_series
from report_helpers import hex_colour, make_report_run, near, page_of, rgb
from report_helpers import run  # noqa: F401 (fixtures: a reported run)


def test_a_person_ranked_generation_is_marked_apart(run: Layout, tmp_path: Path) -> None:
    history = run_history(run)
    series = fitness_series(history, "gcf")
    assert series.deciders == (MEASURE, PERSON, UNDECIDED)
    assert series.generations_decided_by(PERSON) == (1,)
    tsv = run.history_table.read_text(encoding="utf-8").splitlines()
    header = tsv[1].split("\t")
    assert [row.split("\t")[header.index("decider")] for row in tsv[2:]] == [MEASURE, PERSON, UNDECIDED]
    page = page_of(run)
    assert "decided-measure" in page.sections["gen-0000"].split()
    assert "decided-person" in page.sections["gen-0001"].split()
    assert "decided-undecided" in page.sections["gen-0002"].split()
    user_figures = [i for i, a in page.ids.items() if "by-user" in a.get("class", "").split()]
    assert sorted(user_figures) == sorted(read_decision_user(run, 1))
    # The plot shows the person's colour only when a person ranked a generation.
    assert near(rgb(run.fitness_plot), hex_colour(PLOT_PERSON), 12) > 30
    measured = make_report_run(tmp_path / "measured", population=6, generations=2, person_ranked=())
    write_report(measured)
    assert near(rgb(measured.fitness_plot), hex_colour(PLOT_PERSON), 12) == 0
    assert [c.split()[1] for c in page_of(measured).sections.values()] == [
        "decided-undecided", "decided-measure"]  # newest first


def read_decision_user(layout: Layout, generation: int) -> tuple[str, ...]:
    from terravolve.ranking import read_decision

    decision = read_decision(layout, generation)
    assert decision is not None
    return decision.user_ranked
