"""Helpers of the command-line tests: the CLI run in-process, or in a process of its own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner, Result

from terravolve.cli import cli


def invoke(*args: str | Path) -> Result:
    """Run ``terravolve ARGS`` with click's CliRunner; an unexpected exception fails the test."""
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def invoke_catching(*args: str | Path) -> Result:
    """Run ``terravolve ARGS``; an unexpected exception ends up in the result, as click does by default."""
    return CliRunner().invoke(cli, [str(a) for a in args])


def invoke_process(*args: str | Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``python -m terravolve ARGS`` in a process of its own, killed after ``timeout`` seconds
    (subprocess.TimeoutExpired then fails the test): for what could block, such as reading a FIFO."""
    return subprocess.run([sys.executable, "-m", "terravolve", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)
