"""Small pictures in batches: one sandboxed POV-Ray renders several scenes as the frames of one animation.

POV-Ray 3.7's console front end idles about 0.6 s per process (it polls its
back end with short sleeps between its phases), so a small picture costs
several times its CPU time in wall time. Rendered as the frames of one
animation, pictures share that fixed cost: a generated batch scene whose frame
number selects each picture's own scene file (``#switch (frame_number)``,
``#case (k) #include``). bench/frames.py and bench/render.py measure it.

A batch keeps what :func:`~terravolve.render.job.render_one` promises for each
of its pictures:

* what POV-Ray reads is each picture's scene file, written from its genome and
  checked right before, as render_one writes it; the batch scene only chooses it;
* POV-Ray runs in the same sandbox, in a process group of its own that dies with
  the worker, writing only a private folder;
* each frame becomes its own picture (the same bytes as a render of its own),
  written atomically with its cache key and its log (POV-Ray's words about that
  frame) as soon as POV-Ray has moved on to the next frame;
* each frame may take the job's timeout (POV-Ray is killed when one frame runs
  past it: that picture times out, as it would alone);
* when POV-Ray fails (a scene it cannot parse, a crash, a kill), the pictures
  of the batch that have none yet are rendered one per process by render_one,
  so each failure is reported by its id with the message a single render gives,
  and the batch's good pictures are kept.

Progress advances per picture when its batch ends (a backend yields the records
of a unit of work together).
"""

from __future__ import annotations

import re
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TypeVar

from terravolve.core import atomic
from terravolve.core.errors import TerravolveError
from terravolve.core.paths import BATCH_LABEL, BatchFiles
from terravolve.render.backends import stop_if_abandoned
from terravolve.render.job import (
    PICTURE,
    Prepared,
    RenderJob,
    RenderRecord,
    deliver,
    is_up_to_date,
    job_limits,
    kill_group,
    povray_command,
    prepare_render,
    record_maker,
    relative_to_output,
    render_one,
    start_povray,
    timeout_message,
)
from terravolve.render.manifest import RenderStatus
from terravolve.render.sandbox import folder_overflow, private_folder

T = TypeVar("T")

#: Pictures of at most this many pixels render in batches. Measured with bench/render.py --sizes
#: on a shared 2-core machine (16 experiment1 draft pictures; batches and one POV-Ray per
#: picture alternating, best of 2-5, load average 2-7): one at a time, batches were 2.04x
#: faster at 48x36, 1.90x at 80x60, 1.41x at 120x90, 1.44x at 160x120 and 1.13x at 320x240;
#: three at a time (the default on 2 cores, where one POV-Ray's idle waits already overlap
#: another's work) 1.52x, 1.00-1.23x, 1.03-1.18x, 1.04-1.09x and 0.83x. At 320x240 the
#: frames' own work hides the idle time, and a batch that ends late (its frames happen to
#: cost more) leaves a core idle where single pictures would have been shared out.
BATCH_MAX_PIXELS = 160 * 120
#: The fewest pictures a batch holds (one alone is a plain render).
MIN_BATCH_FRAMES = 2
#: Seconds between looks at POV-Ray's log for the frame it has started.
FRAME_POLL = 0.05
#: The line POV-Ray's front end prints as it starts a frame of an animation.
FRAME_START = re.compile(rb"^Rendering frame ([0-9]+) of ([0-9]+)[ \t\r]*\n", re.MULTILINE)


@dataclass(frozen=True)
class RenderBatch:
    """Pictures one POV-Ray renders as the frames of one animation, frame k the k-th job."""

    jobs: tuple[RenderJob, ...]


#: One unit of the backends' work: a picture of its own, or a batch of them.
RenderUnit = RenderJob | RenderBatch


def jobs_of(unit: RenderUnit) -> tuple[RenderJob, ...]:
    return unit.jobs if isinstance(unit, RenderBatch) else (unit,)


