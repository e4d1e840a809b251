"""The taste model: what a person prefers, learned from the generations they ranked.

Every generation a person ranked gives pairwise preferences: each picture they
ranked over every picture ranked below it and over every picture they left
unranked. A picture's features are its evolved genes' codes (0..1) and every
per-image measure normalised over its generation (0..1); the model is a
Bradley-Terry model on those features, fitted as a logistic regression on the
feature differences of the pairs (no intercept, L2 penalty), solved exactly by
Newton's method on numpy alone: deterministic, and the same weights as scikit-learn's
``LogisticRegression(fit_intercept=False, C=REGULARISATION)`` (a test compares). A picture's taste value is its utility, ``weights · features``:
higher is what the person would prefer.

The model is saved in the run (``renders/taste.json``, versioned, with a digest
of what it was fitted on) and refitted whenever the rankings, genomes or scores
it learned from change. ``--measure taste`` ranks by it; with fewer than
:data:`MIN_RANKED_GENERATIONS` person-ranked generations it refuses.

:func:`agreement` says, per person-ranked generation, how far each measure
agrees with the person (Kendall's τ) and how well the taste model predicts the
person's order when that generation is left out of its training.
"""

from __future__ import annotations

import hashlib
import json
import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from terravolve.core import atomic
from terravolve.core.errors import InputError, LayoutError
from terravolve.core.paths import Layout
from terravolve.score.measures import MEASURES, TIED_SCORE

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from terravolve.score.scores import Learner, ScoreTable

    FloatMatrix = npt.NDArray[np.float64]

MODEL_VERSION = 1
#: Person-ranked generations the model needs before it ranks anything.
MIN_RANKED_GENERATIONS = 2
#: The logistic regression's inverse L2 penalty: small data, so a firm prior towards no preference.
REGULARISATION = 1.0



class TasteError(InputError):
    """The taste model cannot be fitted (too few ranked generations); exit 3."""


@dataclass(frozen=True)
class GenerationFeatures:
    """The features of one generation's pictures: one row per id (ids ascending)."""

    generation: int
    ids: tuple[str, ...]
    names: tuple[str, ...]
    matrix: FloatMatrix


def generation_features(layout: Layout, generation: int, table: ScoreTable | None = None) -> GenerationFeatures:
    """Gene codes (0..1) and normalised measures of every genome of a generation.

    The measures come from ``table`` (default: the generation's scores.tsv); a
    generation never scored gets :data:`TIED_SCORE` for every measure (the
    measures then say nothing about it).
    """
    import numpy as np

    from terravolve.model.genome_xml import read_genome
    from terravolve.score.scores import read_scores

    ids = tuple(sorted(layout.genome_ids(generation)))
    genomes = [read_genome(layout.genome_file(gid)) for gid in ids]
    genes = [spec.name for spec, evolved in zip(genomes[0].specs, genomes[0].evolved_mask(), strict=True) if evolved] \
        if genomes else []
    if table is None:
        table = read_scores(layout, generation)
    measures = list(MEASURES)
    rows = []
    for gid, genome in zip(ids, genomes, strict=True):
        codes = [genome.code(name) / 255.0 for name in genes]
        if table is not None and gid in table.ids:
            index = table.index(gid)
            values = [float(table.normalised[n][index]) if n in table.normalised else TIED_SCORE
                      for n in measures]
        else:
            values = [TIED_SCORE] * len(measures)
        rows.append(codes + values)
    names = tuple([f"gene:{n}" for n in genes] + [f"measure:{n}" for n in measures])
    matrix = np.asarray(rows, dtype=np.float64).reshape(len(ids), len(names))
    return GenerationFeatures(generation, ids, names, matrix)


def person_order(layout: Layout, generation: int) -> tuple[str, ...]:
    """The ids a person ranked in a generation, best first (empty when they ranked none)."""
    from terravolve.rank.ranking import generation_ranking

    return generation_ranking(layout, generation).person_ranked


def preference_pairs(ranked: Sequence[str], ids: Sequence[str]) -> list[tuple[str, str]]:
    """(preferred, other): each ranked id over those ranked below it and over every unranked id."""
    unranked = [gid for gid in ids if gid not in set(ranked)]
    pairs = []
    for place, winner in enumerate(ranked):
        pairs += [(winner, loser) for loser in [*ranked[place + 1:], *unranked]]
    return pairs


@dataclass(frozen=True)
class TrainingData:
    """What the model learns from: per person-ranked generation, its features and the person's order."""

    generations: tuple[GenerationFeatures, ...]
    orders: tuple[tuple[str, ...], ...]

    @property
    def names(self) -> tuple[str, ...]:
        return self.generations[0].names if self.generations else ()

    def differences(self, leave_out: int | None = None) -> FloatMatrix:
        """One row per preference pair: features of the preferred minus the other's."""
        import numpy as np

        rows = []
        for features, order in zip(self.generations, self.orders, strict=True):
            if features.generation == leave_out:
                continue
            index = {gid: i for i, gid in enumerate(features.ids)}
            for winner, loser in preference_pairs(order, features.ids):
                rows.append(features.matrix[index[winner]] - features.matrix[index[loser]])
        return np.asarray(rows, dtype=np.float64).reshape(len(rows), len(self.names))

    def digest(self) -> str:
        """What the model depends on: features, orders and the model's settings."""
        import numpy as np

        hasher = hashlib.sha256(f"{MODEL_VERSION} {REGULARISATION}".encode())
        for features, order in zip(self.generations, self.orders, strict=True):
            hasher.update(json.dumps([features.generation, features.ids, features.names, order]).encode())
            hasher.update(np.round(features.matrix, 9).tobytes())
        return hasher.hexdigest()


