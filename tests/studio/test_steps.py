"""The breeder's progress as the studio's status line shows it."""

from __future__ import annotations

from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.render.job import RenderRecord
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings
from terravolve.studio.steps import NEXT, Breeder, JobState


def _record(gid: str, status: RenderStatus) -> RenderRecord:
    return RenderRecord(gid, status, 0.0, Path(f"{gid}.log"))


def test_a_breed_names_the_new_generation_first_not_the_one_bred_from(run_root: Path) -> None:
    layout = Layout(run_root)
    breeder = Breeder(layout, RenderSettings(size=(32, 24)))
    ids = layout.genome_ids(0)
    # What start_next sets before its thread reads anything: the generation it makes, and its size.
    breeder._state = JobState(NEXT, running=True, generation=1, total=len(ids), frozen=0)
    for gid in ids:  # the generation bred from, found up to date before breeding
        breeder._watch(0, _record(gid, RenderStatus.CACHED))
    state = breeder.state()
    assert (state.generation, state.done, state.total) == (1, 0, 16)
    breeder._watch(1, _record("g0001-00", RenderStatus.RENDERED))
    breeder._watch(1, _record("g0001-01", RenderStatus.CACHED))  # copied or cached in the new one: done too
    state = breeder.state()
    assert (state.generation, state.done, state.total) == (1, 2, 16)
    breeder._watch(0, _record(ids[0], RenderStatus.RENDERED))  # the autopilot renders a missing one first
    assert breeder.state().generation == 0
