"""A full disk and a read-only run folder end on one line naming the path and the cause, exit 1,
with nothing half-written (issue 13, item 8). Needs root for mount; skipped where it cannot mount."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli, os_error_line
from terravolve.core import atomic
from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.house import painted_run
from tests.helpers.runs import snapshot


def _one_line_failure(args: list[str]) -> str:
    result = CliRunner().invoke(cli, args)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        f"{type(result.exception).__name__}: {result.exception}"
    assert result.exit_code == 1, result.output
    lines = result.output.splitlines()
    assert len(lines) == 1 and lines[0].startswith("terravolve: error: "), result.output
    return lines[0]


READ_ONLY_COMMANDS = {
    "score": ["score", "0"],
    "rank": ["rank", "0", "g0000-01", "g0000-02"],
    "breed": ["breed", "0"],
    "report": ["report"],
    "init": ["init", "--force"],
    "cluster": ["cluster", "slurm", "0"],
    "scene": ["scene", "0"],
    "render": ["render", "0", "--size", "16x12"],
    "evolve": ["evolve", "-n", "1", "--size", "16x12"],
    "next": ["next", "--size", "16x12"],
    "export": ["export", "g0000-01", "--size", "16x12"],
    "keep": ["keep", "g0000-01"],
}


@pytest.mark.parametrize("command", sorted(READ_ONLY_COMMANDS))
def test_a_read_only_run_folder_gives_one_line(read_only_run: Layout, command: str) -> None:
    args = [*READ_ONLY_COMMANDS[command], "--root", str(read_only_run.root)]
    before = snapshot(read_only_run.root)
    line = _one_line_failure(args)
    assert "Read-only file system" in line, line
    assert str(read_only_run.root) in line, line
    assert snapshot(read_only_run.root) == before


def test_init_on_a_full_disk_gives_one_line_and_leaves_nothing(small_disk: Path) -> None:
    root = small_disk / "run"
    line = _one_line_failure(["init", "--root", str(root), "--population", "60", "--seed", "1"])
    assert "No space left on device" in line and str(root) in line, line
    leftovers = [p for p in small_disk.rglob("*") if p.is_file()]
    assert leftovers == [], leftovers


def test_report_on_a_full_disk_gives_one_line_and_leaves_nothing_half_written(small_disk: Path) -> None:
    layout = painted_run(small_disk / "run")
    filler = small_disk / "filler"
    with filler.open("wb", buffering=0) as handle:  # fill the disk to its last block
        try:
            while True:
                handle.write(b"\0" * 4096)
                handle.flush()
        except OSError as exc:
            assert exc.errno == errno.ENOSPC
    line = _one_line_failure(["report", "--root", str(layout.root)])
    assert "No space left on device" in line, line
    for path in layout.report_dir.glob("*"):
        assert not path.name.startswith("."), f"temporary file left: {path}"
        if path.suffix == ".png":
            assert path.read_bytes().rstrip().endswith(b"IEND\xaeB`\x82"), f"half-written: {path}"


def _fill(disk: Path) -> None:
    with (disk / "filler").open("wb", buffering=0) as handle:  # to its last block
        try:
            while True:
                handle.write(b"\0" * 4096)
        except OSError as exc:
            assert exc.errno == errno.ENOSPC


FULL_DISK_COMMANDS = {
    "render": ["render", "0", "--size", "16x12"],
    "evolve": ["evolve", "-n", "1", "--size", "16x12"],
    "next": ["next", "--size", "16x12"],
    "export": ["export", "g0000-01", "--size", "16x12"],
}


@pytest.mark.parametrize("command", sorted(FULL_DISK_COMMANDS))
def test_rendering_on_a_full_disk_gives_one_line_and_no_picture(small_disk: Path, command: str) -> None:
    layout, _, _ = init_run(small_disk / "run", "experiment1", 4, 8)
    _fill(small_disk)
    line = _one_line_failure([*FULL_DISK_COMMANDS[command], "--root", str(layout.root)])
    assert "No space left on device" in line and str(layout.root) in line, line
    for path in layout.root.rglob("*"):
        assert not (path.is_file() and path.suffix == ".png"), f"a picture from a full disk: {path}"
        assert not atomic.is_temporary(path.name), f"temporary file left: {path}"


def test_the_safety_net_names_the_file_and_the_cause() -> None:
    line = os_error_line(OSError(errno.ENOSPC, "No space left on device", "/run/x.png"))
    assert line == "/run/x.png: No space left on device"
