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

import math
import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

import tomli_w

from terravolve.core import atomic
from terravolve.core.errors import DamagedFileError, LayoutError, RankingError, SettingsError, shown
from terravolve.core.paths import Layout
from terravolve.ga.breed import BreedSettings
from terravolve.model.genome import Genome
from terravolve.rank.ranking import Ranking, generation_ranking, read_claims
from terravolve.rank.taste import taste_learner
from terravolve.render.generation import render_generation
from terravolve.render.job import RenderRecord
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings, format_size
from terravolve.run.breeding import breed, resolve_breed_settings
from terravolve.run.records import write_generation_record
from terravolve.run.settings import record_render_settings
from terravolve.score import DEFAULT_MEASURE
from terravolve.score.scores import PictureMeasurer, ScoreTable, score_generation

Echo = Callable[[str], None]
#: Told of every picture of a generation as its render is done: (generation, record).
RenderWatch = Callable[[int, RenderRecord], None]


@dataclass(frozen=True)
class Autopilot:
    """An autopilot run: from ``start`` to ``target``, ranked by ``measure``, rendered at ``size`` and ``quality``.

    ``size`` and ``quality`` are None in the state files of older versions (not checked).
    ``stopped``: the person stopped it (the studio's Stop) and took the run back: the same call
    resumes it, but it does not hold the run to its measure.
    """

    start: int
    target: int
    measure: str
    finished: bool = False
    size: str | None = None
    quality: str | None = None
    stopped: bool = False

    def to_toml(self) -> str:
        # ``stopped`` only when true: a file written by an older version reads the same
        data = {name: value for name, value in asdict(self).items()
                if value is not None and not (name == "stopped" and not value)}
        return "# Terravolve autopilot, written by `terravolve evolve`.\n" + tomli_w.dumps(data)


