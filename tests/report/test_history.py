"""The run history: spreads from scores.tsv, deciders from ranking.tsv, render counts from renders.tsv."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from terravolve.core.errors import LayoutError
from terravolve.core.paths import Layout
from terravolve.rank.ranking import Decider
from terravolve.render.manifest import ManifestEntry, RenderStatus, read_render_manifest, write_render_manifest
from terravolve.report.history import (
    ID_ORDER,
    MEASURE,
    PERSON,
    UNDECIDED,
    GenerationStats,
    Spread,
    format_history,
    format_history_table,
    history_columns,
    plotted_measures,
    run_history,
)
from terravolve.run.settings import init_run
from terravolve.score.measures import MEASURES
from terravolve.score.scores import read_scores
from tests.helpers.report import make_report_run


def test_a_fresh_run_has_one_undecided_unscored_generation(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 6, 1)
    [stats] = run_history(layout)
    assert (stats.generation, stats.population, stats.measure) == (0, 6, None)
    assert stats.raw == {} and stats.total is None
    assert stats.decider == UNDECIDED and stats.decided_by is None
    assert stats.renders is None and stats.new_renders is None


def test_a_folder_without_generations_has_no_history(tmp_path: Path) -> None:
    assert run_history(Layout(tmp_path)) == []


def test_spreads_are_best_mean_worst_of_the_scores(history_run: Layout) -> None:
    history = run_history(history_run)
    assert [s.generation for s in history] == [0, 1, 2]
    for stats in history:
        table = read_scores(history_run, stats.generation)
        assert table is not None and stats.measure == "gcf" == table.measure
        assert stats.population == 8
        for name in MEASURES:
            values = table.raw[name]
            assert stats.raw[name] == Spread(max(values), math.fsum(values) / len(values), min(values))
            assert stats.raw[name].worst < stats.raw[name].mean < stats.raw[name].best
        assert stats.total == stats.raw["gcf"]  # a raw measure's total is its value


def test_who_decided_each_generation(history_run: Layout) -> None:
    first, second, last = run_history(history_run)
    assert (first.decider, first.decided_by, first.person_ranked) == (MEASURE, "gcf", 0)
    assert (second.decider, second.decided_by, second.person_ranked) == (PERSON, "user+gcf", 3)
    assert (last.decider, last.decided_by) == (UNDECIDED, None)


@pytest.mark.parametrize("decided_by, kind", [
    (None, UNDECIDED), ("user", PERSON), ("user+gcf", PERSON), ("user+id", PERSON),
    ("gcf", MEASURE), ("both+id", MEASURE), ("measure", MEASURE), ("id", ID_ORDER)])
def test_decider_kind(decided_by: str | None, kind: str) -> None:
    ranked_by = None if decided_by is None else Decider.parse(decided_by)
    stats = GenerationStats(0, 8, ranked_by=ranked_by)
    assert stats.decider == kind and stats.decided_by == decided_by


def test_spread_ignores_values_that_are_not_finite() -> None:
    assert Spread.of([1.0, math.nan, 3.0]) == Spread(3.0, 2.0, 1.0)
    assert Spread.of([]) is None and Spread.of([math.inf]) is None


def test_new_renders_come_from_the_render_manifest(history_run: Layout, tmp_path: Path) -> None:
    ids = history_run.genome_ids(1)
    statuses = [RenderStatus.RENDERED] * 5 + [RenderStatus.CACHED, RenderStatus.COPIED, RenderStatus.FAILED]
    records = [ManifestEntry(gid, status, 2.5 if status == RenderStatus.RENDERED else 0.0)
               for gid, status in zip(ids, statuses, strict=True)]
    write_render_manifest(history_run, 1, records)
    try:
        assert read_render_manifest(history_run, 1) == sorted(records, key=lambda r: r.id)
        history = run_history(history_run)
        counts = history[1].renders
        assert counts is not None and history[1].new_renders == 5
        assert (counts.cached, counts.copied, counts.failed, counts.reused) == (1, 1, 1, 2)
        assert counts.seconds == pytest.approx(12.5)
        assert history[0].new_renders is None  # no manifest: unknown, not zero
        table = format_history_table(history)
        assert [line.split()[2] for line in table.splitlines()[1:]] == ["?", "5", "?"]
    finally:
        history_run.render_manifest(1).unlink()


def test_a_damaged_manifest_is_an_error_naming_it(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 1)
    path = layout.render_manifest(0)
    path.parent.mkdir(parents=True)
    path.write_text("id\tstatus\tseconds\ng0000-00\tpainted\t1\n", encoding="utf-8")
    with pytest.raises(LayoutError, match="row 1") as caught:
        run_history(layout)
    assert caught.value.path == path
    path.write_text("id\tseconds\n", encoding="utf-8")
    with pytest.raises(LayoutError, match="missing column"):
        read_render_manifest(layout, 0)


def test_history_tsv_has_a_row_per_generation(history_run: Layout) -> None:
    history = run_history(history_run)
    lines = [line for line in format_history(history).splitlines() if not line.startswith("#")]
    header = lines[0].split("\t")
    assert header == history_columns(list(MEASURES))
    rows = [dict(zip(header, line.split("\t"), strict=True)) for line in lines[1:]]
    assert [r["decider"] for r in rows] == [MEASURE, PERSON, UNDECIDED]
    assert float(rows[1]["gcf_mean"]) == history[1].raw["gcf"].mean
    assert rows[2]["rendered"] == ""


def test_json_form_round_trips(history_run: Layout) -> None:
    data = json.loads(json.dumps([s.to_dict() for s in run_history(history_run)]))
    assert data[1]["decider"] == PERSON and data[1]["person_ranked"] == 3
    assert data[0]["raw"]["kolmogorov"]["best"] >= data[0]["raw"]["kolmogorov"]["worst"]


def test_a_combined_measure_plots_its_parts(tmp_path: Path) -> None:
    layout = make_report_run(tmp_path / "run", population=6, generations=1, measure="both")
    history = run_history(layout)
    assert history[0].measure == "both"
    assert plotted_measures(history) == ["gcf", "kolmogorov"]
    assert history[0].total is not None and history[0].total.best <= 1.0  # normalised
    table = read_scores(layout, 0)
    assert table is not None
    assert history[0].raw["gcf"].best == max(table.raw["gcf"])
