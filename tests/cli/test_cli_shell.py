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


def test_every_option_may_come_from_the_environment(tmp_path: Path) -> None:
    env = {**os.environ, "TERRAVOLVE_INIT_POPULATION": "3", "TERRAVOLVE_INIT_SEED": "7"}
    done = subprocess.run([sys.executable, "-m", "terravolve", "init", "--root", str(tmp_path / "run")],
                          env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert len(list((tmp_path / "run" / "genomes" / "gen-0000").glob("*.xml"))) == 3
    assert "seed = 7" in (tmp_path / "run" / "genomes" / "run.toml").read_text(encoding="utf-8")


def test_completion_prints_code_that_completes_profiles(tmp_path: Path) -> None:
    for shell in ("bash", "zsh", "fish"):
        done = subprocess.run([sys.executable, "-m", "terravolve", "completion", shell],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0 and "_TERRAVOLVE_COMPLETE" in done.stdout, done.stderr
    env = {**os.environ, "COMP_WORDS": "terravolve init --profile experi", "COMP_CWORD": "3",
           "_TERRAVOLVE_COMPLETE": "bash_complete"}
    done = subprocess.run([sys.executable, "-m", "terravolve"], env=env, capture_output=True, text=True,
                          timeout=60, cwd=tmp_path)
    assert done.stdout.split() == ["plain,experiment1", "plain,experiment2"], done.stdout


def test_completion_completes_measures_generations_and_ids(tmp_path: Path) -> None:
    from terravolve.run.settings import init_run

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 1)

    def complete(words: str) -> list[str]:
        env = {**os.environ, "COMP_WORDS": words, "COMP_CWORD": str(len(words.split()) - 1),
               "_TERRAVOLVE_COMPLETE": "bash_complete"}
        done = subprocess.run([sys.executable, "-m", "terravolve"], env=env, capture_output=True, text=True,
                              timeout=60, cwd=layout.root)
        return [line.split(",", 1)[1] for line in done.stdout.split()]

    assert complete("terravolve evolve --measure colour") == ["colourfulness"]
    assert "kolmogorov" in complete("terravolve next --measure k")
    assert complete("terravolve render 0") == ["0"]
    assert complete("terravolve export g0000-0") == ["g0000-00", "g0000-01", "g0000-02"]
