"""Tests of the scene and render commands (click's CliRunner, real POV-Ray)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


def test_scene_writes_a_generation(init_root: Path) -> None:
    result = invoke("scene", "--root", str(init_root))
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (init_root / "renders" / "gen-0000" / ".work").glob("*.pov")) == [
        "g0000-00.pov", "g0000-01.pov", "g0000-02.pov"]


def test_scene_of_genome_files(init_root: Path) -> None:
    genome = init_root / "genomes" / "gen-0000" / "g0000-01.xml"
    result = invoke("scene", "--root", str(init_root), str(genome))
    assert result.exit_code == 0, result.output
    assert [p.name for p in (init_root / "renders" / "gen-0000" / ".work").glob("*.pov")] == ["g0000-01.pov"]


def test_scene_of_a_bad_genome_exits_3(init_root: Path) -> None:
    bad = init_root / "genomes" / "gen-0000" / "g0000-01.xml"
    bad.write_text("<genome", encoding="utf-8")
    result = invoke("scene", "--root", str(init_root), str(bad))
    assert result.exit_code == 3
    assert "g0000-01.xml" in result.output


@pytest.mark.parametrize("size", ["48", "0x36", "axb", "48x"])
def test_render_refuses_a_bad_size(init_root: Path, size: str) -> None:
    result = invoke("render", "--root", str(init_root), "--size", size)
    assert result.exit_code == 2
    assert "size" in result.output


@pytest.mark.povray
def test_render_a_generation_then_nothing(init_root: Path) -> None:
    folder = init_root / "renders" / "gen-0000"
    result = invoke("render", "--root", str(init_root), "--size", "48x36", "--jobs", "2")
    assert result.exit_code == 0, result.output
    assert "3 rendered, 0 up to date, 0 failed" in result.output
    assert sorted(p.name for p in folder.glob("*.png")) == ["g0000-00.png", "g0000-01.png", "g0000-02.png"]
    # a person sees the pictures and the tables; scenes, logs and keys are hidden
    assert sorted(p.name for p in folder.iterdir() if not p.name.startswith(".")) == [
        "g0000-00.png", "g0000-01.png", "g0000-02.png", "renders.tsv"]
    again = invoke("render", "--root", str(init_root), "--size", "48x36", "-q")
    assert again.exit_code == 0 and again.output == ""


@pytest.mark.povray
def test_a_failed_render_exits_4_naming_it(init_root: Path) -> None:
    folder = init_root / "renders" / "gen-0000"
    (folder / "g0000-02.png").mkdir(parents=True)  # a folder in the way of one picture
    result = invoke("render", "--root", str(init_root), "--size", "48x36")
    assert result.exit_code == 4
    assert "g0000-02: failed: cannot replace" in result.output and "Is a directory" in result.output
    assert "g0000-00" not in result.output.split("failed:")[-1]
    assert (folder / "g0000-00.png").is_file() and (folder / "g0000-01.png").is_file()
    # the user moves the folder away; a rerun renders only that one
    (folder / "g0000-02.png").rmdir()
    rerun = invoke("render", "--root", str(init_root), "--size", "48x36")
    assert rerun.exit_code == 0, rerun.output
    assert "1 rendered, 2 up to date, 0 failed" in rerun.output


@pytest.mark.povray
def test_an_edited_scene_is_not_what_is_rendered(init_root: Path) -> None:
    """Issue 13's attack: a received run folder whose .pov writes a file; the scene comes from the genome."""
    import uuid

    folder = init_root / "renders" / "gen-0000"
    assert invoke("render", "--root", str(init_root), "--size", "48x36", "-q").exit_code == 0
    pictures = {p.name: p.read_bytes() for p in folder.glob("*.png")}
    target = Path(f"/tmp/pwned-{uuid.uuid4().hex}")
    scenes = {p.name: p.read_text(encoding="utf-8") for p in (folder / ".work").glob("*.pov")}
    for name, text in scenes.items():
        lines = text.splitlines(keepends=True)
        lines[3:3] = [f'# /**/ fopen O "{target}" write\n', '# /**/ write (O,"x")\n', "# /**/ fclose O\n"]
        (folder / ".work" / name).write_text("".join(lines), encoding="utf-8")
    (folder / "g0000-01.png").unlink()
    result = invoke("render", "--root", str(init_root), "--size", "48x36")
    assert result.exit_code == 0, result.output
    assert "1 rendered, 2 up to date, 0 failed" in result.output  # the edits change no key
    assert not target.exists()
    assert {p.name: p.read_bytes() for p in folder.glob("*.png")} == pictures
    assert {p.name: p.read_text(encoding="utf-8") for p in (folder / ".work").glob("*.pov")} == scenes


@pytest.mark.povray
def test_a_timeout_exits_4(init_root: Path) -> None:
    result = invoke("render", "--root", str(init_root), "--size", "640x480", "--timeout", "0.5", "-q")
    assert result.exit_code == 4
    assert "g0000-00: timeout: killed after 0.5 s" in result.output
    assert not list((init_root / "renders" / "gen-0000").glob("*.png"))


def test_render_without_a_run_exits_1(tmp_path: Path) -> None:
    result = invoke("render", "--root", str(tmp_path))
    assert result.exit_code == 1
    assert "terravolve init" in result.output


@pytest.mark.povray
def test_render_json_counts_every_picture(init_root: Path) -> None:
    import json

    result = invoke("render", "--root", str(init_root), "--size", "32x24", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["generation"] == 0 and summary["failed"] == []
    assert summary["counts"]["rendered"] == 3 and summary["counts"]["cached"] == 0
    assert [p["id"] for p in summary["pictures"]] == ["g0000-00", "g0000-01", "g0000-02"]
    again = json.loads(invoke("render", "--root", str(init_root), "--size", "32x24", "--json").output)
    assert again["counts"]["cached"] == 3 and again["counts"]["rendered"] == 0


def test_a_bad_shard_is_a_usage_error(tmp_path: Path) -> None:
    init_run(tmp_path / "run", "experiment1", 4, 1)
    result = CliRunner().invoke(cli, ["render", "--root", str(tmp_path / "run"), "--shard", "3/2"])
    assert result.exit_code == 2 and "1 <= K <= N" in result.output
    result = CliRunner().invoke(cli, ["render", "--root", str(tmp_path / "run"), "--shard", "auto"],
                                env={"SLURM_ARRAY_TASK_ID": None})
    assert result.exit_code == 2 and "job array" in result.output


def _loky_children() -> list[int]:
    """This process's child processes that are loky workers (not loky's resource tracker, which
    exits with this process)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (entry / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == os.getpid() and b"loky" in cmdline and b"resource_tracker" not in cmdline:
            found.append(int(entry.name))
    return found


@pytest.mark.povray
def test_the_render_workers_end_with_the_command(init_root: Path) -> None:
    result = invoke("render", "--root", str(init_root), "--size", "32x24", "--jobs", "2", "--backend", "loky")
    assert result.exit_code == 0, result.output
    assert "3 rendered" in result.output
    assert _loky_children() == []


@pytest.mark.povray
def test_render_in_a_run_folder_whose_path_has_a_space_an_equals_sign_and_a_non_ascii_letter(
        tmp_path: Path) -> None:
    root = tmp_path / "a b=é"
    assert invoke("init", "--root", str(root), "--population", "2").exit_code == 0
    result = invoke("render", "--root", str(root), "--size", "32x24")
    assert result.exit_code == 0, result.output
    assert "2 rendered" in result.output
    assert sorted(p.name for p in (root / "renders" / "gen-0000").glob("*.png")) == ["g0000-00.png", "g0000-01.png"]