def training_data(layout: Layout) -> TrainingData:
    """Every generation of the run a person ranked (at least one picture), with its features."""
    generations, orders = [], []
    for generation in layout.generations():
        order = person_order(layout, generation)
        if order:
            generations.append(generation_features(layout, generation))
            orders.append(order)
    names = {features.names for features in generations}
    if len(names) > 1:
        raise LayoutError("the ranked generations' genomes have different genes: one taste model cannot "
                          "cover them", layout.renders_dir)
    return TrainingData(tuple(generations), tuple(orders))


def fit_weights(differences: FloatMatrix) -> npt.NDArray[np.float64]:
    """Bradley-Terry weights: a logistic regression of "the first is preferred" on the differences.

    Minimises ``|w|² / 2 + C Σ log(1 + exp(-d·w))`` over every pair's difference ``d`` (each pair
    seen both ways, as a logistic regression of labels 1 and 0 on ``d`` and ``-d`` without an
    intercept): strictly convex, so Newton's method with a halving step finds its one minimum.
    """
    import numpy as np

    if len(differences) == 0:
        return np.zeros(differences.shape[1])
    x = np.vstack([differences, -differences])
    y = np.concatenate([np.ones(len(differences)), np.zeros(len(differences))])
    c = REGULARISATION

    def loss(w: FloatMatrix) -> float:
        return float(w @ w / 2 + c * np.logaddexp(0.0, -(2 * y - 1) * (x @ w)).sum())

    w = np.zeros(x.shape[1])
    current = loss(w)
    for _ in range(100):
        p = np.exp(-np.logaddexp(0.0, -(x @ w)))  # the logistic function, without overflow
        gradient = w + c * x.T @ (p - y)
        hessian = np.eye(len(w)) + c * (x * (p * (1 - p))[:, None]).T @ x
        step = np.linalg.solve(hessian, gradient)
        scale = 1.0
        while scale > 1e-10 and loss(w - scale * step) > current:
            scale /= 2
        w = w - scale * step
        current = loss(w)
        if float(np.max(np.abs(scale * step))) < 1e-12 * max(1.0, float(np.max(np.abs(w)))):
            break
    weights: npt.NDArray[np.float64] = w
    return weights


@dataclass(frozen=True)
class TasteModel:
    """A fitted taste model: a weight per feature."""

    names: tuple[str, ...]
    weights: tuple[float, ...]
    generations: tuple[int, ...]
    pairs: int
    digest: str

    def utilities(self, features: GenerationFeatures) -> FloatMatrix:
        import numpy as np

        if features.names != self.names:
            raise LayoutError(f"generation {features.generation}'s genomes have other genes than the ones the "
                              "taste model learned", None)
        utilities: FloatMatrix = features.matrix @ np.asarray(self.weights)
        return utilities

    def to_dict(self) -> dict[str, object]:
        return {"version": MODEL_VERSION, "generations": list(self.generations), "pairs": self.pairs,
                "digest": self.digest, "weights": dict(zip(self.names, self.weights, strict=True))}


def _refuse(layout: Layout, found: int) -> TasteError:
    return TasteError(f"the taste model needs {MIN_RANKED_GENERATIONS} generations you ranked, and this run has "
                      f"{found}: rank {MIN_RANKED_GENERATIONS - found} more (rename or tag pictures, the studio, "
                      "or `terravolve rank`) before --measure taste", layout.renders_dir)


def _read_model(layout: Layout) -> TasteModel | None:
    try:
        data = json.loads(atomic.read_text(layout.taste_file))
        if data.get("version") != MODEL_VERSION:
            return None
        weights = data["weights"]
        if not all(math.isfinite(float(w)) for w in weights.values()):
            return None  # NaN or infinite weights would score NaN: fitted again
        return TasteModel(tuple(weights), tuple(float(w) for w in weights.values()),
                          tuple(int(g) for g in data["generations"]), int(data["pairs"]), str(data["digest"]))
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return None  # a missing or damaged model is fitted again


