"""Fixtures of the model tests: the Layout of the shared ``run_root``."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout


@pytest.fixture
def run_root_layout(run_root: Path) -> Layout:
    """The Layout of ``run_root`` (16 genomes of experiment1, seed 7)."""
    return Layout(run_root)
