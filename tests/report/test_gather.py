"""Tests of terravolve.report.gather: what the report shows of each generation's ranking and lineage."""

from __future__ import annotations

import math
from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.rank.ranking import generation_ranking, write_bred_ranking
from terravolve.report.build import write_report
from terravolve.report.gather import (
    DECIDED,
    HINT,
    PENDING,
    UNRANKED,
    best_lineage,
    format_score,
    gather_generation,
    ranking_summary,
    score_parts,
)
from terravolve.report.history import PERSON, UNDECIDED
from terravolve.score.scores import read_scores
from tests.helpers.report import page_of
from tests.helpers.runs import make_run, place_pictures, rename, write_scores


def test_pending_user_ranks_show_before_breeding(own_run: Layout) -> None:
    table = read_scores(own_run, 2)
    assert table is not None
    worst = table.ranked_ids()[-1]
    picture = own_run.picture_file(worst)
    picture.rename(picture.with_name(f"1-{picture.name}"))
    paths = write_report(own_run)
    # a new person-ranked generation: its agreement with the measures is drawn too
    assert set(paths.written) == {own_run.contact_sheet(2), own_run.gallery_page, own_run.agreement_plot}
    page = page_of(own_run)
    assert "pending" in page.sections["gen-0002"].split()
    assert "by-user" in page.ids[worst]["class"].split()
    assert page.ids[worst]["data-rank"] == "1"
    # the page links the picture by id (report/pictures/), the very file renamed to rank it
    assert f"pictures/{worst}.png" in page.images
    assert own_run.report_picture(worst).samefile(picture.with_name(f"1-{picture.name}"))


def test_a_contradictory_ranking_is_shown_not_raised(own_run: Layout) -> None:
    ids = own_run.genome_ids(2)
    picture = own_run.picture_file(ids[0])
    picture.rename(picture.with_name(f"1-{picture.name}"))
    own_run.person_ranking_file(2).write_text(f"{ids[1]}\n", encoding="utf-8")
    write_report(own_run)
    text = own_run.gallery_page.read_text(encoding="utf-8")
    assert 'class="problem"' in text and "2 genomes have rank 1" in text


def test_the_lineage_of_the_best_goes_back_to_generation_zero(reported_run: Layout) -> None:
    from terravolve.model.genome_xml import read_genome

    generations = [gather_generation(reported_run, n) for n in reported_run.generations()]
    found = best_lineage(generations)
    assert found is not None
    best, levels = found
    table = read_scores(reported_run, 2)
    assert table is not None and best == table.ranked_ids()[0]  # generation 2 is ranked by gcf
    assert [number for number, _ in levels] == [2, 1, 0]
    for (_, children), (_, parents) in zip(levels, levels[1:], strict=False):
        expected = {p for gid in children for p in read_genome(reported_run.genome_file(gid)).origin.parents}
        assert set(parents) == expected
    page = page_of(reported_run)
    assert "lineage" in page.ids
    assert all("in-lineage" in page.ids[gid]["class"] for _, ids in levels for gid in ids)


# -- how a generation's shown ranking came about -------------------------------------------------

def test_a_fresh_generation_is_unranked_in_id_order(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    g = gather_generation(layout, 0)
    assert (g.number, g.name, g.ids) == (0, "gen-0000", ("g0000-00", "g0000-01", "g0000-02", "g0000-03"))
    assert g.ranking.status == UNRANKED and g.ranking.kind == UNDECIDED and g.ranking.label == ""
    assert g.ordered_ids() == list(g.ids) and g.entry("g0000-00") is None
    assert g.scores is None and g.pictures == {} and g.problems == ()
    assert g.origins == {gid: "random" for gid in g.ids} and g.parents == {gid: () for gid in g.ids}
    assert ranking_summary(g) == "not scored or ranked yet"
    assert best_lineage([g]) is None


def test_scores_alone_are_a_hint_best_first(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    pictures = place_pictures(layout)
    write_scores(layout, 0, {"g0000-00": 1.0, "g0000-01": 4.0, "g0000-02": 3.0, "g0000-03": 2.0})
    g = gather_generation(layout, 0)
    assert g.pictures == pictures
    assert g.ranking.status == HINT and g.ranking.kind == UNDECIDED  # nobody decided yet
    assert g.ordered_ids() == ["g0000-01", "g0000-02", "g0000-03", "g0000-00"]
    entry = g.entry("g0000-01")
    assert entry is not None and entry.rank == 1 and entry.decided_by == "gcf"
    assert ranking_summary(g) == "not ranked yet, ordered by gcf"
    assert score_parts(g, "g0000-01") == [("gcf", "4.0000"), ("kolmogorov", "4.0000")]
    assert score_parts(g, "g0009-00") == []


def test_the_users_ranks_are_pending_until_bred_from_then_decided(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    pictures = place_pictures(layout)
    write_scores(layout, 0, {"g0000-00": 1.0, "g0000-01": 4.0, "g0000-02": 3.0, "g0000-03": 2.0})
    renamed = rename(pictures["g0000-00"], "1-")
    pending = gather_generation(layout, 0)
    assert pending.pictures["g0000-00"] == renamed
    assert pending.ranking.status == PENDING and pending.ranking.kind == UNDECIDED
    assert pending.ordered_ids()[:2] == ["g0000-00", "g0000-01"]
    assert ranking_summary(pending) == "ranked by you + gcf, not bred from yet"
    write_bred_ranking(layout, 0, generation_ranking(layout, 0))
    decided = gather_generation(layout, 0)
    assert decided.ranking.status == DECIDED and decided.ranking.kind == PERSON
    assert decided.ranking.ordered_ids == pending.ranking.ordered_ids
    assert ranking_summary(decided) == "ranked by you + gcf, bred from"


def test_conflicting_pictures_and_ranks_are_problems_not_errors(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    pictures = place_pictures(layout)
    (layout.render_dir(0) / "2-g0000-01.png").write_bytes(pictures["g0000-01"].read_bytes())
    rename(pictures["g0000-01"], "1-")  # two ranked names of one id
    g = gather_generation(layout, 0)
    assert any("several pictures of g0000-01" in p for p in g.problems)
    assert g.ranking.status == UNRANKED and g.ranking.problem is not None
    assert "g0000-01" not in g.pictures and set(g.pictures) == {"g0000-00", "g0000-02", "g0000-03"}


def test_format_score() -> None:
    assert format_score(12.345678) == "12.3457" and format_score(0.0) == "0.0000"
    assert format_score(math.nan) == "n/a" and format_score(math.inf) == "n/a"