def render_unit(unit: RenderUnit) -> list[RenderRecord]:
    """Render a unit of work: one record per picture, in the unit's order."""
    return render_batch(unit) if isinstance(unit, RenderBatch) else [render_one(unit)]


# ---- which pictures go together ----------------------------------------------

def batchable(job: RenderJob, max_pixels: int = BATCH_MAX_PIXELS) -> bool:
    """A whole picture of at most ``max_pixels`` (not data, not a band of rows)."""
    return job.output_kind == PICTURE and job.rows is None and job.size[0] * job.size[1] <= max_pixels


def _run_settings(job: RenderJob) -> tuple[object, ...]:
    """What one POV-Ray run shares with every frame: folders, command line, limits."""
    return (job.scene.parent, job.settings_dir, job.size, job.quality, job.threads, job.sandbox,
            job.timeout, job.retries)


def split_evenly(items: Sequence[T], parts: int) -> list[tuple[T, ...]]:
    """``items`` in ``parts`` runs of consecutive items whose lengths differ by at most one."""
    size, extra = divmod(len(items), parts)
    runs: list[tuple[T, ...]] = []
    start = 0
    for index in range(parts):
        end = start + size + (1 if index < extra else 0)
        runs.append(tuple(items[start:end]))
        start = end
    return runs


