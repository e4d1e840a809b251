"""Shared fixtures: run folders, genomes and the CLI runner."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.genes import GENE_NAMES
from terravolve.genome import Genome
from terravolve.paths import Layout
from terravolve.profile import Profile, load_profile
from terravolve.run import init_run

TINY = (48, 36)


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


def make_genome(profile: Profile, gid: str, code: int = 128, **codes: int) -> Genome:
    """A genome with every evolved gene at ``code`` except the ones named."""
    unknown = set(codes) - set(GENE_NAMES)
    assert not unknown, unknown
    values = tuple(0 if spec.static else codes.get(spec.name, code) for spec in profile.specs)
    generation = int(gid[1:5])
    return Genome(gid, generation, profile.name, profile.specs, values)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes, to prove nothing changed."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}
