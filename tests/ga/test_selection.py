"""The rank-based roulette wheel: its slices, and draws that follow them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.ga.selection import DEFAULT_PRESSURE, select_indices, select_pairs, selection_probabilities

#: Upper 0.1% point of the chi-square distribution with 15 degrees of freedom.
CHI2_15_999 = 37.697


def _chi_square(counts: np.ndarray, expected_p: np.ndarray) -> float:
    expected = expected_p * counts.sum()
    return float(((counts - expected) ** 2 / expected).sum())


def test_formula_for_sixteen() -> None:
    p = selection_probabilities(16, 1.8)
    i = np.arange(1, 17)
    assert np.allclose(p, (2 - 1.8) / 16 + 2 * 0.8 * (16 - i) / (16 * 15))
    assert p[0] == pytest.approx(1.8 / 16) and p[-1] == pytest.approx(0.2 / 16)
    assert p[0] > p[1] > p[2] > p[3]  # Fig. 6: rank 1, then 2, then 3, the rest smallest
    assert p[:3].sum() == pytest.approx(0.3175)


def test_pressure_one_is_fair_and_two_shuts_out_the_last() -> None:
    assert np.allclose(selection_probabilities(5, 1.0), 0.2)
    two = selection_probabilities(5, 2.0)
    assert two[-1] == 0 and two[0] == pytest.approx(2 / 5)


def test_default_pressure_leaves_every_genome_a_chance() -> None:
    assert DEFAULT_PRESSURE == 1.8
    assert selection_probabilities(16).min() > 0


def test_one_genome() -> None:
    assert selection_probabilities(1).tolist() == [1.0]
    assert select_pairs(["g0000-00"], 2, np.random.default_rng(0)) == [("g0000-00", "g0000-00")] * 2


@pytest.mark.parametrize("n, pressure", [(0, 1.5), (4, 0.9), (4, 2.1)])
def test_refuses_bad_arguments(n: int, pressure: float) -> None:
    with pytest.raises(ValueError):
        selection_probabilities(n, pressure)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 200), st.floats(1.0, 2.0))
def test_slices_are_a_falling_distribution(n: int, pressure: float) -> None:
    p = selection_probabilities(n, pressure)
    assert p.shape == (n,)
    assert p.sum() == pytest.approx(1.0)
    assert (p >= 0).all() and (np.diff(p) <= 1e-15).all()


def test_first_parents_follow_the_wheel() -> None:
    n, draws = 16, 40_000
    chosen = select_indices(n, draws, np.random.default_rng(20240607), pressure=DEFAULT_PRESSURE)
    counts = np.bincount(chosen[:, 0], minlength=n)
    p = selection_probabilities(n)
    assert _chi_square(counts, p) < CHI2_15_999
    # and the wheel is not fair: a fair one fails the same test
    assert _chi_square(counts, np.full(n, 1 / n)) > 10 * CHI2_15_999


def test_second_parents_follow_the_wheel_without_the_first() -> None:
    n, draws = 16, 40_000
    p = selection_probabilities(n)
    chosen = select_indices(n, draws, np.random.default_rng(7), pressure=DEFAULT_PRESSURE)
    assert (chosen[:, 0] != chosen[:, 1]).all()
    # P(second = j) = sum over i != j of p_i p_j / (1 - p_i)
    expected = np.array([sum(p[i] * p[j] / (1 - p[i]) for i in range(n) if i != j) for j in range(n)])
    assert expected.sum() == pytest.approx(1.0)
    assert _chi_square(np.bincount(chosen[:, 1], minlength=n), expected) < CHI2_15_999


def test_two_genomes_at_full_pressure_still_pair_up() -> None:
    pairs = select_pairs(["a", "b"], 50, np.random.default_rng(1), pressure=2.0)
    assert set(pairs) == {("a", "b")}


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 30), st.floats(1.0, 2.0), st.integers(0, 2**32 - 1))
def test_parents_of_a_pair_differ(n: int, pressure: float, seed: int) -> None:
    chosen = select_indices(n, 50, np.random.default_rng(seed), pressure=pressure)
    assert (chosen[:, 0] != chosen[:, 1]).all()
    assert chosen.min() >= 0 and chosen.max() < n


def test_same_seed_same_pairs_and_one_draw() -> None:
    ids = [f"g0002-{i:02d}" for i in range(10)]
    first = select_pairs(ids, 5, np.random.default_rng(99))
    assert first == select_pairs(ids, 5, np.random.default_rng(99))
    assert first != select_pairs(ids, 5, np.random.default_rng(100))
    rng = np.random.default_rng(99)
    select_pairs(ids, 5, rng)
    reference = np.random.default_rng(99)
    reference.random((5, 2))
    assert rng.random() == reference.random()


def test_top_three_are_drawn_far_more_than_chance() -> None:
    ids = [f"g0001-{i:02d}" for i in range(16)]
    pairs = select_pairs(ids, 8000, np.random.default_rng(3))
    share = np.mean([gid in ids[:3] for pair in pairs for gid in pair])
    assert share > 1.5 * 3 / 16