def plan_units(jobs: Sequence[RenderJob], workers: int, max_pixels: int = BATCH_MAX_PIXELS) -> list[RenderUnit]:
    """The work of ``jobs`` for ``workers`` rendering at once on this machine.

    The small pictures that are not up to date go in batches, about one per worker
    and each of at least MIN_BATCH_FRAMES frames (fewer batches when there are too
    few pictures); every other job stays a unit of its own. Units come in the order
    of their first job.
    """
    groups: dict[tuple[object, ...], list[int]] = {}
    for index, job in enumerate(jobs):
        if batchable(job, max_pixels) and not is_up_to_date(job):
            groups.setdefault(_run_settings(job), []).append(index)
    batch_at: dict[int, RenderBatch] = {}  # a batch, at the place of its first job
    batched: set[int] = set()
    for group in groups.values():
        count = min(max(1, workers), len(group) // MIN_BATCH_FRAMES)
        for run in (split_evenly(group, count) if count else []):
            batch_at[run[0]] = RenderBatch(tuple(jobs[index] for index in run))
            batched.update(run)
    return [batch_at[index] if index in batch_at else job
            for index, job in enumerate(jobs) if index in batch_at or index not in batched]


# ---- one batch ----------------------------------------------------------------

def batch_scene_text(includes: Sequence[str]) -> str:
    """The animation's scene: frame k (from 1) includes the k-th scene file, named as POV-Ray
    finds it from its working folder (each scene file has its own #version and includes)."""
    lines = ["// Written by terravolve render: each frame of this animation is one picture's scene.",
             "#version 3.7;", "#switch (frame_number)"]
    lines += [f'#case ({frame}) #include "{name}" #break' for frame, name in enumerate(includes, start=1)]
    lines += ['#else #error "no scene for this frame"', "#end", ""]
    return "\n".join(lines)


def animation_options(frames: int) -> list[str]:
    """POV-Ray's options for frames 1 to ``frames``, the clock at 0 in each as in a picture alone."""
    return ["+KFI1", f"+KFF{frames}", "+KI0", "+KF0"]


def frame_starts(log: bytes, frames: int) -> dict[int, int]:
    """Where in POV-Ray's log each frame begun so far starts (frame → offset of its first line)."""
    starts: dict[int, int] = {}
    for match in FRAME_START.finditer(log):
        number, total = int(match[1]), int(match[2])
        if total == frames and 1 <= number <= frames:
            starts.setdefault(number, match.start())
    return starts


def frame_log(log: bytes, starts: dict[int, int], number: int) -> bytes:
    """A frame's own log: POV-Ray's banner, then what it printed from that frame's start to the next's."""
    if not starts:
        return log
    header = log[:min(starts.values())]
    later = [offset for frame, offset in starts.items() if frame > number]
    return header + log[starts[number]:min(later) if later else len(log)]


def render_batch(batch: RenderBatch) -> list[RenderRecord]:
    """Render a batch's pictures with one POV-Ray (each one skipped when up to date); never
    raises for POV-Ray's failures: the pictures it did not make are rendered one by one."""
    start = time.monotonic()
    records: dict[str, RenderRecord] = {}
    ready: list[tuple[RenderJob, Prepared]] = []
    for job in batch.jobs:
        prepared = prepare_render(job, record_maker(job, start))
        if isinstance(prepared, RenderRecord):
            records[job.id] = prepared
        else:
            ready.append((job, prepared))
    if len(ready) >= MIN_BATCH_FRAMES:
        try:
            with private_folder(ready[0][0].scene.parent, BATCH_LABEL) as folder:
                _render_frames(ready, BatchFiles(folder), start, records)
        except TerravolveError:
            pass  # the batch could not run (no room for its folder): each picture alone tells why
    for job, _ in ready:
        if job.id not in records:
            records[job.id] = render_one(job)
    return [records[job.id] for job in batch.jobs]


def _render_frames(ready: list[tuple[RenderJob, Prepared]], files: BatchFiles, start: float,
                   records: dict[str, RenderRecord]) -> None:
    """POV-Ray on the batch scene; each frame's picture into place as soon as POV-Ray starts the
    next. Fills ``records`` with the pictures made and the one that ran past the timeout."""
    jobs = [job for job, _ in ready]
    frames = len(jobs)
    first = jobs[0]
    atomic.write_text(files.scene, batch_scene_text([relative_to_output(job.scene, files.output) for job in jobs]))
    command = povray_command(replace(first, scene=files.scene), files.output) + animation_options(frames)
    begun = {1: start}  # frame → when POV-Ray was seen starting it
    log = b""
    done = 0  # frames whose pictures are in place

    def finish(until: int) -> None:
        nonlocal done
        starts = frame_starts(log, frames)
        for number in range(done + 1, until + 1):
            job, prepared = ready[number - 1]
            if number in starts:  # else POV-Ray's log lost track: the picture is made alone
                atomic.write_bytes(job.log, frame_log(log, starts, number))
                result = deliver(job, files.frame(number, frames), prepared, record_maker(job, begun[number]))
                if result.ok:
                    records[job.id] = result
            done = number

    with atomic.create_new(files.log) as writer, open(files.log, "rb") as reader:
        process = start_povray(first, command, files.folder, writer, frames)
        limits = job_limits(first, frames)
        try:
            while True:
                try:
                    returncode: int | None = process.wait(timeout=FRAME_POLL)
                except subprocess.TimeoutExpired:
                    returncode = None
                    stop_if_abandoned()  # the command stopped waiting: POV-Ray is killed below
                log += reader.read()
                current = max(frame_starts(log, frames), default=1)
                now = time.monotonic()
                for number in range(max(begun) + 1, current + 1):
                    begun[number] = now
                if returncode is not None:
                    # all done, or POV-Ray stopped at the frame it was on: the others are left alone
                    finish(frames if returncode == 0 else current - 1)
                    return
                finish(current - 1)
                if folder_overflow(files.folder, limits) is not None:
                    kill_group(process)  # the pictures it did not make are rendered alone, and each says so
                    return
                if first.timeout is not None and now - begun[current] > first.timeout:
                    kill_group(process)
                    log += reader.read()
                    starts = frame_starts(log, frames)
                    finish(max(starts, default=1) - 1)
                    if done < current:  # it had not finished when it was killed
                        job = jobs[current - 1]
                        atomic.write_bytes(job.log, frame_log(log, starts, current))
                        records[job.id] = record_maker(job, begun[current])(
                            RenderStatus.TIMEOUT, timeout_message(job), attempts=1)
                    return
        except BaseException:
            kill_group(process)
            raise
