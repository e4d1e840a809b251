"""Tests of ``terravolve cluster slurm``: the job-array script is valid bash and asks for what it should."""

from __future__ import annotations

import shlex
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import all_commands, cli
from terravolve.render.shard import Shard
from terravolve.run.settings import init_run


def _sbatch_directives(text: str) -> dict[str, str]:
    """The ``#SBATCH --name=value`` lines as sbatch reads them (before the first command)."""
    found = {}
    for line in text.splitlines():
        if line.startswith("#SBATCH "):
            name, _, value = line.removeprefix("#SBATCH --").partition("=")
            [found[name]] = shlex.split(value)  # sbatch reads shell-like quotes
        elif line.strip() and not line.startswith("#"):
            break  # sbatch stops reading directives at the first command
    return found


def test_the_script_is_a_ready_job_array(spaced_root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    result = CliRunner().invoke(cli, ["cluster", "slurm", "0", "--root", str(spaced_root), "--tasks", "3",
                                      "--concurrent", "2", "--partition", "render", "--time", "0:30:00",
                                      "--mem", "1G", "--size", "64x48", "--timeout", "600"])
    assert result.exit_code == 0, result.output
    script = spaced_root / "renders" / "gen-0000" / ".work" / "render-array.sbatch"
    assert "sbatch" in result.output and str(script) in result.output
    text = script.read_text(encoding="utf-8")
    assert text.startswith("#!/bin/bash\n") and script.stat().st_mode & 0o111
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    assert _sbatch_directives(text) == {
        "job-name": "terravolve-gen-0000", "array": "1-3%2", "ntasks": "1", "cpus-per-task": "1",
        "output": str((spaced_root / "renders" / "gen-0000" / ".work" / "slurm-%A_%a.out").resolve()),
        "partition": "render", "time": "0:30:00", "mem": "1G"}
    command = shlex.split([line for line in text.splitlines() if line.startswith("exec ")][0])[1:]
    assert Path(command[0]).is_absolute() and Path(command[0]).name == "terravolve"
    assert command[1:] == ["render", "0", "--root", str(spaced_root.resolve()), "--shard", "auto", "--jobs", "1",
                           "--size", "64x48", "--quality", "draft", "--quiet", "--timeout", "600"]
    # the task's command is one terravolve itself accepts, and in task 2 of 3 it renders shard 2/3
    for name, value in (("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_MIN", "1"),
                        ("SLURM_ARRAY_TASK_COUNT", "3")):
        monkeypatch.setenv(name, value)
    render = all_commands()["render"]
    parsed = render.make_context("render", command[2:])
    assert parsed.params["root"] == spaced_root.resolve() and parsed.params["shard"] == Shard(2, 3)
    assert parsed.params["size"] == (64, 48) and parsed.params["jobs"] == 1
    assert parsed.params["no_sandbox"] is False  # POV-Ray runs sandboxed on the nodes


@pytest.mark.parametrize("opt_out", [["--no-sandbox"], {"TERRAVOLVE_NO_SANDBOX": "1"}])
def test_the_sandbox_opt_out_goes_into_the_tasks_command(spaced_root: Path, opt_out: list[str] | dict[str, str],
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT"):
        monkeypatch.setenv(name, "1")  # as in a task of the array, where --shard auto parses
    flags, env = (opt_out, {}) if isinstance(opt_out, list) else ([], opt_out)
    result = CliRunner().invoke(cli, ["cluster", "slurm", "0", "--root", str(spaced_root), *flags], env=env)
    assert result.exit_code == 0, result.output
    text = (spaced_root / "renders" / "gen-0000" / ".work" / "render-array.sbatch").read_text(encoding="utf-8")
    command = shlex.split([line for line in text.splitlines() if line.startswith("exec ")][0])[1:]
    assert command[-1] == "--no-sandbox"
    assert all_commands()["render"].make_context("render", command[2:]).params["no_sandbox"] is True


def test_the_default_is_one_task_per_genome_and_the_latest_generation(spaced_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "array.sh"
    result = CliRunner().invoke(cli, ["cluster", "slurm", "--root", str(spaced_root), "--out", str(out)])
    assert result.exit_code == 0, result.output
    directives = _sbatch_directives(out.read_text(encoding="utf-8"))
    assert directives["array"] == "1-5" and "partition" not in directives


def test_a_missing_generation_exits_1(spaced_root: Path) -> None:
    result = CliRunner().invoke(cli, ["cluster", "slurm", "7", "--root", str(spaced_root)])
    assert result.exit_code == 1
    assert not (spaced_root / "renders" / "gen-0007").exists()


def _script_lines(text: str) -> list[str]:
    """The lines bash runs: neither comments nor blank."""
    return [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def test_values_are_quoted_so_the_script_runs_only_its_command(spaced_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "array.sh"
    hostile = "render; touch INJECTED $(touch INJECTED2) 'q\"x"
    result = CliRunner().invoke(cli, ["cluster", "slurm", "0", "--root", str(spaced_root), "--out", str(out),
                                      "--partition", hostile, "--time", "1:00:00 `touch T`", "--mem", "1G'"])
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    assert subprocess.run(["bash", "-n", str(out)]).returncode == 0
    directives = _sbatch_directives(text)
    assert (directives["partition"], directives["time"], directives["mem"]) == (hostile, "1:00:00 `touch T`", "1G'")
    assert [line.split()[0] for line in _script_lines(text)] == ["set", "exec"]


@pytest.mark.parametrize("where", ["root", "--partition", "--time", "--mem"])
def test_a_control_character_in_a_directive_is_refused_with_one_line(tmp_path: Path, where: str) -> None:
    injected = "x\ntouch INJECTED\n#"
    root = tmp_path / (injected if where == "root" else "run")
    init_run(root, "experiment1", 2, 2)
    flags = [] if where == "root" else [where, injected]
    out = tmp_path / "array.sh"
    result = CliRunner().invoke(cli, ["cluster", "slurm", "0", "--root", str(root), "--out", str(out), *flags])
    assert result.exit_code == 3, result.output
    [line] = result.output.splitlines()
    assert "control character" in line and "one line" in line
    assert not out.exists() and not (tmp_path / "INJECTED").exists()
