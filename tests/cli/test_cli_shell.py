"""Shell habits: a command whose reader went away stops quietly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def test_a_closed_pipe_ends_a_command_quietly(tmp_path: Path) -> None:
    from terravolve.run.settings import init_run

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 16, 1)
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the command writes (as `| head -1` once it has its line)
    try:
        done = subprocess.run([sys.executable, "-m", "terravolve", "rank", "0", "--root", str(layout.root)],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
