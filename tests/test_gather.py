"""Tests of terravolve.report.gather: what the report shows of each generation's ranking and lineage."""

from __future__ import annotations

from terravolve.paths import Layout
from terravolve.report.build import write_report
from terravolve.report.gather import best_lineage, gather_generation
from terravolve.scores import read_scores
from report_helpers import page_of
from report_helpers import own_run, run  # noqa: F401 (fixtures: a reported run, and a copy of it to change)


def test_pending_user_ranks_show_before_breeding(own_run: Layout) -> None:
    table = read_scores(own_run, 2)
    assert table is not None
    worst = table.ranked_ids()[-1]
    picture = own_run.picture_file(worst)
    picture.rename(picture.with_name(f"1-{picture.name}"))
    paths = write_report(own_run)
    assert set(paths.written) == {own_run.contact_sheet(2), own_run.gallery_page}
    page = page_of(own_run)
    assert "pending" in page.sections["gen-0002"].split()
    assert "by-user" in page.ids[worst]["class"].split()
    assert page.ids[worst]["data-rank"] == "1"
    assert f"../gen-0002/1-{worst}.png" in page.images


def test_a_contradictory_ranking_is_shown_not_raised(own_run: Layout) -> None:
    ids = own_run.genome_ids(2)
    picture = own_run.picture_file(ids[0])
    picture.rename(picture.with_name(f"1-{picture.name}"))
    own_run.ranking_file(2).write_text(f"{ids[1]}\n", encoding="utf-8")
    write_report(own_run)
    text = own_run.gallery_page.read_text(encoding="utf-8")
    assert 'class="problem"' in text and "2 genomes have rank 1" in text


def test_the_lineage_of_the_best_goes_back_to_generation_zero(run: Layout) -> None:
    from terravolve.genome_xml import read_genome

    generations = [gather_generation(run, n) for n in run.generations()]
    found = best_lineage(generations)
    assert found is not None
    best, levels = found
    table = read_scores(run, 2)
    assert table is not None and best == table.ranked_ids()[0]  # generation 2 is ranked by gcf
    assert [number for number, _ in levels] == [2, 1, 0]
    for (_, children), (_, parents) in zip(levels, levels[1:]):
        expected = {p for gid in children for p in read_genome(run.genome_file(gid)).origin.parents}
        assert set(parents) == expected
    page = page_of(run)
    assert "lineage" in page.ids
    assert all("in-lineage" in page.ids[gid]["class"] for _, ids in levels for gid in ids)
