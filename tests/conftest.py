"""Shared fixtures: genomes and run folders for the scene and render tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.genes import GENE_NAMES
from pipeline.genome import Genome
from pipeline.profile import Profile, load_profile

TINY = (48, 36)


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


@pytest.fixture()
def run_root(tmp_path: Path) -> Path:
    return tmp_path / "run"
