"""Fixtures of the render tests: a generation rendered once for a module, a planned job and a
small run."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.profile import Profile
from terravolve.render.generation import plan_jobs, run_jobs
from terravolve.render.job import RenderJob
from terravolve.run.settings import init_run
from tests.helpers.runs import TINY, Rendered, make_genome


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory, experiment1: Profile) -> Rendered:
    """Four random genomes and a duplicate of the first, rendered once for the module."""
    layout = Layout(tmp_path_factory.mktemp("run"))
    genomes = random_genomes(experiment1, 0, 4, seed=11)
    twin = genomes[0].derive("g0000-04", genomes[0].codes, genomes[0].origin)
    jobs = plan_jobs(layout, genomes + [twin], size=TINY)
    summary = run_jobs(jobs, n_jobs=2, progress=False)
    return layout, (jobs, summary)


@pytest.fixture
def job(tmp_path: Path, experiment1: Profile) -> RenderJob:
    """A planned job in a run folder; the tests put their own scene into its scene file."""
    [planned] = plan_jobs(Layout(tmp_path / "run"), [make_genome(experiment1, "g0000-00")], size=TINY)
    return planned


@pytest.fixture
def small_run(tmp_path: Path) -> Path:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 3)
    return layout.root
