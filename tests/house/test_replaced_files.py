"""Every file of a run replaced by something a file should not be (a FIFO, a symbolic link to a
folder, random bytes): the commands that read it end on one line with an exit code of docs/architecture.md,
never a traceback or a hang (issue 13's battery, in small: by hand it also ran dangling links,
folders and empty files through seven commands, 630 runs)."""

from __future__ import annotations

import os
import random
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.paths import Layout

KINDS = ("fifo", "link to a folder", "random bytes")  # (by hand: dangling links, folders, empty files too)
COMMANDS = (["report"], ["breed", "0"])


def _targets(layout: Layout) -> list[Path]:
    return sorted(p.relative_to(layout.root) for p in layout.root.rglob("*")
                  if p.is_file() and "report" not in p.parts and ".work" not in p.parts)


def _replace(path: Path, kind: str, folder: Path, rng: random.Random) -> None:
    path.unlink()
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dangling link":
        path.symlink_to(folder / "nowhere")
    elif kind == "link to a folder":
        path.symlink_to(folder)
    elif kind == "random bytes":
        path.write_bytes(bytes(rng.randrange(256) for _ in range(300)))
    else:
        path.mkdir()


@pytest.mark.slow  # every run file under every command that reads it: about 25 s
def test_every_file_replaced_by_what_it_should_not_be_ends_on_one_line(scored_run: Layout,
                                                                         tmp_path: Path) -> None:
    rng = random.Random(13)
    targets = _targets(scored_run)
    assert len(targets) >= 10
    bad = []
    for target in targets:
        for kind in KINDS:
            work = tmp_path / "w"
            shutil.rmtree(work, ignore_errors=True)
            shutil.copytree(scored_run.root, work, symlinks=True)
            _replace(work / target, kind, work / "genomes", rng)
            for command in COMMANDS:
                result = CliRunner().invoke(cli, [*command, "--root", str(work)])
                crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
                if crashed or result.exit_code not in (0, 1, 3, 4):
                    bad.append(f"{target} as {kind}, {' '.join(command)}: exit {result.exit_code}, "
                               f"{type(result.exception).__name__}: {result.exception}")
                elif result.exit_code != 0:
                    lines = [line for line in result.output.splitlines() if line.startswith("terravolve: ")]
                    if not lines:
                        bad.append(f"{target} as {kind}, {' '.join(command)}: exit {result.exit_code} "
                                   f"without an error line: {result.output[-200:]!r}")
    assert bad == []
