"""Shared set-up of the command-line tests: the CLI run in-process, and a small run made by init."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from terravolve.cli import cli


def invoke(*args: str | Path) -> Result:
    """Run ``terravolve ARGS`` with click's CliRunner; an unexpected exception fails the test."""
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def invoke_catching(*args: str | Path) -> Result:
    """Run ``terravolve ARGS``; an unexpected exception ends up in the result, as click does by default."""
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture()
def run(tmp_path: Path) -> Path:
    """A run folder of 3 genomes, seed 8, made by ``terravolve init``."""
    root = tmp_path / "run"
    result = invoke("init", "--root", str(root), "--population", "3", "--seed", "8")
    assert result.exit_code == 0, result.output
    return root


def invoke_process(*args: str | Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``python -m terravolve ARGS`` in a process of its own, killed after ``timeout`` seconds
    (subprocess.TimeoutExpired then fails the test): for what could block, such as reading a FIFO."""
    return subprocess.run([sys.executable, "-m", "terravolve", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)
