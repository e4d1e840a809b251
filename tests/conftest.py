"""Shared fixtures: run folders, genomes, a rendered generation and the CLI runner."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.model.genome import random_genomes
from terravolve.core.paths import Layout
from terravolve.model.profile import Profile, load_profile
from terravolve.render.generation import plan_jobs, run_jobs
from terravolve.run.settings import init_run
from tests.helpers.runs import TINY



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


@pytest.fixture(scope="session")
def experiment1() -> Profile:
    return load_profile("experiment1")


@pytest.fixture(scope="session")
def experiment2() -> Profile:
    return load_profile("experiment2")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory, experiment1: Profile) -> tuple[Layout, list]:
    """Four random genomes and a duplicate of the first, rendered once for the module."""
    layout = Layout(tmp_path_factory.mktemp("run"))
    genomes = random_genomes(experiment1, 0, 4, seed=11)
    twin = genomes[0].derive("g0000-04", genomes[0].codes, genomes[0].origin)
    jobs = plan_jobs(layout, genomes + [twin], TINY)
    summary = run_jobs(jobs, n_jobs=2, progress=False)
    return layout, [jobs, summary]


@pytest.fixture(scope="session")
def reported_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """The report tests' run (report_helpers' ``run``), made and reported once a session."""
    from tests.helpers.report import make_report_run
    from terravolve.report.build import write_report

    layout = make_report_run(tmp_path_factory.mktemp("report") / "run", population=16,
                             generations=3)
    write_report(layout)
    return layout
