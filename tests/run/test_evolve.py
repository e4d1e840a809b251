"""The autopilot and the hand-ranked step, end to end with real POV-Ray at a tiny size."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.images import image_size
from terravolve.core.paths import Layout
from terravolve.ga.breed import BreedSettings, breed_genomes
from terravolve.rank.ranking import read_bred_ranking
from terravolve.run.breeding import read_generation
from terravolve.run.settings import init_run, read_settings
from tests.helpers.runs import snapshot

pytestmark = pytest.mark.povray
TINY = ["--size", "48x36", "-q"]


def terravolve(*args: str) -> None:
    result = CliRunner().invoke(cli, list(args))
    assert result.exit_code == 0, result.output


def test_autopilot_then_the_person_ranks(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 16, 11)
    layout = Layout(root)
    terravolve("evolve", "--generations", "2", "--measure", "gcf", *TINY, "--root", str(root))
    assert layout.generations() == [0, 1, 2]
    assert (layout.scores_file(2)).is_file() and len(layout.pictures_by_id(2)) == 16
    for generation in (0, 1):
        decision = read_bred_ranking(layout, generation)
        assert decision is not None and decision.decided_by == "gcf"
    assert read_bred_ranking(layout, 2) is None  # handed back: the person decides generation 2
    # The person picks three pictures, not the measure's favourites, by renaming them.
    picks = ["g0002-13", "g0002-04", "g0002-09"]
    for rank, gid in enumerate(picks, start=1):
        picture = layout.picture_file(gid)
        picture.rename(picture.with_name(f"{rank}-{picture.name}"))
    terravolve("breed", "--root", str(root))
    decision = read_bred_ranking(layout, 2)
    assert decision is not None and decision.ids[:3] == tuple(picks)
    assert decision.decided_by == "user+gcf"
    children = read_generation(layout, 3)
    slots = [p for child in children for p in child.origin.parents]
    # Over many seeds of the same ranking the top three are drawn far more often than chance.
    ranked = [g for gid in decision.ids for g in read_generation(layout, 2) if g.id == gid]
    draws = [p for seed in range(300) for child in breed_genomes(ranked, 3, BreedSettings(seed, 0))
             for p in child.origin.parents]
    share = np.mean([p in picks for p in draws])
    assert share > 0.28 > 3 / 16 + 0.05, share
    assert set(slots) <= set(decision.ids)
    # Renamed pictures were not rendered again when generation 2 was looked at.
    assert not any(layout.picture_file(gid).exists() for gid in picks)


def test_interrupted_autopilot_resumes_to_the_same_result(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "terravolve", "evolve", "-n", "2", *TINY]
    whole, broken = tmp_path / "whole", tmp_path / "broken"
    for root in (whole, broken):
        init_run(root, "experiment1", 6, 5)
    subprocess.run([*command, "--root", str(whole)], check=True, timeout=300)
    process = subprocess.Popen([*command, "--root", str(broken)], start_new_session=True)
    deadline = time.monotonic() + 120
    while not (broken / "genomes" / "gen-0001").exists():
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    assert not (broken / "renders" / "gen-0002" / "scores.tsv").exists()
    subprocess.run([*command, "--root", str(broken)], check=True, timeout=300)

    def outcome(root: Path) -> dict[str, bytes]:
        files = snapshot(root)
        return {k: v for k, v in files.items() if k.endswith((".xml", ".png", "ranking.tsv", "scores.tsv"))}

    assert outcome(broken) == outcome(whole)
    assert len([k for k in outcome(whole) if k.endswith(".png")]) == 18


def test_next_needs_a_ranking_or_a_measure(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment2", 4, 3)
    layout = Layout(root)
    result = CliRunner().invoke(cli, ["next", *TINY, "--root", str(root)])
    assert result.exit_code == 3
    assert "generation 0 is not ranked" in result.output and "--measure" in result.output
    assert layout.generations() == [0]
    layout.person_ranking_file(0).write_text("g0000-02\n")
    terravolve("next", *TINY, "--root", str(root))
    assert layout.generations() == [0, 1] and len(layout.pictures_by_id(1)) == 4
    decision = read_bred_ranking(layout, 0)
    assert decision is not None and decision.decided_by == "user+gcf"
    terravolve("next", "--measure", "kolmogorov", *TINY, "--root", str(root))
    decision = read_bred_ranking(layout, 1)
    assert decision is not None and decision.decided_by == "kolmogorov"


def test_an_unfinished_autopilot_of_another_measure_is_not_mixed(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 4, 3)
    layout = Layout(root)
    layout.autopilot_file.parent.mkdir(parents=True)
    layout.autopilot_file.write_text('start = 0\ntarget = 3\nmeasure = "both"\n')
    before = snapshot(root)
    result = CliRunner().invoke(cli, ["evolve", "-n", "1", "--measure", "gcf", *TINY, "--root", str(root)])
    assert result.exit_code == 1 and "--measure both" in result.output
    assert snapshot(root) == before


def test_an_autopilot_the_person_stopped_makes_way_for_another_measure(tmp_path: Path) -> None:
    from terravolve.render.settings import RenderSettings
    from terravolve.run.autopilot import plan_autopilot

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 3)
    layout.autopilot_file.parent.mkdir(parents=True)
    layout.autopilot_file.write_text('start = 0\ntarget = 3\nmeasure = "both"\nstopped = true\n'
                                     'size = "48x36"\nquality = "draft"\n')
    settings = RenderSettings((48, 36))
    plan, resumed = plan_autopilot(layout, 1, "gcf", render=settings)
    assert not resumed and (plan.measure, plan.target, plan.stopped) == ("gcf", 1, False)
    plan, resumed = plan_autopilot(layout, 1, "both", render=settings)
    assert resumed and plan.target == 3  # asked for again as it was: it resumes


def _pictures(root: Path) -> dict[str, bytes]:
    return {k: v for k, v in snapshot(root).items() if k.endswith(".png")}


def _attributes(path: Path) -> dict[str, bytes]:
    return {name: os.getxattr(path, name) for name in os.listxattr(path) if name.startswith("user.")}


def _rank_generation_1(layout: Layout) -> None:
    """A person ranks generation 1 in a file manager: a tag, a rating and a rename."""
    os.setxattr(layout.picture_file("g0001-02"), "user.xdg.tags", b"rank1")
    os.setxattr(layout.picture_file("g0001-00"), "user.baloo.rating", b"8")
    layout.picture_file("g0001-01").rename(layout.render_dir(1) / "2-g0001-01.png")


def test_next_after_a_small_autopilot_keeps_the_persons_ranking(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 3, 6)
    layout = Layout(root)
    terravolve("evolve", "-n", "1", *TINY, "--root", str(root))
    assert read_settings(layout).size == (48, 36)  # the first command that rendered recorded it
    _rank_generation_1(layout)
    ranked = _pictures(root)
    terravolve("next", "-q", "--root", str(root))  # no --size: the run's
    assert {k: v for k, v in _pictures(root).items() if "gen-0001" in k} == {
        k: v for k, v in ranked.items() if "gen-0001" in k}
    assert _attributes(layout.picture_file("g0001-02")) == {"user.xdg.tags": b"rank1"}
    assert _attributes(layout.picture_file("g0001-00")) == {"user.baloo.rating": b"8"}
    decision = read_bred_ranking(layout, 1)
    assert decision is not None and decision.ids[:2] == ("g0001-02", "g0001-01")
    assert decision.decided_by.startswith("user")
    assert {image_size(p) for p in layout.all_pictures(2)} == {(48, 36)}


def test_next_and_evolve_refuse_to_render_a_ranked_generation_again(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 3, 6)
    layout = Layout(root)
    terravolve("evolve", "-n", "1", *TINY, "--root", str(root))
    _rank_generation_1(layout)
    settings = layout.settings_file.read_text(encoding="utf-8")
    layout.settings_file.write_text(settings.replace('size = "48x36"', 'size = "64x48"'), encoding="utf-8")
    before = snapshot(root)
    for command in (["next"], ["next", "--measure", "gcf"], ["evolve", "-n", "1", "--restart"]):
        result = CliRunner().invoke(cli, [*command, "-q", "--root", str(root)])
        assert result.exit_code == 3, result.output
        assert len(result.output.splitlines()) == 1
        assert "generation 1 has your ranking" in result.output and "pictures are 48x36, not 64x48" in result.output
        assert _pictures(root) == {k: v for k, v in before.items() if k.endswith(".png")}
        assert layout.generations() == [0, 1]
    # an explicit size other than the run's is refused before anything happens
    layout.settings_file.write_text(settings, encoding="utf-8")
    before = snapshot(root)
    result = CliRunner().invoke(cli, ["next", "--size", "64x48", "--root", str(root)])
    assert result.exit_code == 3 and "this run renders at size 48x36, not 64x48" in result.output
    assert snapshot(root) == before


def test_an_unfinished_autopilot_at_another_size_or_quality_is_not_mixed(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 4, 3)
    layout = Layout(root)
    layout.autopilot_file.parent.mkdir(parents=True)
    for state, message in (('size = "64x48"\nquality = "draft"\n', "--size 64x48 --quality draft"),
                           ('size = "48x36"\nquality = "final"\n', "--size 48x36 --quality final")):
        layout.autopilot_file.write_text('start = 0\ntarget = 3\nmeasure = "gcf"\n' + state)
        before = snapshot(root)
        result = CliRunner().invoke(cli, ["evolve", "-n", "1", *TINY, "--root", str(root)])
        assert result.exit_code == 3, result.output
        assert "an autopilot run rendered at" in result.output and message in result.output
        assert snapshot(root) == before


@pytest.mark.parametrize("command", [["evolve", "-n", "1"], ["next", "--measure", "gcf"]])
def test_render_failures_in_evolve_and_next_are_render_errors(tmp_path: Path, command: list[str]) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 4, 3)
    result = CliRunner().invoke(cli, [*command, "--size", "64x48", "--timeout", "0.01", "-q", "--root", str(root)])
    assert result.exit_code == 4, result.output
    assert "4 of 4 render(s) failed" in result.output
    for index in range(4):
        assert f"g0000-0{index}: timeout" in result.output
    assert "no picture" not in result.output
    assert Layout(root).generations() == [0]
