"""Fixtures of the command-line tests: small runs for the commands to work on."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from tests.helpers.cli import invoke
from tests.helpers.runs import make_run


@pytest.fixture
def init_root(tmp_path: Path) -> Path:
    """A run folder of 3 genomes, seed 8, made by ``terravolve init``."""
    root = tmp_path / "run"
    result = invoke("init", "--root", str(root), "--population", "3", "--seed", "8")
    assert result.exit_code == 0, result.output
    return root


@pytest.fixture
def run_of_eight(tmp_path: Path) -> Layout:
    """A run of 8 genomes, seed 11, for the ga and rank commands."""
    return make_run(tmp_path / "run", population=8, seed=11)