def read_autopilot(layout: Layout) -> Autopilot | None:
    """The last autopilot run of this folder, or None."""
    path = layout.autopilot_file
    def bad(problem: str) -> DamagedFileError:
        return DamagedFileError(f"unreadable autopilot state ({problem}); delete it to start afresh", path)

    try:
        data = tomllib.loads(atomic.read_text(path))
    except FileNotFoundError:
        return None
    except tomllib.TOMLDecodeError as exc:
        raise bad(f"not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise bad("not UTF-8 text") from None
    except (RecursionError, ValueError) as exc:  # nested too deep, a number of thousands of digits
        raise bad(type(exc).__name__) from None
    for key in ("start", "target"):
        value = data.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 9999:
            raise bad(f"{key} must be a generation number 0..9999, not {shown(value)}")
    if not isinstance(data.get("measure"), str):
        raise bad("measure must be the name of a measure")
    finished, stopped = data.get("finished", False), data.get("stopped", False)
    if not isinstance(finished, bool) or not isinstance(stopped, bool):
        raise bad("finished and stopped must be true or false")
    size, quality = data.get("size"), data.get("quality")
    for key, value in (("size", size), ("quality", quality)):
        if value is not None and not isinstance(value, str):
            raise bad(f"{key} must be text, not {shown(value)}")
    return Autopilot(data["start"], data["target"], data["measure"], finished, size, quality, stopped)


def plan_autopilot(layout: Layout, generations: int, measure: str,
                   *, render: RenderSettings = RenderSettings()) -> tuple[Autopilot, bool]:
    """Resume an unfinished autopilot run of the same measure, size and quality, or plan a new one.

    Returns the plan and whether it resumes an earlier one.

    A run the person stopped (``stopped``) resumes only when asked for with its own measure,
    size and quality; asked for with others, a new one is planned.

    Raises:
        LayoutError: an unfinished run of another measure (not stopped by the person).
        SettingsError: an unfinished run rendered at another size or quality (exit 3): its
            pictures would mix sizes, and GCF depends on the size.
    """
    size = format_size(render.size)
    latest = layout.latest_generation()
    earlier = read_autopilot(layout)
    if earlier is not None and earlier.stopped and not earlier.finished:
        same = (earlier.measure, earlier.size or size, earlier.quality or render.quality) == (
            measure, size, render.quality)
        if not same:
            earlier = None  # stopped by the person, who now asks for another autopilot: a new plan
    if earlier is not None and not earlier.finished and earlier.start <= latest <= earlier.target:
        if earlier.measure != measure:
            raise LayoutError(
                f"an autopilot run ranked by {earlier.measure} stopped at generation {latest} "
                f"before {earlier.target}; rerun with --measure {earlier.measure} to finish it, "
                "or --restart", layout.autopilot_file)
        if (earlier.size or size, earlier.quality or render.quality) != (size, render.quality):
            raise SettingsError(
                f"an autopilot run rendered at {earlier.size or size} {earlier.quality or render.quality} "
                f"stopped at generation {latest} before {earlier.target}; finish it at those (--size "
                f"{earlier.size or size} --quality {earlier.quality or render.quality}, the run's in "
                f"{layout.settings_file.name}), or --restart", layout.autopilot_file)
        return earlier, True
    return Autopilot(latest, latest + generations, measure, size=size, quality=render.quality), False


def _record_generation(layout: Layout, generation: int, plan: Autopilot, render: RenderSettings) -> None:
    write_generation_record(layout, generation, decided_by=plan.measure, start=plan.start, target=plan.target,
                            size=format_size(render.size), quality=render.quality, backend=render.backend)


def has_person_ranking(layout: Layout, generation: int) -> bool:
    """Whether a person has ranked any picture of a generation: ranking.txt, a rank-prefixed
    name, a rank tag or a rating (a bad one counts too: it is the person's)."""
    claims, problems = read_claims(layout, generation)
    return bool(claims or problems)


def change_render_settings(layout: Layout, size: tuple[int, int] | None, quality: str | None) -> bool:
    """Set the run's render size and quality (genomes/run.toml) that every later render uses.

    Refused while the latest generation has the person's ranking and a picture of it would
    be rendered again at the new settings (``next`` never re-renders what a person ranked,
    as render.generation.refuse_replacing says): breed it first. Returns whether run.toml
    changed.

    Raises:
        SettingsError: the change would re-render a ranked generation (exit 3).
        LayoutError: no run here, or an unreadable run.toml.
    """
    from terravolve.render.generation import adopt_renamed_pictures, generation_genomes, plan_jobs
    from terravolve.render.job import is_up_to_date
    from terravolve.run.settings import has_settings, read_settings, run_render_settings

    if not has_settings(layout):
        raise LayoutError(f"no {layout.settings_file.name} here: not a run (terravolve init starts one)",
                          layout.settings_file)
    run = read_settings(layout)
    current = run_render_settings(layout, None, None)
    wanted = (size or current[0], quality or current[1])
    if (run.size, run.quality) == wanted:
        return False
    generations = layout.generations()
    if generations and has_person_ranking(layout, generations[-1]):
        latest = generations[-1]
        planned = plan_jobs(layout, generation_genomes(layout, latest), size=wanted[0], quality=wanted[1])
        _, planned = adopt_renamed_pictures(layout, latest, planned)
        stale = [job for job in planned if job.output.is_file() and not is_up_to_date(job)]
        if stale:
            raise SettingsError(
                f"generation {latest} has your ranking and {len(stale)} of its pictures are not "
                f"{format_size(wanted[0])} {wanted[1]}: the run's next render would redo what you ranked; "
                f"breed it first (terravolve next), then change the settings", layout.settings_file)
    atomic.write_text(layout.settings_file, replace(run, size=wanted[0], quality=wanted[1]).to_toml())
    return True


def render_and_score(layout: Layout, generation: int, measure: str, render: RenderSettings,
                     progress: bool, echo: Echo, *, watch: RenderWatch | None = None,
                     never_replace: bool = False, preview: bool = False) -> ScoreTable:
    """Render what is missing of a generation and score it (both cheap when up to date).

    Args:
        watch: called once per picture as it is done.
        never_replace: the generation is a person's to rank: render only missing pictures
            and refuse to replace one (render.generation.refuse_replacing).
        preview: a person waits: every missing picture first shows as a fifth-size preview
            (render.generation.preview_jobs).

    Raises:
        RenderError: renders failed or timed out, naming them (exit 4).
        SettingsError: with ``never_replace``, pictures that would be rendered again (exit 3).
    """
    with PictureMeasurer(layout, generation) as measurer:  # each new picture measured as it comes

        def on_record(record: RenderRecord) -> None:
            if record.status in (RenderStatus.RENDERED, RenderStatus.COPIED):
                measurer.add(record.id)
            if watch is not None:
                watch(generation, record)

        summary = render_generation(layout, generation, settings=render, progress=progress, on_record=on_record,
                                    never_replace=never_replace, preview=preview)
        record_render_settings(layout, render.size, render.quality)
        summary.raise_for_failures()
        measured = measurer.measured()
    table = score_generation(layout, generation, measure, learner=taste_learner(layout, generation),
                             measured=measured)
    best = table.ranked_ids()[0]
    mean = f"mean {math.fsum(table.total) / len(table.total):.4f}"
    chosen = (generation_ranking(layout, generation, measure, learner=taste_learner(layout, generation))
              if has_person_ranking(layout, generation) else None)
    if chosen is not None and chosen.person_ranked:
        # the person's first, not the measure's, is what the next generation is bred from
        echo(f"generation {generation}: ranked by you, first {chosen.person_ranked[0]} "
             f"({measure}'s best {best} {table.total_of(best):.4f}, {mean})")
    else:
        echo(f"generation {generation}: best {best} {measure} {table.total_of(best):.4f}, {mean}")
    return table


@dataclass(frozen=True)
class Bred:
    """One breeding step: the ranking bred from, the settings used, the new genomes."""

    ranking: Ranking
    settings: BreedSettings
    genomes: tuple[Genome, ...]


def breed_next(layout: Layout, generation: int, *, measure: str | None = None,
               settings: BreedSettings | None = None, force: bool = False,
               require_person: bool = False) -> Bred:
    """Rank generation N, record the ranking in ``renders/gen-N/ranking.tsv``, breed N+1.

    The ranking is the person's ranks, then ``measure``'s order from scores.tsv, then
    id order (ranking.generation_ranking). It is recorded once the new generation
    is bred and checked, just before its files are written (run.breeding.breed).

    Args:
        layout: the run folder.
        generation: N, the generation bred from.
        measure: orders the genomes the person did not rank; None: the one scores.tsv was scored with.
        settings: None takes the run's defaults (run.breeding.resolve_breed_settings).
        force: replace an existing generation N+1 (never one that was bred from).
        require_person: refuse a generation the person has not ranked (the scores then only
            order the genomes left unranked: the paper's hints).

    Raises:
        RankingError: contradicting or missing ranks by the person (with ``require_person``).
        LayoutError, GenomeError: as run.breeding.plan_breeding.
    """
    ranking = generation_ranking(layout, generation, measure, learner=taste_learner(layout, generation))
    if require_person and not ranking.person_ranked:
        raise RankingError(
            f"generation {generation} is not ranked: rename its best pictures 1-<id>.png, 2-…, "
            "tag them rank1…, or list ids in ranking.txt; or let a measure decide (terravolve next --measure gcf)",
            layout.render_dir(generation))
    chosen = resolve_breed_settings(layout, generation) if settings is None else settings
    offspring = breed(layout, generation, ranking, chosen, force=force, record=True)
    return Bred(ranking, chosen, tuple(offspring))


def next_generation(layout: Layout, *, measure: str | None = None, hint: str = DEFAULT_MEASURE,
                    render: RenderSettings = RenderSettings(), progress: bool = True,
                    echo: Echo = lambda _: None, watch: RenderWatch | None = None,
                    guard: bool | None = None) -> int:
    """One step by hand: the latest generation's ranking breeds the next, rendered and scored
    (previews first: the person waits for its pictures).

    ``watch`` is told of every picture rendered (for progress shown elsewhere); ``guard``
    switches the diversity guard on or off (None: the run's setting, else off).
    Returns the new generation's number.
    """
    generation = layout.latest_generation()
    ranked_by_person = measure is None or has_person_ranking(layout, generation)
    table = render_and_score(layout, generation, measure or hint, render, progress, echo, watch=watch,
                             never_replace=ranked_by_person, preview=True)
    breed_next(layout, generation, measure=table.measure, require_person=measure is None,
               settings=resolve_breed_settings(layout, generation, guard=guard))
    render_and_score(layout, generation + 1, measure or hint, render, progress, echo, watch=watch, preview=True)
    return generation + 1


def evolve(layout: Layout, generations: int, measure: str, render: RenderSettings = RenderSettings(),
           restart: bool = False, progress: bool = True, echo: Echo = lambda _: None,
           watch: RenderWatch | None = None, should_stop: Callable[[], bool] | None = None,
           guard: bool | None = None) -> Autopilot:
    """Run (or resume) the autopilot; returns its plan, finished unless stopped.

    Each step renders and scores the latest generation, ranks it by the person's
    picks (if any) then ``measure``, and breeds the next; the target generation
    is rendered and scored, then control goes back to the person.

    ``watch`` is told of every picture rendered; ``should_stop`` is asked after each
    generation is rendered and scored: when it says True the autopilot stops there,
    unfinished, and the same call resumes it later. ``guard`` switches the diversity guard
    on or off (None: the run's setting, else on: run.breeding.diversity_threshold).
    """
    if generations < 0:
        raise LayoutError(f"cannot evolve {generations} generations")
    if restart:
        layout.autopilot_file.unlink(missing_ok=True)
    plan, resumed = plan_autopilot(layout, generations, measure, render=render)
    if resumed:
        echo(f"resuming the autopilot from generation {layout.latest_generation()} "
             f"to {plan.target} ({plan.measure})")
    atomic.write_text(layout.autopilot_file, plan.to_toml())
    while True:
        generation = layout.latest_generation()
        table = render_and_score(layout, generation, measure, render, progress, echo, watch=watch,
                                 never_replace=has_person_ranking(layout, generation))
        if generation >= plan.target:
            break
        if should_stop is not None and should_stop():
            echo(f"autopilot stopped at generation {generation}; run it again to resume")
            stopped = replace(plan, stopped=True)
            atomic.write_text(layout.autopilot_file, stopped.to_toml())
            return stopped
        _record_generation(layout, generation, plan, render)
        breed_next(layout, generation, measure=table.measure,
                   settings=resolve_breed_settings(layout, generation, guard=guard, autopilot=True))
    done = replace(plan, finished=True)
    atomic.write_text(layout.autopilot_file, done.to_toml())
    return done
