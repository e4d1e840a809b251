"""Crossover of 8-bit codes: every child bit from one parent or the other, per the cuts."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from terravolve.cli.ga import CROSSOVER_KINDS
from terravolve.core.errors import GenomeError
from terravolve.ga.crossover import CROSSOVERS, RECORD_READERS, cross_genomes, crossover, recorded_swap
from terravolve.model.genes import GENE_NAMES
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile

N = len(GENE_NAMES)
codes_strategy = hnp.arrays(np.uint8, N, elements=st.integers(0, 255))
static_strategy = hnp.arrays(np.bool_, N)


def _bits(codes: np.ndarray) -> np.ndarray:
    """(genes, 8) bits, most significant first."""
    return np.unpackbits(np.asarray(codes, dtype=np.uint8)[:, None], axis=1)


def test_registry_is_the_cli_choices() -> None:
    assert tuple(CROSSOVERS) == CROSSOVER_KINDS
    assert set(RECORD_READERS) == set(CROSSOVERS) | {"mix"}  # mix: a chosen pair's (ga.steering), not breed's


def test_per_gene_swaps_the_bits_after_each_cut() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, b = rng.integers(0, 256, N, dtype=np.uint8), rng.integers(0, 256, N, dtype=np.uint8)
        c1, c2, info = crossover(a, b, rng, "per-gene")
        cuts = [int(c) for c in dict(info.params)["cuts"].split(",")]
        assert len(cuts) == N and all(1 <= c <= 7 for c in cuts)
        for gene, cut in enumerate(cuts):
            low, high = (1 << cut) - 1, 0xFF ^ ((1 << cut) - 1)
            x1, x2, xa, xb = int(c1[gene]), int(c2[gene]), int(a[gene]), int(b[gene])
            assert x1 & low == xb & low and x1 & high == xa & high
            assert x2 & low == xa & low and x2 & high == xb & high


def test_per_gene_cuts_cover_one_to_seven() -> None:
    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(50):
        _, _, info = crossover(np.zeros(N, dtype=int), np.full(N, 255), rng, "per-gene")
        seen |= {int(c) for c in dict(info.params)["cuts"].split(",")}
    assert seen == set(range(1, 8))


def test_single_point_swaps_the_tail_of_the_chromosome() -> None:
    rng = np.random.default_rng(6)
    for _ in range(200):
        a, b = rng.integers(0, 256, N, dtype=np.uint8), rng.integers(0, 256, N, dtype=np.uint8)
        c1, c2, info = crossover(a, b, rng, "single-point")
        cut = int(dict(info.params)["cut"])
        assert 1 <= cut < 8 * N
        assert (_bits(c1).ravel()[:cut] == _bits(a).ravel()[:cut]).all()
        assert (_bits(c1).ravel()[cut:] == _bits(b).ravel()[cut:]).all()
        assert (_bits(c2).ravel()[:cut] == _bits(b).ravel()[:cut]).all()
        assert (_bits(c2).ravel()[cut:] == _bits(a).ravel()[cut:]).all()


def test_single_point_cuts_over_the_evolved_genes_only() -> None:
    static = np.zeros(N, dtype=bool)
    static[11:] = True  # experiment2's static colours
    rng = np.random.default_rng(2)
    a, b = np.zeros(N, dtype=np.uint8), np.zeros(N, dtype=np.uint8)
    a[:11], b[:11] = 0, 255
    for _ in range(100):
        c1, _, info = crossover(a, b, rng, "single-point", static)
        cut = int(dict(info.params)["cut"])
        assert 1 <= cut < 88
        assert (c1[11:] == 0).all()
        assert int(np.unpackbits(c1[:11]).sum()) == 88 - cut


def test_uniform_takes_each_bit_per_its_mask() -> None:
    rng = np.random.default_rng(8)
    a, b = np.zeros(N, dtype=np.uint8), np.full(N, 255, dtype=np.uint8)
    swapped = 0
    for _ in range(500):
        c1, c2, info = crossover(a, b, rng, "uniform")
        mask = np.array([int(m, 16) for m in dict(info.params)["mask"].split(",")], dtype=np.uint8)
        assert (c1 == mask).all() and (c2 == 255 - mask).all()
        swapped += int(np.unpackbits(mask).sum())
    assert swapped / (500 * 8 * N) == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("kind", CROSSOVERS)
def test_origin_record_gives_back_the_swap(kind: str) -> None:
    rng = np.random.default_rng(11)
    static = np.zeros(N, dtype=bool)
    static[[2, 9, 19]] = True
    for _ in range(30):
        _, _, info = crossover(rng.integers(0, 256, N), rng.integers(0, 256, N), rng, kind, static)
        assert (recorded_swap(info.operation(), ~static) == info.swap).all()
        assert (info.swap[static] == 0).all()


def test_crossover_rate_is_the_share_of_crossed_pairs() -> None:
    rng = np.random.default_rng(12)
    a, b = np.zeros(N, dtype=np.uint8), np.full(N, 255, dtype=np.uint8)
    applied = 0
    for _ in range(4000):
        c1, c2, info = crossover(a, b, rng, "per-gene", rate=0.7)
        if info.applied:
            applied += 1
        else:
            assert (c1 == a).all() and (c2 == b).all() and info.operation().param("applied") == "false"
            assert (recorded_swap(info.operation(), np.ones(N, dtype=bool)) == 0).all()
    assert applied / 4000 == pytest.approx(0.7, abs=0.025)


def test_rate_zero_copies() -> None:
    rng = np.random.default_rng(0)
    a, b = np.arange(N), np.arange(N)[::-1]
    c1, c2, info = crossover(a, b, rng, "uniform", rate=0.0)
    assert (c1 == a).all() and (c2 == b).all() and not info.applied


@pytest.mark.parametrize("bad", [dict(kind="two-point"), dict(rate=1.5)])
def test_refuses_unknown_kind_and_rate(bad: dict[str, Any]) -> None:
    with pytest.raises(ValueError):
        crossover(np.zeros(N, dtype=int), np.zeros(N, dtype=int), np.random.default_rng(0), **bad)


@settings(max_examples=80, deadline=None)
@given(codes_strategy, codes_strategy, static_strategy, st.sampled_from(list(CROSSOVERS)),
       st.integers(0, 2**32 - 1))
def test_every_bit_comes_from_a_parent_and_static_genes_stay(a: npt.NDArray[np.uint8], b: npt.NDArray[np.uint8],
                                                             static: npt.NDArray[np.bool_], kind: str,
                                                             seed: int) -> None:
    a[static], b[static] = 0, 0
    a_before, b_before = a.copy(), b.copy()
    c1, c2, info = crossover(a, b, np.random.default_rng(seed), kind, static)
    assert (a == a_before).all() and (b == b_before).all()  # inputs untouched
    assert c1.dtype == np.uint8 and c2.dtype == np.uint8    # within 0..255
    # child 1 takes A's bits outside the swap mask and B's inside; child 2 the opposite
    assert ((c1 & ~info.swap) == (a & ~info.swap)).all() and ((c1 & info.swap) == (b & info.swap)).all()
    assert ((c2 & ~info.swap) == (b & ~info.swap)).all() and ((c2 & info.swap) == (a & info.swap)).all()
    assert (c1[static] == 0).all() and (c2[static] == 0).all()


def test_cross_genomes_origin_and_bounds() -> None:
    profile = load_profile("experiment2")
    a, b = random_genomes(profile, 3, 2, seed=4)
    c1, c2 = cross_genomes(a, b, ("g0004-00", "g0004-01"), np.random.default_rng(9), 9)
    assert c1.origin.parents == (a.id, b.id) and c2.origin.parents == (b.id, a.id)
    assert c1.origin.seed == 9 and c1.origin.kind == "bred" and c1.generation == 4
    assert c1.origin.operations[0].param("kind") == "per-gene"
    assert c1.specs == a.specs and a.codes == random_genomes(profile, 3, 2, seed=4)[0].codes
    assert all(c1.code(s.name) == 0 for s in profile.specs if s.static)
    other = load_profile("experiment1")
    stranger = random_genomes(other, 3, 1, seed=4)[0]
    with pytest.raises(GenomeError, match="cloud_density has bounds 0..0.05 in g0003-05 but 0..0.01"):
        cross_genomes(a, stranger.derive("g0003-05", stranger.codes, stranger.origin),
                      ("g0004-00", "g0004-01"), np.random.default_rng(0), 0)


def test_genomes_with_other_genes_are_not_crossed() -> None:
    a = random_genomes(load_profile("explorer"), 3, 1, seed=4)[0]
    b = random_genomes(load_profile("experiment1"), 3, 2, seed=4)[1]
    with pytest.raises(GenomeError, match="only g0003-00 has the gene\\(s\\) terrain_seed, terrain_octaves"):
        cross_genomes(a, b, ("g0004-00", "g0004-01"), np.random.default_rng(0), 0)
