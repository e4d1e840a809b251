"""The steering levers' pure operators: children of one genome, a chosen pair, a sweep, and locks in breeding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import GenomeError
from terravolve.ga.breed import BreedSettings, breed_genomes, recorded_locks, replay_origin
from terravolve.ga.steering import STEP_SCALE, children_of, cross_pair, sweep, sweep_codes
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile


@pytest.fixture(scope="module")
def parents() -> list[Genome]:
    return random_genomes(load_profile("landscape", Path(".")), 3, 6, seed=4)


def test_children_move_values_by_the_strength_and_replay(parents: list[Genome]) -> None:
    parent = parents[0]
    low = children_of(parent, 4, 40, np.random.default_rng(1), strength=0.05, seed=1)
    high = children_of(parent, 4, 40, np.random.default_rng(1), strength=0.5, seed=1)
    def spread(children: list[Genome]) -> float:
        return float(np.mean([np.abs(c.code_array().astype(int) - parent.code_array().astype(int)).mean()
                              for c in children]))
    assert spread(low) < 0.05 * STEP_SCALE < spread(high)
    assert [c.id for c in low[:3]] == ["g0004-00", "g0004-01", "g0004-02"]
    for child in low:
        assert child.origin.parents == (parent.id,) and child.codes != parent.codes
        assert child.origin.operations[-1].param("kind") == "step"
        assert tuple(replay_origin(child, {parent.id: parent}).tolist()) == child.codes


def test_locked_genes_never_change(parents: list[Genome]) -> None:
    locked = ("sun_heading", "water_level")
    kids = children_of(parents[0], 4, 30, np.random.default_rng(2), strength=1.0, locked=locked)
    pairs = cross_pair(parents[0], parents[1], 4, 30, np.random.default_rng(3), mix=0.5, mutation_rate=0.2,
                       locked=locked)
    settings = BreedSettings(seed=5, elite=0, mutation_rate=0.3, locked=locked)
    bred = breed_genomes(parents, 4, settings)
    for child in kids + pairs + bred:
        own = next(p for p in parents if p.id == child.origin.parents[0])
        for gene in locked:
            assert child.code(gene) == own.code(gene)
        assert recorded_locks(child.origin) == ("sun_heading", "water_level")
        assert tuple(replay_origin(child, {p.id: p for p in parents}).tolist()) == child.codes


def test_breeding_without_locks_is_unchanged(parents: list[Genome]) -> None:
    a = breed_genomes(parents, 4, BreedSettings(seed=9, elite=1))
    b = breed_genomes(parents, 4, BreedSettings(seed=9, elite=1, locked=()))
    assert [g.codes for g in a] == [g.codes for g in b]
    assert all(not recorded_locks(g.origin) for g in a)


def test_every_gene_locked_is_refused(parents: list[Genome]) -> None:
    everything = parents[0].gene_names
    with pytest.raises(GenomeError, match="every gene that evolves is locked"):
        children_of(parents[0], 4, 2, np.random.default_rng(0), locked=everything)
    with pytest.raises(GenomeError, match="every gene that evolves is locked"):
        cross_pair(parents[0], parents[1], 4, 2, np.random.default_rng(0), locked=everything)


def test_mix_takes_genes_from_b_in_proportion(parents: list[Genome]) -> None:
    a, b = parents[0], parents[1]
    all_a = cross_pair(a, b, 4, 5, np.random.default_rng(0), mix=0.0, mutation_rate=0.0)
    all_b = cross_pair(a, b, 4, 5, np.random.default_rng(0), mix=1.0, mutation_rate=0.0)
    assert all(c.codes == a.codes for c in all_a) and all(c.codes == b.codes for c in all_b)
    some = cross_pair(a, b, 4, 200, np.random.default_rng(0), mix=0.25, mutation_rate=0.0)
    differ = a.code_array() != b.code_array()
    share = np.mean([(c.code_array() == b.code_array())[differ].mean() for c in some])
    assert 0.18 < share < 0.32
    assert all(c.origin.parents == (a.id, b.id) for c in some)


def test_sweep_spaces_one_gene_evenly(parents: list[Genome]) -> None:
    row = sweep(parents[2], "water_level", 4, 5)
    assert sweep_codes(5) == [0, 64, 128, 191, 255]
    assert [g.code("water_level") for g in row] == [0, 64, 128, 191, 255]
    for genome in row:
        others = [n for n in genome.gene_names if n != "water_level"]
        assert all(genome.code(n) == parents[2].code(n) for n in others)
        assert tuple(replay_origin(genome, {parents[2].id: parents[2]}).tolist()) == genome.codes
    with pytest.raises(GenomeError, match="no gene"):
        sweep(parents[2], "sea_level", 4)
    with pytest.raises(GenomeError, match="locked"):
        sweep(parents[2], "water_level", 4, locked=("water_level",))