def taste_model(layout: Layout) -> TasteModel:
    """The run's taste model: the saved one if it learned from what the run holds now, else fitted and saved.

    Raises:
        TasteError: fewer than MIN_RANKED_GENERATIONS person-ranked generations.
    """
    data = training_data(layout)
    if len(data.generations) < MIN_RANKED_GENERATIONS:
        raise _refuse(layout, len(data.generations))
    digest = data.digest()
    saved = _read_model(layout)
    if saved is not None and saved.digest == digest:
        return saved
    differences = data.differences()
    model = TasteModel(data.names, tuple(float(w) for w in fit_weights(differences)),
                       tuple(f.generation for f in data.generations), len(differences), digest)
    atomic.write_text(layout.taste_file, json.dumps(model.to_dict(), indent=1) + "\n")
    return model


def taste_values(layout: Layout, generation: int, ids: Sequence[str], *, table: ScoreTable | None = None
                 ) -> list[float]:
    """The taste model's utility of each of ``ids`` (pictures of ``generation``, measured in ``table``)."""
    model = taste_model(layout)
    features = generation_features(layout, generation, table)
    utilities = dict(zip(features.ids, model.utilities(features), strict=True))
    return [float(utilities[gid]) for gid in ids]


def taste_learner(layout: Layout, generation: int) -> Learner:
    """What scoring calls for the taste values of ``generation``'s pictures (score_generation's learner)."""
    def learn(table: ScoreTable) -> list[float]:
        return taste_values(layout, generation, table.ids, table=table)
    return learn


# --- agreement ------------------------------------------------------------------------------

def kendall_tau(order: Sequence[str], ids: Sequence[str], values: Sequence[float]) -> float | None:
    """Kendall's τ-b between a person's order (ranked ids first, the rest tied last) and values (higher better).

    None when either side ties everything (or a value is NaN). Worked out pair by pair, as
    scipy.stats.kendalltau's τ-b does (a generation is tens of pictures, not thousands).
    """
    place = {gid: i for i, gid in enumerate(order)}
    person = [place.get(gid, len(order)) for gid in ids]
    measure = [-float(v) for v in values]
    if any(math.isnan(v) for v in measure):
        return None
    n = len(person)
    concordant = discordant = 0
    for i in range(n):
        for j in range(i + 1, n):
            a = (person[i] > person[j]) - (person[i] < person[j])
            b = (measure[i] > measure[j]) - (measure[i] < measure[j])
            concordant += a * b > 0
            discordant += a * b < 0
    total = n * (n - 1) // 2
    person_ties = _tied_pairs(person)
    measure_ties = _tied_pairs(measure)
    if person_ties == total or measure_ties == total:
        return None
    tau = (concordant - discordant) / math.sqrt(total - person_ties) / math.sqrt(total - measure_ties)
    return min(1.0, max(-1.0, tau))


def _tied_pairs(values: Sequence[float]) -> int:
    """Pairs of equal values."""
    counts: dict[float, int] = {}
    for value in values:
        counts[value] = counts.get(value, 0) + 1
    return sum(c * (c - 1) // 2 for c in counts.values())


@dataclass(frozen=True)
class Agreement:
    """How far each measure, and the taste model, agree with a person on one generation."""

    generation: int
    ranked: int
    measures: dict[str, float | None]
    #: τ of the model fitted on every other person-ranked generation (None: too few of them).
    taste: float | None

    def to_dict(self) -> dict[str, object]:
        return {"generation": self.generation, "ranked": self.ranked, "measures": self.measures,
                "taste": self.taste}


def agreement(layout: Layout) -> list[Agreement]:
    """Per person-ranked generation: Kendall's τ of each measure and of the taste model (left out).

    The taste model's features (every ranked genome read, numpy) are gathered only when there
    are at least two ranked generations, one to leave out and another to learn from.
    """
    from terravolve.score.scores import read_scores

    ranked = [(generation, order) for generation in layout.generations()
              if (order := person_order(layout, generation))]
    data = training_data(layout) if len(ranked) >= 2 else None
    results = []
    for place, (generation, order) in enumerate(ranked):
        ids = tuple(sorted(layout.genome_ids(generation)))
        table = read_scores(layout, generation)
        measures: dict[str, float | None] = {}
        if table is not None:
            for name in MEASURES:
                if name in table.raw:
                    values = [table.raw_of(gid, name) for gid in ids]
                    measures[name] = kendall_tau(order, ids, values)
        taste = None
        if data is not None:
            import numpy as np

            features = data.generations[place]
            weights = fit_weights(data.differences(leave_out=generation))
            if np.any(weights):
                taste = kendall_tau(order, features.ids, list(features.matrix @ weights))
        results.append(Agreement(generation, len(order), measures, taste))
    return results


def format_agreement(results: Sequence[Agreement]) -> str:
    """One line per person-ranked generation: ``gen 3 (5 ranked): gcf τ=0.31 … taste τ=0.62``."""
    def tau(value: float | None) -> str:
        return "-" if value is None else f"{value:+.2f}"

    lines = []
    for result in results:
        parts = [f"{name} {tau(value)}" for name, value in result.measures.items()]
        parts.append(f"taste {tau(result.taste)}")
        lines.extend(textwrap.wrap(f"generation {result.generation} ({result.ranked} ranked), Kendall's tau: "
                                   + ", ".join(parts), width=90, subsequent_indent="    "))
    return "\n".join(lines)
