"""The user's ranking from renamed, tagged and rated pictures and ranking.txt."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from terravolve.core.errors import InputError, MultipleErrors, RankingError
from terravolve.core.paths import Layout
from terravolve.rank.ranking import (
    ID_ORDER,
    MEASURE,
    PERSON,
    Decider,
    RankEntry,
    Ranking,
    bred_ranking_text,
    effective_ranking,
    generation_ranking,
    read_bred_ranking,
    write_bred_ranking,
    write_person_ranking,
)
from tests.helpers.runs import RATING, TAGS, PlacedRun, make_run, rename, set_xattr, write_scores

IDS = [f"g0000-{i:02d}" for i in range(8)]
SCORES = {gid: float(s) for gid, s in zip(IDS, [3, 9, 1, 7, 5, 8, 2, 6], strict=True)}
BY_SCORE = ["g0000-01", "g0000-05", "g0000-03", "g0000-07", "g0000-04", "g0000-00", "g0000-06",
            "g0000-02"]


def _error(layout: Layout, **kwargs: Any) -> str:
    with pytest.raises((RankingError, MultipleErrors)) as caught:
        effective_ranking(layout, 0, **kwargs)
    assert caught.value.exit_code == 3
    return str(caught.value)


def test_nobody_ranked_no_scores_orders_by_id(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    ranking = effective_ranking(layout, 0)
    assert ranking.ids == tuple(IDS)
    assert {e.decided_by for e in ranking.entries} == {"id"}
    assert [e.rank for e in ranking.entries] == list(range(1, 9))
    assert all(e.score is None for e in ranking.entries)


def test_scores_order_the_rest_and_name_the_measure(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    ranking = effective_ranking(layout, 0, scores=SCORES, measure_name="gcf")
    assert list(ranking.ids) == BY_SCORE
    assert ranking.decided_by == "gcf"
    assert ranking.entries[0] == RankEntry(1, "g0000-01", "gcf", 9.0)


def test_unscored_and_nan_follow_by_id(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    scores = {"g0000-04": 1.0, "g0000-06": 2.0, "g0000-01": math.nan}
    ranking = effective_ranking(layout, 0, scores=scores)
    assert list(ranking.ids[:2]) == ["g0000-06", "g0000-04"]
    assert list(ranking.ids[2:]) == ["g0000-00", "g0000-01", "g0000-02", "g0000-03", "g0000-05", "g0000-07"]
    assert ranking.entries[0].decided_by == "measure"
    assert ranking.entry("g0000-01").decided_by == "id" and ranking.entry("g0000-01").score is None


def test_renamed_pictures_come_first_then_the_measure(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-06"], "1-")
    rename(pictures["g0000-02"], "2_")
    rename(pictures["g0000-00"], "3.")
    ranking = effective_ranking(layout, 0, scores=SCORES, measure_name="gcf")
    assert list(ranking.ids[:3]) == ["g0000-06", "g0000-02", "g0000-00"]
    assert ranking.person_ranked == ("g0000-06", "g0000-02", "g0000-00")
    assert list(ranking.ids[3:]) == [g for g in BY_SCORE if g not in ranking.person_ranked]
    assert ranking.decided_by == "user+gcf"
    assert ranking.entries[0] == RankEntry(1, "g0000-06", "user", 2.0)


def test_rank_gaps_are_an_order(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-04"], "5-")
    rename(pictures["g0000-03"], "2-")
    ranking = effective_ranking(layout, 0)
    assert list(ranking.ids[:2]) == ["g0000-03", "g0000-04"]
    assert [e.rank for e in ranking.entries[:2]] == [1, 2]


def test_freedesktop_rank_tags(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    set_xattr(pictures["g0000-05"], TAGS, "holiday, rank2,favourite")
    set_xattr(pictures["g0000-07"], TAGS, "Rank1")
    set_xattr(pictures["g0000-01"], TAGS, "holiday")
    ranking = effective_ranking(layout, 0, scores=SCORES)
    assert ranking.person_ranked == ("g0000-07", "g0000-05")


def test_tag_on_a_renamed_picture_that_agrees(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    renamed = rename(pictures["g0000-05"], "1-")
    set_xattr(renamed, TAGS, "rank1")
    assert effective_ranking(layout, 0).person_ranked == ("g0000-05",)


def test_star_ratings_higher_first_ties_by_score_zero_is_unrated(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    set_xattr(pictures["g0000-02"], RATING, "6")
    set_xattr(pictures["g0000-00"], RATING, "6")   # tie with g0000-02: the score decides
    set_xattr(pictures["g0000-04"], RATING, "10")
    set_xattr(pictures["g0000-01"], RATING, "0")   # no stars
    ranking = effective_ranking(layout, 0, scores=SCORES)
    assert ranking.person_ranked == ("g0000-04", "g0000-00", "g0000-02")
    assert ranking.entry("g0000-01").decided_by == "measure"


def test_ratings_agreeing_with_ranks(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    first = rename(pictures["g0000-03"], "1-")
    set_xattr(first, RATING, "8")
    set_xattr(pictures["g0000-06"], RATING, "8")   # equal to the rank 1: no contradiction
    set_xattr(pictures["g0000-07"], RATING, "4")
    ranking = effective_ranking(layout, 0, scores=SCORES)
    assert ranking.person_ranked == ("g0000-03", "g0000-06", "g0000-07")


def test_ranking_txt_with_comments_and_blank_lines(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    layout.person_ranking_file(0).write_text(
        "# my favourites\n\ng0000-07   # the lake\n  g0000-01\n\n# later\ng0000-04\n", encoding="utf-8")
    ranking = effective_ranking(layout, 0, scores=SCORES)
    assert ranking.person_ranked == ("g0000-07", "g0000-01", "g0000-04")


def test_ranking_txt_without_pictures(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    layout.person_ranking_file(0).parent.mkdir(parents=True)
    layout.person_ranking_file(0).write_text("g0000-02\n", encoding="utf-8")
    assert effective_ranking(layout, 0).ids[0] == "g0000-02"


def test_sources_that_agree_combine(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-05"], "1-")
    layout.person_ranking_file(0).write_text("g0000-05\ng0000-02\n", encoding="utf-8")
    set_xattr(pictures["g0000-06"], TAGS, "rank3")
    ranking = effective_ranking(layout, 0)
    assert ranking.person_ranked == ("g0000-05", "g0000-02", "g0000-06")


# -- conflicts: exit code 3, the files named ---------------------------------------------------

def test_rename_and_ranking_txt_disagree(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-05"], "1-")
    layout.person_ranking_file(0).write_text("g0000-02\ng0000-05\n", encoding="utf-8")
    message = _error(layout)
    assert "1-g0000-05.png" in message and "ranking.txt line 2" in message
    assert "g0000-05" in message and str(layout.render_dir(0)) in message


def test_tag_and_rename_disagree(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    renamed = rename(pictures["g0000-05"], "1-")
    set_xattr(renamed, TAGS, "rank2")
    message = _error(layout)
    assert "1-g0000-05.png says rank 1" in message and "(tag rank2)" in message


@pytest.mark.parametrize("attribute, value, named", [
    (TAGS, "rank1,rank3", "g0000-03.png (tag rank1)"),   # two ranks on one picture
    (RATING, "eleven", "g0000-03.png: rating 'eleven'"),  # not a rating
    (RATING, "11", "g0000-03.png: rating '11'"),
])
def test_one_picture_saying_nonsense(run_and_placeholders: PlacedRun, attribute: str, value: str, named: str) -> None:
    layout, pictures = run_and_placeholders
    set_xattr(pictures["g0000-03"], attribute, value)
    assert named in _error(layout)


def test_two_genomes_with_one_rank(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-01"], "1-")
    rename(pictures["g0000-04"], "1_")
    message = _error(layout)
    assert "rank 1" in message and "1-g0000-01.png" in message and "1_g0000-04.png" in message


def test_one_rank_from_two_sources(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-01"], "2-")
    set_xattr(pictures["g0000-04"], TAGS, "rank2")
    message = _error(layout)
    assert "2-g0000-01.png" in message and "g0000-04.png (tag rank2)" in message


def test_ranking_txt_names_an_id_not_in_the_generation(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    layout.person_ranking_file(0).write_text("g0000-01\ng0000-99\ng0003-01\n", encoding="utf-8")
    message = _error(layout)
    assert "ranking.txt line 2" in message and "g0000-99" in message
    assert "ranking.txt line 3" in message and "g0003-01" in message


def test_ranking_txt_line_that_is_no_id(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    layout.person_ranking_file(0).write_text("g0000-01\nthe lake one\n", encoding="utf-8")
    assert "ranking.txt line 2" in _error(layout)


def test_ranking_txt_lists_an_id_twice(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    layout.person_ranking_file(0).write_text("g0000-01\ng0000-02\ng0000-01\n", encoding="utf-8")
    message = _error(layout)
    assert "ranking.txt line 1" in message and "ranking.txt line 3" in message


def test_renamed_picture_with_unknown_id(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    (layout.render_dir(0) / "1-holiday.png").write_bytes(b"x")
    (layout.render_dir(0) / "2-g0000-42.png").write_bytes(b"x")
    message = _error(layout)
    assert "1-holiday.png" in message and "2-g0000-42.png" in message


def test_rank_zero(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-01"], "0-")
    assert "0-g0000-01.png" in _error(layout)


def test_tag_on_a_picture_of_another_generation(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    stray = layout.render_dir(0) / "g0001-03.png"
    stray.write_bytes(b"x")
    set_xattr(stray, TAGS, "rank1")
    assert "g0001-03.png (tag rank1)" in _error(layout)


def test_ratings_contradict_ranks(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    first = rename(pictures["g0000-01"], "1-")
    second = rename(pictures["g0000-02"], "2-")
    set_xattr(first, RATING, "4")
    set_xattr(second, RATING, "8")
    message = _error(layout)
    assert "1-g0000-01.png (rating 4)" in message and "2-g0000-02.png (rating 8)" in message


def test_rated_above_the_first_but_not_ranked(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    first = rename(pictures["g0000-01"], "1-")
    set_xattr(first, RATING, "4")
    set_xattr(pictures["g0000-06"], RATING, "6")
    message = _error(layout)
    assert "g0000-06.png (rating 6)" in message and "1-g0000-01.png" in message


def test_several_problems_are_all_reported(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-01"], "1-")
    rename(pictures["g0000-02"], "1-")
    layout.person_ranking_file(0).write_text("g0000-77\n", encoding="utf-8")
    with pytest.raises(MultipleErrors) as caught:
        effective_ranking(layout, 0)
    assert caught.value.exit_code == 3 and len(caught.value.errors) == 2


def test_reading_writes_nothing(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-01"], "1-")
    before = sorted(p.name for p in layout.root.rglob("*"))
    effective_ranking(layout, 0)
    assert sorted(p.name for p in layout.root.rglob("*")) == before


# -- ranking.txt written, the decision file, scores.tsv ----------------------------------------

def test_write_user_ranking(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    ranking = write_person_ranking(layout, 0, ["g0000-03", "g0000-00"])
    assert ranking.person_ranked == ("g0000-03", "g0000-00")
    assert effective_ranking(layout, 0).person_ranked == ("g0000-03", "g0000-00")
    lines = [line for line in layout.person_ranking_file(0).read_text().splitlines() if not line.startswith("#")]
    assert lines == ["g0000-03", "g0000-00"]


@pytest.mark.parametrize("ids", [["g0000-03", "g0000-03"], ["g0000-03", "g0000-99"]])
def test_write_user_ranking_refuses_bad_ids(run_and_placeholders: PlacedRun, ids: list[str]) -> None:
    layout, _ = run_and_placeholders
    with pytest.raises(InputError):
        write_person_ranking(layout, 0, ids)
    assert not layout.person_ranking_file(0).exists()


def test_write_user_ranking_refuses_to_contradict_a_rename(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-05"], "1-")
    with pytest.raises(RankingError, match="1-g0000-05.png"):
        write_person_ranking(layout, 0, ["g0000-02", "g0000-05"])
    assert not layout.person_ranking_file(0).exists()


def test_decision_round_trip(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-06"], "1-")
    ranking = effective_ranking(layout, 0, scores={**SCORES, "g0000-02": 1 / 3}, measure_name="gcf")
    path = write_bred_ranking(layout, 0, ranking)
    assert path == layout.bred_ranking_file(0)
    assert path.read_text().splitlines()[:2] == ["rank\tid\tdecided_by\tscore", "1\tg0000-06\tuser\t2.0"]
    assert read_bred_ranking(layout, 0) == ranking
    assert read_bred_ranking(layout, 1) is None


def test_decision_of_unscored_ranking_has_empty_scores() -> None:
    ranking = Ranking(3, (RankEntry(1, "g0003-01", "id"),))
    assert bred_ranking_text(ranking) == "rank\tid\tdecided_by\tscore\n1\tg0003-01\tid\t\n"


def test_scores_file_of_the_score_stage(run_and_placeholders: PlacedRun) -> None:
    layout, _ = run_and_placeholders
    write_scores(layout, 0, SCORES, "kolmogorov")
    from terravolve.score.scores import measure_totals

    totals = measure_totals(layout, 0)
    assert totals is not None
    scores, name = totals
    assert name == "kolmogorov"
    assert list(effective_ranking(layout, 0, scores=scores, measure_name=name).ids) == BY_SCORE


def test_generation_ranking_reads_the_scores_file(run_and_placeholders: PlacedRun) -> None:
    layout, pictures = run_and_placeholders
    assert generation_ranking(layout, 0) == effective_ranking(layout, 0)  # never scored: by id
    write_scores(layout, 0, SCORES, "gcf", other={gid: -v for gid, v in SCORES.items()})
    rename(pictures["g0000-02"], "1-")
    ranking = generation_ranking(layout, 0)
    assert ranking == effective_ranking(layout, 0, scores=SCORES, measure_name="gcf") and ranking.decided_by == "user+gcf"
    other = generation_ranking(layout, 0, "kolmogorov")
    assert other.decided_by == "user+kolmogorov" and other.ids[1:] == tuple(reversed(ranking.ids[1:]))


@pytest.mark.parametrize("text, kind, label", [
    ("user", PERSON, "you"), ("user+gcf", PERSON, "you + gcf"), ("gcf", MEASURE, "gcf"),
    ("both+id", MEASURE, "both + id order"), ("id", ID_ORDER, "id order")])
def test_decider_parts_kind_label_and_text(text: str, kind: str, label: str) -> None:
    decider = Decider.parse(text)
    assert str(decider) == text and decider.kind == kind and decider.label == label
    assert decider.by_person == (kind == PERSON) and "user" not in decider.others
    assert Decider.of(["user", "user", *decider.others, "id"]).parts[0] == "user"


def test_ranking_decider_is_its_entries_in_rank_order() -> None:
    ranking = Ranking(0, (RankEntry(1, "g0000-01", "user"), RankEntry(2, "g0000-00", "gcf"),
                          RankEntry(3, "g0000-02", "user"), RankEntry(4, "g0000-03", "id")))
    assert ranking.decider == Decider(("user", "gcf", "id")) and ranking.decided_by == "user+gcf+id"
    assert ranking.entry("g0000-03").decider.kind == ID_ORDER


@pytest.mark.parametrize("prefix", ["1 ", "1  ", "#1-", "1)"])
def test_a_name_that_looks_ranked_but_cannot_be_read_is_a_problem_not_ignored(run_and_placeholders: PlacedRun,
                                                                               prefix: str) -> None:
    layout, pictures = run_and_placeholders
    rename(pictures["g0000-03"], prefix)
    message = _error(layout, scores=SCORES, measure_name="gcf")
    assert f"{prefix}g0000-03.png looks like rank 1 but is not a rank name: rename it 1-g0000-03.png" in message
