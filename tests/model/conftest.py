"""Fixtures of the model tests: the Layout of the shared ``run_root``, and the experiment2 profile."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.model.profile import Profile, load_profile


@pytest.fixture
def run_root_layout(run_root: Path) -> Layout:
    """The Layout of ``run_root`` (16 genomes of experiment1, seed 7)."""
    return Layout(run_root)


@pytest.fixture(scope="session")
def experiment2() -> Profile:
    return load_profile("experiment2")
