"""The diversity measure and the guard: a collapsed generation gets immigrants, recorded in their
origins; off means untouched; the same seed, the same immigrants."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from terravolve.ga.breed import BreedSettings, breed_genomes
from terravolve.ga.diversity import (
    DEFAULT_THRESHOLD,
    IMMIGRANT,
    distance_matrix,
    gene_distance,
    gene_diversity,
    guard_diversity,
    is_immigrant,
)
from terravolve.model.genome import Genome, Origin, random_genomes
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.model.profile import load_profile


def _collapsed(count: int = 16, seed: int = 3, spread: int = 2) -> list[Genome]:
    """A generation of near-copies: one random genome, each copy's codes moved by at most ``spread``."""
    base = random_genomes(load_profile("landscape"), 4, 1, seed)[0]
    rng = np.random.default_rng(seed)
    evolved = base.evolved_mask()
    out = []
    for index in range(count):
        codes = np.clip(np.array(base.codes) + rng.integers(-spread, spread + 1, len(base.codes)), 0, 255)
        codes[~evolved] = 0
        out.append(base.derive(f"g0004-{index:02d}", codes, Origin("bred", 1, (f"g0003-{index:02d}",))))
    return out


def test_distance_is_the_mean_normalised_code_difference() -> None:
    a, b = random_genomes(load_profile("experiment1"), 0, 2, 5)
    expected = np.mean(np.abs(np.array(a.codes, float) - np.array(b.codes, float))[a.evolved_mask()]) / 255
    assert gene_distance(a, b) == pytest.approx(expected)
    assert gene_distance(a, a) == 0.0
    opposite = a.derive("g0000-09", [255 if e else 0 for e in a.evolved_mask()], a.origin)
    zero = a.derive("g0000-08", [0] * len(a.codes), a.origin)
    assert gene_distance(opposite, zero) == pytest.approx(1.0)
    assert np.allclose(distance_matrix([a, b]), distance_matrix([a, b]).T)


def test_a_random_generation_is_about_a_third_apart_and_a_collapsed_one_is_not() -> None:
    diversity = gene_diversity(random_genomes(load_profile("landscape"), 0, 16, 11))
    assert diversity is not None and 0.28 < diversity < 0.38
    collapsed = gene_diversity(_collapsed())
    assert collapsed is not None and collapsed < 0.01 < DEFAULT_THRESHOLD
    assert gene_diversity(_collapsed(count=1)) is None


def test_a_collapsed_generation_gets_immigrants_recorded_in_their_origin() -> None:
    generation = _collapsed()
    result = guard_diversity(generation, np.random.default_rng(7), 7, protected=1)
    assert result.before is not None and result.before < DEFAULT_THRESHOLD
    assert 1 <= len(result.replaced) <= 4  # at most a quarter of 16
    assert result.after is not None and result.after > result.before
    assert [g.id for g in result.genomes] == [g.id for g in generation]
    assert result.genomes[0] == generation[0]  # the elite stays
    for genome in result.genomes:
        if genome.id in result.replaced:
            assert is_immigrant(genome) and genome.origin.kind == "random" and genome.origin.seed == 7
            operation = genome.origin.operations[0]
            assert operation.name == IMMIGRANT
            assert operation.param("twin") in {g.id for g in generation} - {genome.id}
            assert float(operation.param("diversity") or "nan") == pytest.approx(result.before, abs=1e-4)
            assert genome.codes != generation[[g.id for g in generation].index(genome.id)].codes
        else:
            assert genome == generation[[g.id for g in generation].index(genome.id)]


def test_immigrants_survive_a_genome_file(tmp_path: Path) -> None:
    result = guard_diversity(_collapsed(), np.random.default_rng(2), 2)
    immigrant = next(g for g in result.genomes if g.id in result.replaced)
    assert read_genome(write_genome(immigrant, tmp_path)) == immigrant


def test_a_diverse_generation_is_untouched_and_the_guard_is_deterministic() -> None:
    diverse = random_genomes(load_profile("landscape"), 0, 16, 11)
    untouched = guard_diversity(diverse, np.random.default_rng(1), 1)
    assert untouched.genomes == tuple(diverse) and untouched.replaced == ()
    runs = [guard_diversity(_collapsed(), np.random.default_rng(5), 5) for _ in range(2)]
    assert runs[0] == runs[1]
    assert guard_diversity(_collapsed(), np.random.default_rng(6), 6).genomes != runs[0].genomes


def test_breeding_with_the_guard_off_is_untouched_and_on_replaces_duplicates() -> None:
    # sixteen copies of one genome: bred children differ only by mutations
    one = _collapsed(spread=0)
    settings = BreedSettings(seed=99, elite=1)
    off = breed_genomes(one, 5, settings)
    on = breed_genomes(one, 5, replace(settings, diversity_threshold=DEFAULT_THRESHOLD))
    assert not any(is_immigrant(g) for g in off)
    immigrants = [g for g in on if is_immigrant(g)]
    assert 1 <= len(immigrants) <= 4
    assert [g for g in on if not is_immigrant(g)] == [g for g in off if g.id not in {i.id for i in immigrants}]
    assert breed_genomes(one, 5, replace(settings, diversity_threshold=DEFAULT_THRESHOLD)) == on


def test_the_guard_refuses_a_threshold_outside_0_1() -> None:
    with pytest.raises(ValueError, match="threshold"):
        guard_diversity(_collapsed(), np.random.default_rng(1), 1, threshold=1.5)


def test_immigrants_keep_the_locked_genes_and_the_distance_leaves_them_out() -> None:
    generation = _collapsed(spread=0)
    names = generation[0].gene_names
    locked = tuple(names[:3])
    settings = BreedSettings(seed=99, elite=1, locked=locked, diversity_threshold=DEFAULT_THRESHOLD)
    bred = breed_genomes(generation, 5, settings)
    immigrants = [g for g in bred if is_immigrant(g)]
    assert immigrants
    for genome in bred:  # every genome, immigrants too, holds the locked codes
        assert genome.codes[:3] == generation[0].codes[:3]
    assert all(op.name != IMMIGRANT for op in immigrants[0].origin.operations[:-1])
    assert immigrants[0].origin.operations[-1].name == IMMIGRANT
    # genes held equal on purpose do not count as a collapse
    first, second = random_genomes(load_profile("landscape"), 0, 2, 4)
    same_sun = second.derive(second.id, list(first.codes[:3]) + list(second.codes[3:]), second.origin)
    assert distance_matrix([first, same_sun], locked)[0, 1] > distance_matrix([first, same_sun])[0, 1]
