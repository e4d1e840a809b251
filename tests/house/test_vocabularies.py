"""The status vocabularies are StrEnums, each in one place; their text is what the files, pages and
JSON have always said."""

from __future__ import annotations

import json

from terravolve.rank.ranking import ID_ORDER, MEASURE, PERSON, Decider, DeciderKind
from terravolve.render.manifest import MANIFEST_STATUSES, RenderCounts
from terravolve.report.gather import DECIDED, HINT, PENDING, UNRANKED, RankingStatus
from terravolve.report.history import UNDECIDED, GenerationStats, history_columns
from terravolve.studio.steps import AUTOPILOT, EXPORT, NEXT, STEER, JobState, StepKind


def test_each_vocabulary_is_one_enum_and_its_names_are_its_members() -> None:
    assert [PERSON, MEASURE, ID_ORDER, UNDECIDED] == list(DeciderKind) == ["person", "measure", "id", "undecided"]
    assert [DECIDED, PENDING, HINT, UNRANKED] == list(RankingStatus) == ["decided", "pending", "hint", "unranked"]
    assert [NEXT, AUTOPILOT, EXPORT, STEER] == list(StepKind) == ["next", "autopilot", "export", "steer"]


def test_deciders_say_their_kind_as_a_member() -> None:
    assert Decider(("user", "gcf")).kind is DeciderKind.PERSON
    assert Decider(("gcf", "id")).kind is DeciderKind.MEASURE
    assert Decider(("id",)).kind is DeciderKind.ID_ORDER
    assert GenerationStats(0, 4).decider is DeciderKind.UNDECIDED


def test_members_read_as_plain_text_in_json_and_in_formatted_text() -> None:
    assert json.dumps(JobState(NEXT).to_dict()["kind"]) == '"next"'
    assert f"{PENDING}-{DeciderKind.PERSON}" == "pending-person"
    assert json.dumps(GenerationStats(0, 4).to_dict()["decider"]) == '"undecided"'


def test_render_counts_by_status_follow_the_manifest_statuses() -> None:
    counts = RenderCounts(rendered=1, cached=2, copied=3, failed=4, seconds=1.5)
    assert counts.by_status() == {"rendered": 1, "cached": 2, "copied": 3, "failed": 4}
    assert list(counts.by_status()) == list(MANIFEST_STATUSES)
    assert history_columns([])[-5:] == ["rendered", "cached", "copied", "failed", "render_seconds"]
    assert GenerationStats(0, 4, renders=counts).to_dict()["renders"] == {
        "rendered": 1, "cached": 2, "copied": 3, "failed": 4, "seconds": 1.5}
