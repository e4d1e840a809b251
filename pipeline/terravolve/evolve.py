"""The autopilot: N generations of render, score, rank by a measure and breed.

``evolve`` hands the ranking to a measure (the paper's §5.2.1) for a number of
generations, then stops with the last generation rendered and scored, ready for
a person to rank. Its progress lives in files only: ``renders/autopilot.toml``
says where the autopilot is going, every bred generation has its ranking
(``ranking.tsv``) and the settings it was evolved with (``autopilot.toml``
beside it). Breeding seeds derive from the run seed and the generation, and
renders are deterministic, so an interrupted run that is started again ends
exactly where an uninterrupted one would.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass

import tomli_w

from terravolve import atomic
from terravolve.render.backends import BackendOptions
from terravolve.ga.breed import breed
from terravolve.errors import LayoutError, RankingError
from terravolve.paths import Layout
from terravolve.ranking import Ranking, generation_ranking
from terravolve.render.generation import render_generation
from terravolve.scores import ScoreTable, score_generation

DEFAULT_MEASURE = "gcf"

Echo = Callable[[str], None]


@dataclass(frozen=True)
class RenderSettings:
    """How the autopilot renders: the same for every generation of an autopilot run."""

    size: tuple[int, int] = (320, 240)
    quality: str = "draft"
    jobs: int | None = None
    timeout: float | None = None
    backend: str = "loky"
    #: Where the backend runs (a Dask scheduler); scoring always stays on this machine.
    options: BackendOptions = BackendOptions()


@dataclass(frozen=True)
class Autopilot:
    """An autopilot run: from ``start`` to ``target``, ranked by ``measure``."""

    start: int
    target: int
    measure: str
    finished: bool = False

    def to_toml(self) -> str:
        return "# Terravolve autopilot, written by `terravolve evolve`.\n" + tomli_w.dumps(asdict(self))


def read_autopilot(layout: Layout) -> Autopilot | None:
    """The last autopilot run of this folder, or None."""
    path = layout.autopilot_file
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        return Autopilot(int(data["start"]), int(data["target"]), str(data["measure"]),
                         bool(data.get("finished", False)))
    except FileNotFoundError:
        return None
    except (tomllib.TOMLDecodeError, KeyError, ValueError) as exc:
        raise LayoutError(f"unreadable autopilot state ({exc}); delete it to start afresh", path) from None


def plan_autopilot(layout: Layout, generations: int, measure: str) -> tuple[Autopilot, bool]:
    """Resume an unfinished autopilot run of the same measure, or plan a new one.

    Returns the plan and whether it resumes an earlier one.
    """
    latest = layout.latest_generation()
    earlier = read_autopilot(layout)
    if earlier is not None and not earlier.finished and earlier.start <= latest <= earlier.target:
        if earlier.measure != measure:
            raise LayoutError(
                f"an autopilot run ranked by {earlier.measure} stopped at generation {latest} "
                f"before {earlier.target}; rerun with --measure {earlier.measure} to finish it, "
                "or --restart", layout.autopilot_file)
        return earlier, True
    return Autopilot(latest, latest + generations, measure), False


def _record_generation(layout: Layout, generation: int, plan: Autopilot, render: RenderSettings) -> None:
    record = {"decided_by": plan.measure, "autopilot_start": plan.start, "autopilot_target": plan.target,
              "size": f"{render.size[0]}x{render.size[1]}", "quality": render.quality,
              "backend": render.backend}
    atomic.write_if_changed(layout.autopilot_record(generation),
                            b"# Settings this generation was ranked and bred with.\n"
                            + tomli_w.dumps(record).encode())


def render_and_score(layout: Layout, generation: int, measure: str, render: RenderSettings,
                     progress: bool, echo: Echo) -> ScoreTable:
    """Render what is missing of a generation and score it (both cheap when up to date)."""
    render_generation(layout, generation, jobs=render.jobs, size=render.size, quality=render.quality,
                      timeout=render.timeout, backend=render.backend, progress=progress,
                      options=render.options)
    table = score_generation(layout, generation, measure)
    best = table.ranked_ids()[0]
    echo(f"generation {generation}: best {best} {measure} {table.total_of(best):.4f}, "
         f"mean {float(table.total.mean()):.4f}")
    return table


def rank_and_breed(layout: Layout, generation: int, table: ScoreTable, decider: str | None) -> Ranking:
    """Breed the next generation from the user's ranks, then ``decider``'s order.

    With ``decider`` None the person must have ranked the generation: the scores
    only order the genomes they left unranked (the paper's hints).
    """
    ranking = generation_ranking(layout, generation, table.measure)
    if decider is None and not ranking.user_ranked:
        raise RankingError(
            f"generation {generation} is not ranked: rename its best pictures 1-<id>.png, 2-…, "
            "tag them rank1…, or list ids in ranking.txt; or let a measure decide (--measure gcf; in make: MEASURE=gcf)",
            layout.render_dir(generation))
    breed(layout, generation, ranking)
    return ranking


def next_generation(layout: Layout, measure: str | None = None, hint: str = DEFAULT_MEASURE,
                    render: RenderSettings = RenderSettings(), progress: bool = True,
                    echo: Echo = lambda _: None) -> int:
    """One step by hand: the latest generation's ranking breeds the next, rendered and scored.

    Returns the new generation's number.
    """
    generation = layout.latest_generation()
    table = render_and_score(layout, generation, measure or hint, render, progress, echo)
    rank_and_breed(layout, generation, table, measure)
    render_and_score(layout, generation + 1, measure or hint, render, progress, echo)
    return generation + 1


def evolve(layout: Layout, generations: int, measure: str, render: RenderSettings = RenderSettings(),
           restart: bool = False, progress: bool = True, echo: Echo = lambda _: None) -> Autopilot:
    """Run (or resume) the autopilot; returns its plan, finished.

    Each step renders and scores the latest generation, ranks it by the user's
    picks (if any) then ``measure``, and breeds the next; the target generation
    is rendered and scored, then control goes back to the person.
    """
    if generations < 0:
        raise LayoutError(f"cannot evolve {generations} generations")
    if restart:
        layout.autopilot_file.unlink(missing_ok=True)
    plan, resumed = plan_autopilot(layout, generations, measure)
    if resumed:
        echo(f"resuming the autopilot from generation {layout.latest_generation()} "
             f"to {plan.target} ({plan.measure})")
    atomic.write_text(layout.autopilot_file, plan.to_toml())
    while True:
        generation = layout.latest_generation()
        table = render_and_score(layout, generation, measure, render, progress, echo)
        if generation >= plan.target:
            break
        _record_generation(layout, generation, plan, render)
        rank_and_breed(layout, generation, table, measure)
    done = Autopilot(plan.start, plan.target, plan.measure, finished=True)
    atomic.write_text(layout.autopilot_file, done.to_toml())
    return done
