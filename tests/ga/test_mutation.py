"""Bit-flip mutation: its rate, its record, and the genes it must leave alone."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from terravolve.ga.mutation import apply_flips, default_rate, format_flips, mutate, mutate_genome, parse_flips
from terravolve.model.genes import GENE_NAMES
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile

N = len(GENE_NAMES)
codes_strategy = hnp.arrays(np.uint8, N, elements=st.integers(0, 255))


def test_default_rate_is_one_flip_per_child() -> None:
    assert default_rate(20) == 1 / 160 == 0.00625
    assert default_rate(11) == 1 / 88
    assert default_rate(0) == 0.0


def test_observed_rate_matches_the_setting() -> None:
    rng = np.random.default_rng(31)
    rate, children = 0.02, 5000
    flipped = sum(len(mutate(np.zeros(N, dtype=np.uint8), rng, rate)[1]) for _ in range(children))
    bits = children * N * 8
    sigma = (rate * (1 - rate) / bits) ** 0.5
    assert abs(flipped / bits - rate) < 4 * sigma


def test_default_gives_one_flip_per_child_on_average_over_evolved_genes() -> None:
    static = np.zeros(N, dtype=bool)
    static[11:] = True
    rng = np.random.default_rng(32)
    counts = [len(mutate(np.zeros(N, dtype=np.uint8), rng, None, static)[1]) for _ in range(8000)]
    assert np.mean(counts) == pytest.approx(1.0, abs=0.05)
    assert np.mean(np.array(counts) == 0) == pytest.approx((1 - 1 / 88) ** 88, abs=0.02)


def test_the_record_is_exactly_the_changed_bits() -> None:
    rng = np.random.default_rng(33)
    for _ in range(300):
        codes = rng.integers(0, 256, N, dtype=np.uint8)
        mutated, flips = mutate(codes, rng, 0.05)
        changed = np.unpackbits((codes ^ mutated)[:, None], axis=1, bitorder="little")
        assert sorted(zip(*np.nonzero(changed), strict=True)) == flips
        assert (apply_flips(codes, flips) == mutated).all()


def test_rate_one_flips_every_evolved_bit_and_no_static_one() -> None:
    static = np.zeros(N, dtype=bool)
    static[[0, 5]] = True
    codes = np.zeros(N, dtype=np.uint8)
    mutated, flips = mutate(codes, np.random.default_rng(0), 1.0, static)
    assert (mutated[static] == 0).all() and (mutated[~static] == 255).all()
    assert len(flips) == 8 * (N - 2)


@pytest.mark.parametrize("bad", [dict(rate=-0.1), dict(rate=1.01), dict(codes=np.full(N, 1.5))])
def test_refuses_bad_rates_and_codes(bad: dict[str, Any]) -> None:
    codes = bad.pop("codes", np.zeros(N, dtype=np.uint8))
    with pytest.raises(ValueError):
        mutate(codes, np.random.default_rng(0), **bad)


@settings(max_examples=80, deadline=None)
@given(codes_strategy, st.integers(0, 2**32 - 1))
def test_rate_zero_is_the_identity(codes: npt.NDArray[np.uint8], seed: int) -> None:
    mutated, flips = mutate(codes, np.random.default_rng(seed), 0.0)
    assert (mutated == codes).all() and flips == []


@settings(max_examples=80, deadline=None)
@given(codes_strategy, hnp.arrays(np.bool_, N), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_never_modifies_input_or_static_genes(codes: npt.NDArray[np.uint8], static: npt.NDArray[np.bool_],
                                              rate: float, seed: int) -> None:
    codes[static] = 0
    before = codes.copy()
    mutated, flips = mutate(codes, np.random.default_rng(seed), rate, static)
    assert (codes == before).all()
    assert mutated.dtype == np.uint8 and (mutated[static] == 0).all()
    assert all(not static[gene] and 0 <= bit < 8 for gene, bit in flips)


def test_flip_text_round_trip_and_errors() -> None:
    flips = [(1, 2), (10, 7)]
    assert format_flips(flips) == "sun_heading:2,water_level:7"
    assert parse_flips("sun_heading:2,water_level:7") == flips
    assert parse_flips("") == []
    for bad in ("sun_heading:8", "nonsense:1", "sun_heading"):
        with pytest.raises(ValueError):
            parse_flips(bad)


def test_mutate_genome_extends_the_origin() -> None:
    profile = load_profile("experiment2")
    genome = random_genomes(profile, 2, 1, seed=5)[0]
    same = mutate_genome(genome, np.random.default_rng(1), rate=1.0, seed=77)
    assert same.id == genome.id and same.origin.kind == "random" and same.origin.seed == 5
    operation = same.origin.operations[-1]
    assert operation.name == "mutation" and operation.param("seed") == "77"
    recorded = operation.param("bits")
    assert recorded is not None
    assert parse_flips(recorded) == [(g, b) for g in range(11) for b in range(8)]
    assert all(same.code(s.name) == 0 for s in profile.specs if s.static)
    renamed = mutate_genome(genome, np.random.default_rng(1), rate=0.0, gid="g0003-04", seed=8)
    assert renamed.origin.kind == "bred" and renamed.origin.parents == (genome.id,)
    assert renamed.origin.seed == 8 and renamed.codes == genome.codes and renamed.generation == 3
    assert renamed.origin.operations[0].param("bits") == "" and renamed.origin.operations[0].param("seed") is None


def test_the_extra_genes_mutate_and_are_recorded_by_name() -> None:
    profile = load_profile("explorer")
    genome = random_genomes(profile, 2, 1, seed=5)[0]
    every = mutate_genome(genome, np.random.default_rng(1), rate=1.0)
    bits = every.origin.operations[-1].param("bits")
    assert bits is not None
    assert "terrain_seed:0" in bits and bits.endswith("camera_height:7")
    assert parse_flips(bits, genome.gene_names) == [(g, b) for g in range(26) for b in range(8)]
    assert every.code("camera_height") == 255 - genome.code("camera_height")
    with pytest.raises(ValueError):
        parse_flips(bits)  # the paper's 20 genes have no camera_height
