"""The Makefile's generation steps: make redoes only what is out of date."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.model.genome_xml import read_genome, write_genome
from tests.helpers.house import PROJECT

pytestmark = pytest.mark.povray


def make(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    result = subprocess.run(["make", "--no-print-directory", *args], cwd=PROJECT, capture_output=True,
                            text=True, timeout=600)
    if check:
        assert result.returncode == 0, result.stdout + result.stderr
    return result


def picture_times(layout: Layout, generation: int) -> dict[str, int]:
    return {gid: path.stat().st_mtime_ns for gid, path in layout.pictures_by_id(generation).items()}


def test_make_redoes_only_what_is_out_of_date(tmp_path: Path) -> None:
    root = tmp_path / "run"
    layout = Layout(root)
    run = [f"RUN={root}", "SIZE=48x36"]
    make("init", *run, "POPULATION=4", "SEED=2")
    make("score", *run)
    assert layout.scores_file(0).is_file()
    first = picture_times(layout, 0)
    assert len(first) == 4
    again = make("score", *run)
    assert "render" not in again.stdout and picture_times(layout, 0) == first

    # Changing one genome re-renders only it; touching another re-renders nothing.
    changed = read_genome(layout.genome_file("g0000-01"))
    codes = list(changed.codes)
    codes[0] = (codes[0] + 40) % 256
    write_genome(changed.derive(changed.id, codes, changed.origin), layout.generation_dir(0))
    make("render", *run)
    now = picture_times(layout, 0)
    assert [gid for gid in now if now[gid] != first[gid]] == ["g0000-01"]
    os.utime(layout.genome_file("g0000-02"))
    make("render", *run)
    assert picture_times(layout, 0) == now

    # make next breeds from the person's ranking; right after, it has nothing to do.
    layout.person_ranking_file(0).write_text("g0000-03\ng0000-00\n")
    make("next", *run)
    assert layout.generations() == [0, 1] and layout.scores_file(1).is_file()
    bred = picture_times(layout, 1)
    second = make("next", *run, check=False)
    assert second.returncode != 0
    assert "generation 1 is not ranked" in second.stderr and "MEASURE=gcf" in second.stderr
    assert layout.generations() == [0, 1] and picture_times(layout, 1) == bred


def test_make_without_a_run_says_what_to_do(tmp_path: Path) -> None:
    result = make("render", f"RUN={tmp_path}", check=False)
    assert result.returncode != 0 and "run 'make init' first" in result.stderr


def test_make_help_lists_the_steps() -> None:
    out = make("help").stdout
    for target in ("demo", "test", "render", "score", "next", "auto", "report", "experiment1",
                   "experiment2"):
        assert f"make {target} " in out
