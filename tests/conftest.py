"""Shared fixtures: run folders, genomes and the CLI runner."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from pipeline.paths import Layout
from pipeline.run import init_run


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.fixture
def run_root(tmp_path: Path) -> Path:
    """A run folder with a 16-genome generation 0 of experiment1, seed 7."""
    root = tmp_path / "run"
    init_run(root, "experiment1", 16, 7)
    return root


@pytest.fixture
def layout(run_root: Path) -> Layout:
    return Layout(run_root)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes, to prove nothing changed."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}
