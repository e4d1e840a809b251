"""The studio's breeding in the background: one step (``next``), the autopilot, or an export at a time.

A Breeder runs the same library calls as ``terravolve next``, ``terravolve evolve``
and ``terravolve export`` in a thread, counts the pictures the render stage reports done, and keeps the
error a step ended with as the command line would print it. A second step while
one runs is refused (BusyError); the autopilot stops cleanly between generations
when asked, and stays resumable as ``evolve`` is.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from enum import StrEnum

from terravolve.core.errors import BusyError, TerravolveError, error_lines
from terravolve.core.paths import Layout
from terravolve.render.job import RenderRecord
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings
from terravolve.run.autopilot import evolve, next_generation
from terravolve.run.steering import Steered


class StepKind(StrEnum):
    """The steps the studio runs in the background, as the page names them."""

    NEXT = "next"  # breed, render and score the next generation
    AUTOPILOT = "autopilot"  # several generations, measure-ranked
    EXPORT = "export"  # one genome in final quality
    STEER = "steer"  # a lever's generation (children, a pair, a sweep, a share code), rendered and scored


NEXT, AUTOPILOT, EXPORT, STEER = StepKind.NEXT, StepKind.AUTOPILOT, StepKind.EXPORT, StepKind.STEER

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class JobState:
    """What the page shows of the current or last step."""

    #: The step (a StepKind); empty before the first.
    kind: str = ""
    running: bool = False
    stopping: bool = False
    #: The generation being rendered, its pictures done and in all.
    generation: int | None = None
    done: int = 0
    total: int = 0
    #: The latest generation once the step ended well.
    result: int | None = None
    #: The page to open once the step ended well.
    opens: str | None = None
    #: The step's error, as the command line prints it (one problem a line).
    error: list[str] = field(default_factory=list)
    #: Bumped at every start, so a page tells a new step's end from an old one's.
    serial: int = 0
    #: The generation a breed runs from: its ranks (and every later one's) are frozen until it ends.
    frozen: int | None = None

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


class Breeder:
    """Runs one breeding step at a time for a run folder, in a background thread."""

    def __init__(self, layout: Layout, render: RenderSettings,
                 finished: Callable[[int], None] | None = None,
                 freeze: Callable[[int | None], None] | None = None) -> None:
        self.layout = layout
        self.render = render
        #: Called with the generation a breed runs from before it starts, and with None when it
        #: ends (the studio's RankBook.freeze: no rank changes under a breed).
        self.freeze = freeze
        #: Called with the generation a step ends on, before the step says it is done (the studio
        #: makes that generation's thumbnails then, so the page it opens comes at once).
        self.finished = finished
        self._lock = threading.Lock()
        self._state = JobState()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def state(self) -> JobState:
        with self._lock:
            return self._state

    def _update(self, **changes: object) -> None:
        with self._lock:
            self._state = replace(self._state, **changes)  # type: ignore[arg-type]

    def _watch(self, generation: int, record: RenderRecord) -> None:
        with self._lock:
            state = self._state
            if state.frozen is not None and generation <= state.frozen and record.status is not RenderStatus.RENDERED:
                return  # the generation bred from, found up to date: not the one the person waits for
            if state.generation != generation:
                total = len(self.layout.genome_ids(generation))
                state = replace(state, generation=generation, done=0, total=total)
            self._state = replace(state, done=min(state.done + 1, state.total))

    def _watch_export(self, record: RenderRecord) -> None:
        with self._lock:
            self._state = replace(self._state, done=min(self._state.done + 1, self._state.total))

    def start_next(self, measure: str | None = None) -> JobState:
        """Breed the next generation from the person's ranking, render and score it (``terravolve next``)."""
        latest = self.layout.latest_generation()
        return self._start(NEXT, lambda: next_generation(self.layout, measure=measure, render=self.render,
                                                         progress=False, watch=self._watch),
                           generation=latest + 1, total=len(self.layout.genome_ids(latest)), frozen=latest)

    def start_export(self, gid: str) -> JobState:
        """Render a genome at the run's size in final quality into exports/ (``terravolve export``),
        to set beside its picture; opens that comparison when done."""
        from terravolve.core.paths import parse_genome_id
        from terravolve.export.picture import export_pictures

        settings = replace(self.render, quality="final")
        generation, _ = parse_genome_id(gid)

        def run() -> tuple[int, str]:
            summary, _ = export_pictures(self.layout, [gid], settings, progress=False,
                                         on_record=self._watch_export)
            summary.raise_for_failures()
            return generation, f"/final/{gid}"
        return self._start(EXPORT, run, generation=generation, total=1)

    def start_steer(self, lever: Callable[[], Steered], opens: Callable[[Steered], str]) -> JobState:
        """Write a lever's generation (run.steering), then render and score it as ``next`` renders
        a new generation; opens the page ``opens`` names for it when done."""
        from terravolve.run.autopilot import render_and_score
        from terravolve.score import DEFAULT_MEASURE

        def run() -> tuple[int, str]:
            made = lever()
            render_and_score(self.layout, made.generation, DEFAULT_MEASURE, self.render, False,
                             lambda _: None, watch=self._watch)
            return made.generation, opens(made)
        return self._start(STEER, run)

    def start_autopilot(self, generations: int, measure: str) -> JobState:
        """Let ``measure`` rank and breed ``generations`` generations (``terravolve evolve``)."""
        def run() -> int:
            plan = evolve(self.layout, generations, measure, self.render, progress=False,
                          watch=self._watch, should_stop=self._stop.is_set)
            return self.layout.latest_generation() if not plan.finished else plan.target
        return self._start(AUTOPILOT, run, frozen=self.layout.latest_generation())

    def stop(self) -> JobState:
        """Ask the autopilot to stop after the generation it is rendering."""
        with self._lock:
            if self._state.running:
                self._stop.set()
                self._state = replace(self._state, stopping=True)
            return self._state

    def join(self, timeout: float | None = None) -> None:
        """Wait for the running step (tests, and the server on its way out)."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout)

    def _start(self, kind: StepKind, work: Callable[[], int | tuple[int, str]], generation: int | None = None,
               total: int = 0, frozen: int | None = None) -> JobState:
        with self._lock:
            if self._state.running:
                raise BusyError(f"a {self._state.kind} step is running; wait for it, or stop it")
            if frozen is not None and self.freeze is not None:
                self.freeze(frozen)  # before the step reads the ranking: a rank from now on is refused
            self._stop.clear()
            self._state = JobState(kind, running=True, generation=generation, total=total,
                                   serial=self._state.serial + 1, frozen=frozen)
            self._thread = threading.Thread(target=self._run, args=(work,), name=f"studio-{kind}",
                                            daemon=True)
            self._thread.start()
            return self._state

    def _run(self, work: Callable[[], int | tuple[int, str]]) -> None:
        try:
            changes = self._work(work)
        finally:
            if self._state.frozen is not None and self.freeze is not None:
                self.freeze(None)  # the ranks are free again before the page hears the step ended
        self._update(running=False, stopping=False, frozen=None, **changes)

    def _work(self, work: Callable[[], int | tuple[int, str]]) -> dict[str, object]:
        """Runs the step; what its end changes in the state (its result, or its error)."""
        try:
            result = work()
        except TerravolveError as exc:
            return {"error": error_lines(exc)}
        except Exception as exc:  # shown in the page, never swallowed; the traceback goes to the log
            log.exception("breeding failed")
            return {"error": error_lines(f"internal error: {type(exc).__name__}: {exc}")}
        number, opens = result if isinstance(result, tuple) else (result, f"/generation/{result}")
        if self.finished is not None:
            try:
                self.finished(number)
            except Exception:  # thumbnails are made on demand too: the step still succeeded
                log.exception("preparing generation %d's thumbnails failed", number)
        return {"result": number, "opens": opens}
