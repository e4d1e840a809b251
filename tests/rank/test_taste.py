"""The taste model: pairs from a person's rankings, a Bradley-Terry fit, --measure taste, agreement."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.rank.ranking import write_person_ranking
from terravolve.rank.taste import (
    MIN_RANKED_GENERATIONS,
    TasteError,
    agreement,
    generation_features,
    kendall_tau,
    preference_pairs,
    taste_learner,
    taste_model,
    training_data,
)
from terravolve.run.settings import init_run
from terravolve.score.scores import read_scores, score_generation
from tests.helpers.cli import invoke_catching as invoke
from tests.helpers.taste import LIKED, POPULATION, noise_generation, person_ranks


def test_preference_pairs_put_each_ranked_over_those_below_and_the_unranked() -> None:
    pairs = preference_pairs(["b", "d"], ["a", "b", "c", "d"])
    assert pairs == [("b", "d"), ("b", "a"), ("b", "c"), ("d", "a"), ("d", "c")]
    assert preference_pairs([], ["a", "b"]) == []


def test_the_model_learns_the_liked_gene(person_ranked_run: Layout) -> None:
    model = taste_model(person_ranked_run)
    weights = dict(zip(model.names, model.weights, strict=True))
    assert max(weights, key=lambda name: weights[name]) == f"gene:{LIKED}"
    assert model.generations == (0, 1, 2)
    # 3 generations x (4 ranked: 3 + 2 + 1 among them, and 4 x 6 over the unranked)
    assert model.pairs == 3 * (6 + 4 * (POPULATION - 4))
    saved = json.loads(person_ranked_run.taste_file.read_text())
    assert saved["version"] == 1 and saved["digest"] == model.digest


def test_taste_ranks_an_unranked_generation_as_the_person_would(person_ranked_run: Layout) -> None:
    table = score_generation(person_ranked_run, 3, "taste", jobs=1, learner=taste_learner(person_ranked_run, 3))
    features = generation_features(person_ranked_run, 3)
    liked = dict(zip(features.ids, features.matrix[:, features.names.index(f"gene:{LIKED}")], strict=True))
    best = table.ranked_ids()
    assert liked[best[0]] == max(liked.values())
    scored = read_scores(person_ranked_run, 3)
    assert scored is not None
    assert scored.measure == "taste"
    assert "taste" in scored.raw


def test_the_model_is_refitted_when_a_ranking_changes(person_ranked_run: Layout) -> None:
    first = taste_model(person_ranked_run)
    assert taste_model(person_ranked_run).digest == first.digest  # nothing changed: the saved one
    ids = person_ranked_run.genome_ids(3)
    write_person_ranking(person_ranked_run, 3, ids[:2])
    again = taste_model(person_ranked_run)
    assert again.digest != first.digest and again.generations == (0, 1, 2, 3)


def test_too_few_ranked_generations_are_refused_with_exit_3(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", POPULATION, 1)
    for path in layout.genome_files(0):
        path.unlink()
    noise_generation(layout, 0)
    person_ranks(layout, 0)
    with pytest.raises(TasteError, match=f"needs {MIN_RANKED_GENERATIONS} generations you ranked"):
        taste_model(layout)
    result = invoke("score", "--root", str(layout.root), "--measure", "taste")
    assert result.exit_code == 3, result.output
    assert "needs 2 generations you ranked, and this run has 1" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_agreement_gives_a_tau_per_measure_and_a_left_out_taste(person_ranked_run: Layout) -> None:
    results = agreement(person_ranked_run)
    assert [r.generation for r in results] == [0, 1, 2]
    for result in results:
        assert set(result.measures) >= {"gcf", "kolmogorov", "colourfulness"}
        assert all(v is None or -1 <= v <= 1 for v in result.measures.values())
        # learned from the other two ranked generations, it predicts this one's order well
        assert result.taste is not None and result.taste > 0.4
    assert len(training_data(person_ranked_run).generations) == 3


def test_history_shows_the_agreement(person_ranked_run: Layout) -> None:
    result = invoke("history", "--root", str(person_ranked_run.root), "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [g["agreement"]["generation"] if g["agreement"] else None for g in data] == [0, 1, 2, None]
    text = invoke("history", "--root", str(person_ranked_run.root)).output
    assert "Kendall's tau" in text and "taste +" in text


def test_the_features_are_the_genomes_genes_with_a_profile_s_extra_genes(tmp_path: Path) -> None:
    layout, profile, _ = init_run(tmp_path / "run", "explorer", 4, 7)
    features = generation_features(layout, 0)
    genes = [n.removeprefix("gene:") for n in features.names if n.startswith("gene:")]
    assert genes == list(profile.gene_names) and "camera_height" in genes
    column = features.names.index("gene:terrain_seed")
    seeds = [random_genomes(profile, 0, 4, seed=7)[i].code("terrain_seed") / 255.0 for i in range(4)]
    assert features.matrix[:, column].tolist() == pytest.approx(seeds)


def test_the_numpy_fit_finds_scikit_learns_weights() -> None:
    """The taste model needs no scikit-learn: its Newton fit lands on the same regularised optimum."""
    from sklearn.linear_model import LogisticRegression

    from terravolve.rank.taste import REGULARISATION, fit_weights

    rng = np.random.default_rng(5)
    for pairs, features in ((3, 4), (40, 26), (150, 30)):
        truth = rng.normal(0, 2, features)
        differences = rng.uniform(-1, 1, (pairs, features))
        flip = differences @ truth + rng.logistic(0, 1, pairs) < 0
        differences[flip] *= -1  # each row: the preferred picture's features minus the other's
        ours = fit_weights(differences)
        x = np.vstack([differences, -differences])
        y = np.concatenate([np.ones(pairs), np.zeros(pairs)])
        theirs = LogisticRegression(fit_intercept=False, C=REGULARISATION, max_iter=10000, tol=1e-12).fit(x, y)
        assert np.allclose(ours, theirs.coef_[0], atol=1e-5), (pairs, ours, theirs.coef_[0])
        assert float(np.corrcoef(ours, truth)[0, 1]) > (0.5 if pairs > 100 else -1)


@settings(max_examples=200)
@given(st.lists(st.tuples(st.integers(0, 5), st.sampled_from([0.0, 0.5, 1.0, 2.5]) | st.floats(-10, 10)),
                min_size=2, max_size=20), st.integers(0, 20))
def test_kendall_tau_is_scipy_s_tau_b(pairs: list[tuple[int, float]], ranked: int) -> None:
    """The person's order against a measure's values, ties on either side: scipy's τ-b."""
    stats = pytest.importorskip("scipy.stats")
    ids = [f"g0000-{i:02d}" for i in range(len(pairs))]
    # the person ranked ``ranked`` of the pictures, in an order the pairs' first numbers shuffle
    order = [gid for _, gid in sorted(zip((p for p, _ in pairs), ids, strict=True))][:ranked]
    values = [v for _, v in pairs]
    place = {gid: i for i, gid in enumerate(order)}
    expected = stats.kendalltau([place.get(gid, len(order)) for gid in ids], [-v for v in values]).statistic
    tau = kendall_tau(order, ids, values)
    if math.isnan(expected):
        assert tau is None
    else:
        assert tau == pytest.approx(expected, abs=1e-12)
