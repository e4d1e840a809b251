"""Fixtures of the rank tests: a run with placeholder pictures, and a run a simulated person ranked."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.runs import PlacedRun, make_run, place_pictures
from tests.helpers.taste import POPULATION, noise_generation, person_ranks


@pytest.fixture
def run_and_placeholders(tmp_path: Path) -> PlacedRun:
    layout = make_run(tmp_path / "run", population=8)
    return layout, place_pictures(layout)


@pytest.fixture()
def person_ranked_run(tmp_path: Path) -> Layout:
    """A run of four generations (no renders: noise pictures); the person ranked 0, 1 and 2."""
    layout, _, _ = init_run(tmp_path / "run", "experiment1", POPULATION, 1)
    for path in layout.genome_files(0):
        path.unlink()
    for generation in range(4):
        noise_generation(layout, generation)
    for generation in range(3):
        person_ranks(layout, generation)
    return layout
