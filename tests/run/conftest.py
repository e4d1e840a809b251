"""Fixtures of the run tests: a run to branch from."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke
from tests.helpers.runs import BRANCH_POPULATION


@pytest.fixture
def source(tmp_path: Path) -> Layout:
    """A run of 6 genomes with two generations (generation 1 bred in id order; nothing rendered)."""
    root = tmp_path / "first run"  # a space in the path: recorded and linked as it is
    init_run(root, "experiment1", BRANCH_POPULATION, 21)
    assert invoke("breed", "--root", str(root), "-q").exit_code == 0
    return Layout(root)
