"""Scores of a generation's pictures: ``renders/gen-N/scores.tsv`` (``terravolve score``).

Every picture is measured by every registered measure; the chosen measure
gives the total and the rank. Raw values are cached by the picture's content
hash (``renders/gen-N/.work/scores-cache.json``), so a re-run measures only pictures
that changed and rewrites nothing when nothing changed (an unchanged scores file
older than a picture is only touched, so make sees it up to date).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.core import atomic, tables
from terravolve.core.errors import (
    DamagedFileError,
    GenomeError,
    ImageError,
    InputError,
    LayoutError,
    MultipleErrors,
    TerravolveError,
    shown,
)
from terravolve.core.paths import Layout, generation_name, is_genome_id, parse_genome_id
from terravolve.score.measures import (
    COMBINATIONS,
    LEARNED,
    MEASURES,
    TIED_SCORE,
    combine,
    components,
    measure_description,
    normalise,
    parse_measure,
    ranks,
)

FORMAT_VERSION = 1
CACHE_VERSION = 1
NORMALISED_SUFFIX = "_norm"
MEASURE_LINE = "# measure:"
#: Below this many pixels to measure, threads cost more than they save. Measured on 2 cores
#: (bench/measures.py): break-even near 0.6 Mpx; 4 pictures of 320x240 take 19 ms serial and
#: 22 in threads, 16 take 74 and 44, 8 of 1024x768 take 363 and 197.
PARALLEL_MIN_PIXELS = 1_000_000

#: One value per picture, in the table's id order.
Values = tuple[float, ...]

#: Learns a generation's values of the learned measure (taste) from its pictures' measured
#: table, in the table's id order: made by the rank stage (terravolve.rank.taste.taste_learner)
#: and passed in, so scoring needs nothing above it.
Learner = Callable[["ScoreTable"], Sequence[float]]


@dataclass(frozen=True, eq=False)
class ScoreTable:
    """The scores of one generation: raw and normalised values, total and rank per id.

    Values are tuples aligned with ``ids`` (ascending), so reading a table needs no numpy.
    ``computed`` names the ids whose pictures were measured by the call that made the table
    (not taken from the cache).
    """

    generation: int
    measure: str
    ids: tuple[str, ...]
    raw: Mapping[str, Values]
    normalised: Mapping[str, Values]
    total: Values
    rank: tuple[int, ...]
    computed: tuple[str, ...] = ()

    def index(self, gid: str) -> int:
        try:
            return self.ids.index(gid)
        except ValueError:
            raise KeyError(f"{gid} has no score in generation {self.generation}") from None

    def raw_of(self, gid: str, name: str) -> float:
        """The raw value of one per-image measure for one genome."""
        return float(self.raw[name][self.index(gid)])

    def total_of(self, gid: str) -> float:
        return float(self.total[self.index(gid)])

    def rank_of(self, gid: str) -> int:
        return int(self.rank[self.index(gid)])

    def ranked_ids(self) -> list[str]:
        """Ids best first."""
        return [self.ids[i] for i in sorted(range(len(self.ids)), key=self.rank.__getitem__)]

    def to_dict(self) -> dict[str, object]:
        """The table for ``score --json``: per picture, best first, rank, total and raw measures."""
        return {"generation": self.generation, "measure": self.measure,
                "measured": len(self.computed), "unchanged": len(self.ids) - len(self.computed),
                "pictures": [{"id": gid, "rank": self.rank_of(gid), "score": self.total_of(gid),
                              **{name: self.raw_of(gid, name) for name in self.raw}}
                             for gid in self.ranked_ids()]}


def build_table(generation: int, measure: str, ids: Sequence[str],
                raw: Mapping[str, Sequence[float]], *, computed: Sequence[str] = ()) -> ScoreTable:
    """A score table from raw values aligned with ``ids`` (any order; stored ascending)."""
    components(measure)  # an unknown measure fails here, before anything is computed
    order = sorted(range(len(ids)), key=lambda i: ids[i])
    sorted_ids = tuple(ids[i] for i in order)
    raw_sorted = {name: tuple(float(values[i]) for i in order) for name, values in raw.items()}
    normalised = {name: normalise(values) for name, values in raw_sorted.items()}
    total = combine(raw_sorted, measure)
    return ScoreTable(generation, measure, sorted_ids, raw_sorted, normalised, total,
                      ranks(total, sorted_ids), tuple(sorted(computed)))


# --- the cache ---------------------------------------------------------------------------

def _versions() -> dict[str, str]:
    return {name: m.version for name, m in MEASURES.items()}


def _load_cache(path: Path) -> dict[str, dict[str, float]]:
    """Content hash → {measure: value}, keeping only values of current measure versions."""
    try:
        data = json.loads(atomic.read_text(path))
        if data.get("version") != CACHE_VERSION:
            return {}
        current = {n for n, v in data["measures"].items() if _versions().get(n) == v}
        return {digest: {n: float(x) for n, x in values.items() if n in current}
                for digest, values in data["pictures"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return {}  # a missing or damaged cache only costs a re-measure


def _cache_bytes(cache: Mapping[str, Mapping[str, float]]) -> bytes:
    data = {"version": CACHE_VERSION, "measures": _versions(),
            "pictures": {d: dict(sorted(v.items())) for d, v in sorted(cache.items())}}
    return (json.dumps(data, indent=1) + "\n").encode("utf-8")


def _digest(path: Path) -> str:
    try:
        with atomic.open_regular(path) as handle:  # a FIFO is refused, not waited on
            return hashlib.file_digest(handle, "sha256").hexdigest()
    except InputError as exc:
        raise ImageError(f"cannot read picture: {exc.message}", path) from None
    except OSError as exc:
        raise LayoutError(f"cannot read picture: {exc.strerror}", path) from None


# --- measuring ---------------------------------------------------------------------------

def measure_picture(path: Path, names: Sequence[str]) -> dict[str, float]:
    """Raw values of the named per-image measures of one picture (read once)."""
    from terravolve.core.images import grey8, read_rgb8

    rgb = read_rgb8(path)
    grey = grey8(rgb)
    return {name: MEASURES[name].of(grey, rgb) for name in names}


def _measure_all(work: list[tuple[Path, tuple[str, ...]]], jobs: int | None,
                 pixels: int) -> list[dict[str, float]]:
    """Measure pictures, in threads when there are enough of them to pay.

    Threads, not processes: decoding (OpenImageIO), numpy and zstd release the
    GIL, and a thread pool starts in a millisecond where worker processes take
    a few hundred, more than measuring a whole generation of 16 pictures costs.
    ``pixels`` is the size of one picture.
    """
    workers = jobs if jobs is not None else (os.cpu_count() or 1)
    workers = min(workers, len(work))
    if workers <= 1 or len(work) * pixels < PARALLEL_MIN_PIXELS:
        return [measure_picture(path, names) for path, names in work]
    from concurrent.futures import ThreadPoolExecutor  # not joblib: its import alone costs more

    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="terravolve-measure") as pool:
        return list(pool.map(lambda item: measure_picture(*item), work))


class PictureMeasurer:
    """Measures a generation's pictures as they are written, in one thread of this process
    (while the others render), so scoring the generation after its last picture measures only
    what is left: ``add`` each picture's id when it is done, then pass ``measured()`` to
    score_generation. Values are kept by the content hash of the picture measured, so a
    picture written again since is simply measured again; a picture that cannot be read here
    is left to score_generation, which names it. ``close`` (or the with block's end) stops it.
    """

    def __init__(self, layout: Layout, generation: int) -> None:
        from concurrent.futures import Future, ThreadPoolExecutor

        self.layout = layout
        self.generation = generation
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="terravolve-measure")
        self._futures: list[Future[tuple[str, dict[str, float]] | None]] = []

    def __enter__(self) -> PictureMeasurer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add(self, gid: str) -> None:
        self._futures.append(self._pool.submit(self._measure, gid))

    def _measure(self, gid: str) -> tuple[str, dict[str, float]] | None:
        path = self.layout.pictures_by_id(self.generation).get(gid)
        if path is None:
            return None
        try:
            return _digest(path), measure_picture(path, tuple(MEASURES))
        except TerravolveError:
            return None

    def measured(self) -> dict[str, dict[str, float]]:
        """Content hash → raw values of every picture added (waits for those still measured)."""
        found: dict[str, dict[str, float]] = {}
        for future in self._futures:
            result = future.result()
            if result is not None:
                found[result[0]] = result[1]
        return found

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


def _raise_all(errors: list[TerravolveError]) -> None:
    raise errors[0] if len(errors) == 1 else MultipleErrors(errors)


def _generation_ids(layout: Layout, generation: int) -> list[str]:
    files = layout.genome_files(generation)
    bad = [f for f in files if not is_genome_id(f.stem)]
    if bad:
        _raise_all([GenomeError("file name is not a genome id (like g0003-07.xml)", f)
                    for f in bad])
    if not files:
        raise LayoutError("generation holds no genomes", layout.generation_dir(generation))
    return [f.stem for f in files]


def _one_size(pictures: Mapping[str, Path]) -> tuple[int, int]:
    """The (width, height) of all pictures; a LayoutError if they differ (GCF compares one size)."""
    from terravolve.core.images import image_size

    sizes: dict[tuple[int, int], list[str]] = {}
    for gid, path in pictures.items():
        sizes.setdefault(image_size(path), []).append(gid)
    if len(sizes) > 1:
        common = max(sizes, key=lambda size: len(sizes[size]))
        odd = ", ".join(f"{gid} is {w}x{h}" for (w, h), gids in sizes.items() if (w, h) != common
                        for gid in gids)
        folder = next(iter(pictures.values())).parent
        raise LayoutError(f"pictures differ in size ({odd}; the others {common[0]}x{common[1]}): "
                          "measures compare only pictures of one size, render them again", folder)
    return next(iter(sizes))


def score_generation(layout: Layout, generation: int, measure: str, *,
                     jobs: int | None = None, learner: Learner | None = None,
                     measured: Mapping[str, Mapping[str, float]] | None = None) -> ScoreTable:
    """Measure every picture of a generation and write ``renders/gen-N/scores.tsv``.

    Only pictures whose content is not in the cache are measured; the files are
    rewritten only when their content changes.

    Args:
        layout: the run folder.
        generation: the generation whose genomes' pictures are scored.
        measure: the measure that gives the total and rank (see measures.measure_names).
        jobs: threads to measure with (None: one per core; 1: serial).
        learner: the values of the learned measure, needed when ``measure`` uses taste.
        measured: raw values already measured (content hash → values: PictureMeasurer), taken
            as if measured by this call.

    Raises:
        LayoutError: a genome has no picture (each missing one is named), or the
            pictures differ in size.
        ImageError: a picture cannot be read.
    """
    components(measure)
    ids = _generation_ids(layout, generation)
    pictures = layout.pictures_by_id(generation)
    missing = [gid for gid in ids if gid not in pictures]
    if missing:
        _raise_all([LayoutError("no picture (run `terravolve render` first)",
                                layout.picture_file(gid)) for gid in missing])
    width, height = _one_size({gid: pictures[gid] for gid in ids})
    cache_file = layout.scores_cache_file(generation)
    cache = _load_cache(cache_file)
    names = tuple(MEASURES)
    digests = {gid: _digest(pictures[gid]) for gid in ids}
    fresh = set()
    present = set(digests.values())
    for digest, values in (measured or {}).items():
        if digest in present and any(n not in cache.get(digest, {}) for n in names):
            cache.setdefault(digest, {}).update(values)
            fresh.add(digest)
    todo: dict[str, tuple[str, ...]] = {}  # digest → measures it lacks (duplicates measured once)
    owners: dict[str, str] = {}
    for gid in ids:
        lacking = tuple(n for n in names if n not in cache.get(digests[gid], {}))
        if lacking and digests[gid] not in todo:
            todo[digests[gid]] = lacking
            owners[digests[gid]] = gid
    results = _measure_all([(pictures[owners[d]], todo[d]) for d in todo], jobs, width * height)
    for digest, values in zip(todo, results, strict=True):
        cache.setdefault(digest, {}).update(values)
    kept = {digests[gid]: cache[digests[gid]] for gid in ids}  # forget pictures now gone
    raw = {name: [kept[digests[gid]][name] for gid in ids] for name in names}
    raw.update(_learned_values(generation, measure, ids, raw, learner))
    table = build_table(generation, measure, ids, raw,
                        computed=[gid for gid in ids if digests[gid] in todo or digests[gid] in fresh])
    # Scores first: a crash in between leaves a cache that is merely incomplete.
    scores_file = layout.scores_file(generation)
    if not tables.write_table(scores_file, format_scores(table)):
        # a picture rendered again to the same bytes leaves the scores unchanged but older
        atomic.stamp_not_older(scores_file, max(pictures[gid].stat().st_mtime_ns for gid in ids))
    atomic.write_if_changed(cache_file, _cache_bytes(kept))
    return table


def _learned_values(generation: int, measure: str, ids: Sequence[str],
                    raw: Mapping[str, Sequence[float]], learner: Learner | None) -> dict[str, list[float]]:
    """The values of the learned measures (taste) ``measure`` needs, from the picture measures in ``raw``.

    Raises:
        TasteError: (from ``learner``) the run has too few person-ranked generations for the taste model.
    """
    if not parse_measure(measure).learned:
        return {}
    if learner is None:
        raise ValueError(f"measure {measure!r} needs a learner for its learned values")
    measured = build_table(generation, next(iter(MEASURES)), ids,
                           {name: values for name, values in raw.items() if name in MEASURES})
    values = dict(zip(measured.ids, learner(measured), strict=True))
    return {"taste": [values[gid] for gid in ids]}


# --- the TSV file ------------------------------------------------------------------------

def _total_description(measure: str) -> str:
    spec = parse_measure(measure)
    if spec.single:
        return f"raw {measure}"
    if measure in COMBINATIONS:
        parts = " and ".join(f"{n}{NORMALISED_SUFFIX}" for n in spec.components)
        return f"mean of {parts}"
    parts = " + ".join(f"{w:g}*{n}{NORMALISED_SUFFIX}" for n, w in spec.terms)
    return f"({parts}) / {sum(w for _, w in spec.terms):g}"


def format_scores(table: ScoreTable) -> str:
    """The text of scores.tsv: self-describing comment lines, a header, rows best first."""
    names = list(table.raw)
    described = "; ".join(f"{n}: {measure_description(n)}" for n in names if n in MEASURES or n in LEARNED)
    comments = [
        f"# terravolve scores, format {FORMAT_VERSION}, generation {generation_name(table.generation)}",
        f"{MEASURE_LINE} {table.measure} (total = {_total_description(table.measure)}; "
        "rank 1 = best, equal totals by id)",
        f"# {described}",
        f"# *{NORMALISED_SUFFIX}: min-max normalised over this generation to [0, 1] "
        f"({TIED_SCORE:g} when all are equal)",
    ]
    header = ["id", *names, *(f"{n}{NORMALISED_SUFFIX}" for n in names), "total", "rank"]
    rows = []
    for gid in table.ranked_ids():
        i = table.index(gid)
        values = [table.raw[n][i] for n in names] + [table.normalised[n][i] for n in names]
        rows.append([gid, *(repr(float(v)) for v in values), repr(float(table.total[i])), str(int(table.rank[i]))])
    return tables.format_table(header, rows, comments)


def parse_scores(text: str, path: Path, generation: int) -> ScoreTable:
    """A ScoreTable from the text of a scores.tsv (normalised values, total, rank recomputed)."""
    def bad(message: str) -> DamagedFileError:
        return DamagedFileError(f"{message} (rerun `terravolve score`)", path)

    parsed = tables.parse_table(text)
    measure = None
    for line in parsed.comments:
        if line.startswith(MEASURE_LINE):
            words = line[len(MEASURE_LINE):].split()
            measure = words[0] if words else None
    header = parsed.header
    if measure is None or header is None or header[0] != "id":
        raise bad("not a scores file: no measure line or header")
    raw_names = [n for n in header[1:] if n in MEASURES or n in LEARNED]
    columns = {name: header.index(name) for name in raw_names}
    ids: list[str] = []
    raw: dict[str, list[float]] = {name: [] for name in raw_names}
    for number, row in enumerate(parsed.rows, start=1):
        if len(row) != len(header) or not is_genome_id(row[0]):
            raise bad(f"row {number} is malformed")
        if row[0] in ids:
            raise bad(f"row {number}: {row[0]} is listed twice")
        if parse_genome_id(row[0])[0] != generation:
            raise bad(f"row {number}: {row[0]} is no genome of generation {generation}")
        ids.append(row[0])
        for name, column in columns.items():
            try:
                value = float(row[column])
            except ValueError:
                raise bad(f"row {number}: {name} is not a number: {shown(row[column])}") from None
            if not math.isfinite(value):
                raise bad(f"row {number}: {name} is not finite")
            raw[name].append(value)
    try:
        return build_table(generation, measure, ids, raw)
    except KeyError as exc:
        raise bad(str(exc.args[0])) from None


def _unreadable(exc: tables.Unreadable, path: Path) -> Exception:
    """A scores.tsv that is not UTF-8 is damaged; one that cannot be opened fails as the OSError."""
    if isinstance(exc, UnicodeDecodeError):
        return DamagedFileError("damaged: not UTF-8 text (rerun `terravolve score`)", path)
    return exc


def read_scores(layout: Layout, generation: int) -> ScoreTable | None:
    """The scores of a generation as last written by ``score``, or None if never scored."""
    path = layout.scores_file(generation)
    text = tables.read_table_text(path, _unreadable)
    if text is None:
        return None
    table = parse_scores(text, path, generation)
    unknown = sorted(set(table.ids) - set(layout.genome_ids(generation)))
    if unknown:
        raise DamagedFileError(f"scores {', '.join(unknown[:3])}{' …' if len(unknown) > 3 else ''}, which "
                               f"generation {generation} does not hold (rerun `terravolve score`)", path)
    return table


def measure_totals(layout: Layout, generation: int, measure: str | None = None, *,
                   learner: Learner | None = None) -> tuple[dict[str, float], str] | None:
    """id → total of ``measure`` (default: the one scores.tsv was made with), and its name.

    Any registered measure can be asked for: its total is rebuilt from the raw
    values in scores.tsv (a learned one's by ``learner``). None when the generation
    was never scored.
    """
    table = read_scores(layout, generation)
    if table is None:
        return None
    if measure is not None and measure != table.measure:
        raw: dict[str, Sequence[float]] = {**table.raw, **_learned_values(
            generation, measure, table.ids, {n: list(v) for n, v in table.raw.items()}, learner)}
        table = build_table(generation, measure, table.ids, raw)
    return {gid: table.total_of(gid) for gid in table.ids}, table.measure
