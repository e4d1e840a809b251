"""The aesthetic measures by name: GCF, Kolmogorov complexity, colourfulness, the edges'
fractal dimension and the horizon's placement; combinations of them; the order by score.

:data:`MEASURES` maps a name to a :class:`Measure`, a function of the 8-bit grey image (see
:mod:`terravolve.core.images`), or of the 8-bit RGB picture for a colour measure, returning a
float where higher is better; :data:`COMBINATIONS` maps a name to the measures whose
population min-max normalised scores are averaged (the paper's eq. 10-12). Adding a measure
is one function (in :mod:`terravolve.score.pixels`) and one entry.

This module imports no numpy: the built-in measures' functions are in
:mod:`terravolve.score.pixels`, imported when a picture is first measured, so the commands
that only read names and scores (``rank``, ``history``) stay light.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

from terravolve.score.parameters import BOX_SIDES as BOX_SIDES
from terravolve.score.parameters import EDGE_THRESHOLD as EDGE_THRESHOLD
from terravolve.score.parameters import PREFERRED_DIMENSION as PREFERRED_DIMENSION
from terravolve.score.parameters import ZSTD_LEVEL as ZSTD_LEVEL
from terravolve.score.parameters import ZSTD_VERSION as ZSTD_VERSION

if TYPE_CHECKING:
    from importlib import metadata

    import numpy as np
    import numpy.typing as npt

    Pixels = npt.NDArray[np.uint8]

#: The normalised score every image gets when a measure is equal over the population.
TIED_SCORE = 0.5


# --- the registry -----------------------------------------------------------------------

@dataclass(frozen=True)
class Measure:
    """A per-image measure: higher values are better."""

    name: str
    function: Callable[[Pixels], float]
    description: str
    #: Changes whenever the measure's values could change, so cached values are dropped.
    version: str
    #: The function takes the RGB picture (H, W, 3), not the grey image.
    colour: bool = False
    #: Where the measure comes from: "terravolve", or the distribution that registered it.
    source: str = "terravolve"

    def __call__(self, pixels: Pixels) -> float:
        """The measure of a grey image (H, W) or an RGB picture (H, W, 3)."""
        import numpy as np

        pixels = np.asarray(pixels)
        if self.colour and pixels.ndim == 2:
            pixels = np.repeat(pixels[:, :, None], 3, axis=2)
        elif not self.colour and pixels.ndim == 3:
            raise ValueError(f"measure {self.name} wants the grey image, not an RGB picture")
        return float(self.function(pixels))

    def of(self, grey: Pixels, rgb: Pixels) -> float:
        """The measure of a picture given both as grey and as RGB."""
        return float(self.function(rgb if self.colour else grey))


def _pixel_function(name: str) -> Callable[[Pixels], float]:
    """The function ``name`` of :mod:`terravolve.score.pixels`, which that module (and numpy with
    it) is imported for on the first call."""
    def measure(pixels: Pixels) -> float:
        from terravolve.score import pixels as module

        function: Callable[[Pixels], float] = getattr(module, name)
        return function(pixels)

    measure.__name__ = measure.__qualname__ = name
    return measure


gcf = _pixel_function("gcf")
kolmogorov = _pixel_function("kolmogorov")
colourfulness = _pixel_function("colourfulness")
fractal = _pixel_function("fractal")
horizon = _pixel_function("horizon")

MEASURES: dict[str, Measure] = {
    "gcf": Measure("gcf", gcf, "Global Contrast Factor (Matkovic et al. 2005)", "1"),
    "kolmogorov": Measure(
        "kolmogorov", kolmogorov, f"zstd level-{ZSTD_LEVEL} compressed size / raw size",
        f"2-zstd{ZSTD_VERSION}-{ZSTD_LEVEL}"),
    "colourfulness": Measure(
        "colourfulness", colourfulness, "colourfulness of the opponent channels (Hasler & Süsstrunk 2003)",
        "1", colour=True),
    "fractal": Measure(
        "fractal", fractal, f"closeness of the edges' box-counting dimension to {PREFERRED_DIMENSION}",
        f"1-{EDGE_THRESHOLD}-{'.'.join(map(str, BOX_SIDES))}"),
    "horizon": Measure("horizon", horizon, "closeness of the horizon to a third of the height", "1"),
}

#: Measures made of several: the mean of their population min-max normalised scores.
COMBINATIONS: dict[str, tuple[str, ...]] = {
    "both": ("gcf", "kolmogorov"),
}


#: Measures learned from the run rather than computed from a picture: their
#: values come from :mod:`terravolve.rank.taste` (see :func:`terravolve.score.scores.score_generation`).
LEARNED: dict[str, str] = {"taste": "the taste model learned from the generations you ranked"}


#: The entry-point group through which other distributions register measures.
ENTRY_POINT_GROUP = "terravolve.measures"


def _plugin_measure(entry: metadata.EntryPoint) -> Measure:
    """The measure an entry point names: a :class:`Measure`, or a function of the grey image.

    A plain function is described by its docstring's first line and versioned by
    its ``version`` attribute, or else by its distribution's version; a
    ``colour = True`` attribute makes it take the RGB picture.
    """
    loaded = entry.load()
    source = entry.dist.name if entry.dist is not None else entry.value.split(":")[0]
    if isinstance(loaded, Measure):
        return Measure(entry.name, loaded.function, loaded.description, loaded.version, loaded.colour, source)
    if not callable(loaded):
        raise TypeError(f"{entry.value} is neither a Measure nor a function")
    version = getattr(loaded, "version", None) or (entry.dist.version if entry.dist is not None else "0")
    description = ((loaded.__doc__ or "").strip().splitlines() or [entry.value])[0]
    return Measure(entry.name, loaded, description, f"{source}-{version}", bool(getattr(loaded, "colour", False)),
                   source)


def _may_declare(group: str) -> bool:
    """Whether any distribution on ``sys.path`` may declare entry points of ``group``.

    A look at the ``entry_points.txt`` of each ``*.dist-info`` and ``*.egg-info`` folder (where
    importlib.metadata finds them), so that without a plugin, the common case, no command pays
    for importlib.metadata and its parsing of every distribution (about 40 ms). What this cannot
    tell (a zip on the path, a finder of distributions of its own) counts as yes.
    """
    import importlib.machinery
    import os
    import sys

    if any(finder is not importlib.machinery.PathFinder and hasattr(finder, "find_distributions")
           for finder in sys.meta_path):
        return True
    needle = f"[{group}]"
    for entry in sys.path:
        folder = entry or "."
        try:
            with os.scandir(folder) as entries:
                infos = [item for item in entries if item.name.lower().endswith((".dist-info", ".egg-info"))]
        except NotADirectoryError:
            if os.path.exists(folder):  # a zip or egg file: importlib.metadata looks inside
                return True
            continue
        except OSError:  # a folder that is not there (python311.zip) or not readable: nothing found there
            continue
        for info in infos:
            if not info.is_dir():  # an egg-info file: importlib.metadata reads it
                return True
            try:
                with open(os.path.join(info.path, "entry_points.txt"), encoding="utf-8", errors="replace") as handle:
                    if needle in handle.read():
                        return True
            except OSError:
                continue
    return False


def load_plugins(registry: dict[str, Measure]) -> None:
    """Add the measures other distributions register (entry points of :data:`ENTRY_POINT_GROUP`).

    A plugin that fails to load, or whose name is taken or not a plain name, is
    left out with a warning: it never stops the built-in measures from working.
    """
    if not _may_declare(ENTRY_POINT_GROUP):
        return
    from importlib import metadata

    for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if (entry.name in registry or entry.name in COMBINATIONS or entry.name in LEARNED
                or not NAME.fullmatch(entry.name)):
            warnings.warn(f"measure plugin {entry.name!r} ({entry.value}) is left out: "
                          "its name is taken or is not a plain name", stacklevel=2)
            continue
        try:
            registry[entry.name] = _plugin_measure(entry)
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not break the tool
            warnings.warn(f"measure plugin {entry.name!r} ({entry.value}) is left out: {exc}", stacklevel=2)


#: The largest weight of a term in a weighted combination.
MAX_WEIGHT = 1e6
#: A measure's name: what a weighted combination's terms are made of.
NAME = re.compile(r"[a-z][a-z0-9_]*")
#: One term of a weighted combination: an optional weight and ``*``, then a name.
TERM = re.compile(r"(?:(?P<weight>[0-9]+(?:\.[0-9]*)?|\.[0-9]+)\*)?(?P<name>[a-z][a-z0-9_]*)")


def weighted_terms(measure: str) -> tuple[tuple[str, float], ...] | None:
    """The (name, weight) terms of a weighted combination such as ``gcf+0.5*colourfulness``.

    None when ``measure`` is not written as one (a plain name is not a
    combination). Weights are positive decimals; each name must be a per-image
    measure and appear once.

    Raises:
        KeyError: a term names no per-image measure, or appears twice, or has weight 0.
    """
    text = measure.replace(" ", "")
    if "+" not in text and "*" not in text:
        return None
    terms: list[tuple[str, float]] = []
    for part in text.split("+"):
        match = TERM.fullmatch(part)
        if match is None:
            raise KeyError(f"cannot read {part!r} in measure {measure!r}: write terms like 0.5*colourfulness "
                           "joined by +")
        name, weight = match["name"], float(match["weight"] or 1)
        if not weight <= MAX_WEIGHT:  # inf from 400 nines, or a weight that swamps every other
            raise KeyError(f"measure {measure!r}: a weight is at most {MAX_WEIGHT:g}")
        if name not in MEASURES and name not in LEARNED:
            raise KeyError(f"unknown measure {name!r} in {measure!r} (per-image measures: "
                           f"{', '.join([*MEASURES, *LEARNED])})")
        if weight <= 0 or any(name == n for n, _ in terms):
            raise KeyError(f"measure {measure!r}: each measure once, with a weight above 0")
        terms.append((name, weight))
    return tuple(terms)


@dataclass(frozen=True)
class MeasureSpec:
    """A measure's name read once: the per-image measures it stands for and their weights.

    ``gcf`` is one term of weight 1; ``both`` is its combination's terms, weighted equally;
    ``gcf+0.5*colourfulness`` is written terms. parse_measure makes one.
    """

    #: The one spelling (a weighted sum's spaces dropped, its weights as written).
    name: str
    #: (per-image or learned measure, weight), in the order written.
    terms: tuple[tuple[str, float], ...]
    #: The total is one measure's raw value (not a mean of normalised ones).
    single: bool

    @property
    def components(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.terms)

    @property
    def learned(self) -> bool:
        """Some component is learned (taste): its values need a learner."""
        return any(name in LEARNED for name in self.components)


def parse_measure(measure: str) -> MeasureSpec:
    """The spec of a measure's name (read once per name and registry of measures).

    Raises:
        KeyError: no measure, combination or weighted sum of measures has that name.
    """
    return _parse_measure(measure, (*MEASURES, *LEARNED, *COMBINATIONS))


@lru_cache(maxsize=256)
def _parse_measure(measure: str, known: tuple[str, ...]) -> MeasureSpec:
    if measure in MEASURES or measure in LEARNED:
        return MeasureSpec(measure, ((measure, 1.0),), single=True)
    if measure in COMBINATIONS:
        return MeasureSpec(measure, tuple((name, 1.0) for name in COMBINATIONS[measure]), single=False)
    terms = weighted_terms(measure)
    if terms is not None:
        return MeasureSpec(measure.replace(" ", ""), terms, single=False)
    raise KeyError(f"unknown measure {measure!r} (known: {', '.join(measure_names())}, "
                   "or a weighted sum like gcf+0.5*colourfulness)")


def canonical_measure(measure: str) -> str:
    """The one spelling of a measure (a combination's spaces dropped, its weights as written)."""
    return parse_measure(measure).name


def measure_description(name: str) -> str:
    """What a named measure is, in words: a per-image measure's own description, a learned
    measure's, or a combination's (``mean of the normalised gcf and kolmogorov``).

    Raises:
        KeyError: no measure has that name.
    """
    if name in MEASURES:
        return MEASURES[name].description
    if name in LEARNED:
        return LEARNED[name]
    return "mean of the normalised " + " and ".join(COMBINATIONS[name])


def measure_names() -> list[str]:
    """Every name ``--measure`` accepts: the per-image measures, then the combinations.

    A weighted combination of per-image measures (``gcf+0.5*colourfulness``) is
    accepted too (see :func:`weighted_terms`).
    """
    return [*MEASURES, *LEARNED, *COMBINATIONS]


def components(measure: str) -> tuple[str, ...]:
    """The per-image measures a measure name stands for."""
    return parse_measure(measure).components


def weights(measure: str) -> dict[str, float]:
    """Each component's weight in a measure's total (a named combination weighs them equally)."""
    return dict(parse_measure(measure).terms)


def normalise(values: Iterable[float]) -> tuple[float, ...]:
    """Min-max normalisation over a population to [0, 1] (paper eq. 10-11, as intended).

    When every value is equal, every image gets :data:`TIED_SCORE`, so such a
    measure does not decide a combination.
    """
    array = tuple(float(v) for v in values)
    if not array:
        return array
    low, high = min(array), max(array)
    if high == low:
        return (TIED_SCORE,) * len(array)
    return tuple((v - low) / (high - low) for v in array)


def combine(raw: Mapping[str, Iterable[float]], measure: str) -> tuple[float, ...]:
    """The total score of every image of a population under ``measure`` (higher is better).

    A per-image measure's total is its raw value; a combination's total is the
    mean of its components' normalised scores (paper eq. 12 without its scale
    factor S_max, which changes no ranking), weighted for a weighted combination
    (the weights divided by their sum, so a total stays within 0..1), added in the
    components' order.

    Args:
        raw: per-image measure name → values, one per image, in population order.
        measure: a name from :func:`measure_names`.
    """
    spec = parse_measure(measure)
    names = spec.components
    missing = [n for n in names if n not in raw]
    if missing:
        raise KeyError(f"measure {measure!r} needs raw values of {', '.join(missing)}")
    if spec.single:
        return tuple(float(v) for v in raw[measure])
    weighting = dict(spec.terms)
    total = sum(weighting.values())
    columns = [[v * (weighting[n] / total) for v in normalise(raw[n])] for n in names]
    if len({len(column) for column in columns}) > 1:
        raise ValueError(f"measure {measure!r}: its components have different numbers of values")
    return tuple(sum(parts, 0.0) for parts in zip(*columns, strict=True))


def best_first_key(gid: str, score: float | None) -> tuple[int, float, str]:
    """The one order by score, as a sort key: scored before unscored (None or NaN), a higher score
    first, equal scores by id."""
    if score is None or math.isnan(score):
        return (1, 0.0, gid)
    return (0, -score, gid)


def best_first(ids: Iterable[str], scores: Mapping[str, float]) -> list[str]:
    """``ids`` best first by their ``scores`` (an id without one last), in best_first_key's order."""
    return sorted(ids, key=lambda gid: best_first_key(gid, scores.get(gid)))


def ranks(totals: Iterable[float], ids: Sequence[str]) -> tuple[int, ...]:
    """Rank of every image (1 = highest total; equal totals ranked by id; NaN last)."""
    values = [float(v) for v in totals]
    order = sorted(range(len(ids)), key=lambda i: best_first_key(str(ids[i]), values[i]))
    result = [0] * len(order)
    for place, i in enumerate(order, start=1):
        result[i] = place
    return tuple(result)


load_plugins(MEASURES)
