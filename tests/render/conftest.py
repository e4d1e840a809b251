"""Fixtures of the render tests: a generation rendered once for a module."""

from __future__ import annotations

import pytest

from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.profile import Profile
from terravolve.render.generation import plan_jobs, run_jobs
from tests.helpers.runs import TINY, Rendered


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory, experiment1: Profile) -> Rendered:
    """Four random genomes and a duplicate of the first, rendered once for the module."""
    layout = Layout(tmp_path_factory.mktemp("run"))
    genomes = random_genomes(experiment1, 0, 4, seed=11)
    twin = genomes[0].derive("g0000-04", genomes[0].codes, genomes[0].origin)
    jobs = plan_jobs(layout, genomes + [twin], TINY)
    summary = run_jobs(jobs, n_jobs=2, progress=False)
    return layout, (jobs, summary)
