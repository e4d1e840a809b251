"""A generation's renders: plan the jobs, reuse what exists, dispatch the rest, record it."""

from __future__ import annotations

import itertools
import math
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import InputError, LayoutError, SettingsError, TerravolveError
from terravolve.core.paths import KEY_SUFFIX, LOG_SUFFIX, PICTURE_SUFFIX, PREVIEW_SUFFIX, Layout, output_path
from terravolve.core.png import is_whole_png
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.render.backends import BACKENDS, THREADS, BackendOptions, TaskLost, backend_map, local_workers
from terravolve.render.batch import BATCH_MAX_PIXELS, RenderBatch, RenderUnit, jobs_of, plan_units, render_unit
from terravolve.render.inputs import remember, scene_inputs, unchanged
from terravolve.render.job import (
    PICTURE,
    RenderJob,
    RenderRecord,
    RenderSummary,
    is_up_to_date,
    record_maker,
    render_one,
    write_settings,
)
from terravolve.render.manifest import ManifestEntry, RenderStatus, read_render_manifest, write_render_manifest
from terravolve.render.sandbox import remove_abandoned, require_sandbox
from terravolve.render.scene import scene_values
from terravolve.render.settings import (
    DEFAULT_RETRIES,
    DEFAULT_SIZE,
    Quality,
    RenderSettings,
    format_size,
    quality_of,
    size_problem,
)
from terravolve.render.shard import Shard, ShardRow, read_shard_manifests, select, write_shard_manifest
from terravolve.render.slopes import SlopeMap, cached_slopes, keep_slopes, measured, slope_map, write_bounded_scene


def plan_jobs(layout: Layout, genomes: Iterable[Genome], *, size: tuple[int, int] = DEFAULT_SIZE,
              quality: str = Quality.DRAFT, timeout: float | None = None, threads: int = 1,
              retries: int = DEFAULT_RETRIES, sandbox: bool = True) -> list[RenderJob]:
    """Write the scenes (from the genomes, always) and POV-Ray's settings; one job per genome, absolute paths.

    A genome whose terrain's slopes were measured (measure_slopes) is bounded by them.
    """
    quality_of(quality)
    problem = size_problem(size)
    if problem is not None:
        raise SettingsError(problem)
    jobs = []
    for genome in genomes:
        scene, text = write_bounded_scene(layout, genome, quality)
        generation = genome.generation
        settings_dir = layout.povray_dir(generation).resolve()
        work = layout.work_dir(generation).resolve()
        # POV-Ray writes into a private folder in the work folder (terravolve.render.sandbox)
        write_settings(settings_dir, work, work)
        jobs.append(RenderJob(
            id=genome.id, scene=output_path(scene),
            output=output_path(layout.picture_file(genome.id)),
            log=output_path(layout.log_file(genome.id)),
            key_file=output_path(layout.key_file(genome.id)),
            settings_dir=settings_dir, text=text, size=size, quality=quality, timeout=timeout,
            threads=threads, retries=retries, sandbox=sandbox))
    return jobs


def _copy_render(source: RenderJob, target: RenderJob) -> RenderRecord:
    """Give a duplicate scene the picture of its twin (same key, same bytes)."""
    start = time.monotonic()
    key = atomic.read_regular(source.key_file).decode("ascii").strip()
    if is_up_to_date(target, key):
        return RenderRecord(target.id, RenderStatus.CACHED, 0.0, target.log)
    atomic.write_bytes(target.output, atomic.read_regular(source.output), atomic.user_attributes(target.output))
    atomic.copy_file(source.log, target.log)
    atomic.write_text(target.key_file, key + "\n")
    return RenderRecord(target.id, RenderStatus.COPIED, round(time.monotonic() - start, 3), target.log,
                        f"same scene as {source.id}")


def adopt_renamed_pictures(layout: Layout, generation: int,
                          jobs: list[RenderJob]) -> tuple[list[RenderRecord], list[RenderJob]]:
    """Pictures the person renamed to rank them (``1-<id>.png``) count as up to date.

    Their key file still sits under the plain id; a changed scene renders anew,
    into the renamed file (so the picture keeps its name, and its tags).
    """
    pictures = layout.pictures_by_id(generation)
    kept, rest = [], []
    for job in jobs:
        picture = pictures.get(job.id)
        if picture is not None and output_path(picture) != job.output:
            renamed = replace(job, output=output_path(picture))
            if is_up_to_date(renamed):
                kept.append(RenderRecord(job.id, RenderStatus.CACHED, 0.0, job.log, f"kept as {picture.name}"))
            else:
                rest.append(renamed)
        else:
            rest.append(job)
    return kept, rest


def reuse_earlier_renders(layout: Layout, jobs: list[RenderJob]) -> tuple[list[RenderRecord], list[RenderJob]]:
    """Copy pictures whose scene another generation of the run rendered already.

    An elite, or any child identical to an earlier genome, is never rendered
    twice in a run. Returns the records of the copies and the jobs still to run.
    """
    wanted = {job.id: job.key for job in jobs if not is_up_to_date(job)}
    if not wanted:
        return [], jobs
    known: dict[str, Path] = {}
    own = {job.key_file for job in jobs}
    for key_file in layout.key_files():
        if output_path(key_file) in own or not is_whole_png(layout.picture_file(key_file.stem)):
            continue
        try:
            known.setdefault(atomic.read_regular(key_file).decode("ascii").strip(), key_file)
        except (OSError, InputError, UnicodeDecodeError):
            continue  # another shard is re-rendering that picture right now
    copies, rest = [], []
    for job in jobs:
        source = known.get(wanted.get(job.id, ""))
        try:
            picture = atomic.read_regular(layout.picture_file(source.stem)) if source is not None else None
        except (OSError, InputError):
            picture = None
        if source is None or picture is None:
            rest.append(job)
            continue
        start = time.monotonic()
        atomic.write_bytes(job.output, picture, atomic.user_attributes(job.output))
        if layout.log_file(source.stem).is_file():
            atomic.copy_file(layout.log_file(source.stem), job.log)
        atomic.write_text(job.key_file, wanted[job.id] + "\n")
        copies.append(RenderRecord(job.id, RenderStatus.COPIED, round(time.monotonic() - start, 3), job.log,
                                   f"same scene as {source.stem} of {layout.picture_file(source.stem).parent.name}"))
    return copies, rest



def cores() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_jobs() -> int:
    """POV-Rays at once by default: one per core, plus two.

    POV-Ray's console front end idles about 0.7 s per process (it polls its
    render thread), a quarter of a 320x240 draft's wall time; the extra workers
    render meanwhile. Measured on 2 cores, 16 experiment1 drafts, the counts
    alternating, best (median) of 4-5 rounds, load 3-4 with the runs themselves:
    at 320x240 21.7 s (24.7) with 3 workers, 20.2 s (22.9) with 4; at 160x120
    (batches) 7.98 (8.38) and 6.86 (7.93); at 48x36 2.15 (2.30) and 1.76 (2.03).
    Five measured no better than four (320x240 18.8 s against 18.5 s, 160x120
    6.87 against 6.34). An earlier measurement: 35.4 s with 2 workers, 31.4 s with 3.
    """
    return cores() + 2


def lost_records(lost: TaskLost[RenderUnit]) -> list[RenderRecord]:
    """Failed records for a unit of work the parallel engine gave up on (workers kept dying, or none was left)."""
    return [RenderRecord(job.id, RenderStatus.FAILED, 0.0, job.log, f"lost by the cluster: {lost.reason}")
            for job in jobs_of(lost.job)]


def group_identical(jobs: Iterable[RenderJob]) -> list[list[RenderJob]]:
    """Jobs whose scenes render alike, together; groups in the order of their first job."""
    by_key: dict[str, list[RenderJob]] = {}
    for job in jobs:
        by_key.setdefault(job.key, []).append(job)
    return list(by_key.values())


class _NoBar:
    """What run_jobs updates when no progress bar is shown (tqdm is not even imported)."""

    def update(self, n: int = 1) -> None:
        pass


@contextmanager
def _progress_bar(total: int, label: str, show: bool, unit: str = "picture") -> Iterator[_NoBar]:
    if not show:
        yield _NoBar()
        return
    from tqdm import tqdm

    with tqdm(total=total, unit=unit, desc=label, dynamic_ncols=True) as bar:
        yield bar


def _prepared(prepare: Callable[[RenderJob], RenderJob]) -> Callable[[RenderUnit], list[RenderRecord]]:
    """render_unit of the unit's jobs as ``prepare`` gives them."""
    def render(unit: RenderUnit) -> list[RenderRecord]:
        if isinstance(unit, RenderBatch):
            return render_unit(RenderBatch(tuple(prepare(job) for job in unit.jobs)))
        return render_unit(prepare(unit))
    return render


def run_jobs(jobs: list[RenderJob], *, n_jobs: int | None = None, backend: str = "loky",
             progress: bool = True, on_record: Callable[[RenderRecord], None] | None = None,
             options: BackendOptions = BackendOptions(), label: str = "render",
             batch_pixels: int = BATCH_MAX_PIXELS, unit: str = "picture",
             prepare: Callable[[RenderJob], RenderJob] | None = None,
             cost: Mapping[str, float] | None = None) -> RenderSummary:
    """Render every job through a backend; identical scenes render once (``label`` names the progress
    bar, ``unit`` what it counts: pictures, an export's bands, a fly-over's frames).

    On a backend that renders on this machine, small pictures (at most ``batch_pixels``;
    0: none) that are not up to date render in batches, one POV-Ray per batch and about
    one batch per worker (terravolve.render.batch); the progress bar advances by a
    batch's pictures when it ends.

    ``prepare`` (THREADS or serial only: it runs where the job renders, as it is begun) gives
    the job to render in place of a planned one (a scene bounded by slopes measured right
    before it). ``cost`` (id → an estimate of what its render costs) starts the dearest first,
    so the last to end are the cheapest and the cores stay busy to the end; a job without an
    estimate goes first.
    """
    try:
        parallel_map = backend_map(backend)
    except KeyError:
        raise SettingsError(f"unknown render backend {backend!r} (known: {', '.join(BACKENDS)})") from None
    groups = group_identical(jobs)
    firsts = {group[0].id: group for group in groups}
    unique = [group[0] for group in groups]
    # what is up to date is told here, in this process: no worker is started for it
    fresh = [job for job in unique if is_up_to_date(job)]
    fresh_ids = {job.id for job in fresh}
    pending = [job for job in unique if job.id not in fresh_ids]
    if any(job.sandbox for job in pending):
        require_sandbox()  # stop before any render when none can be sandboxed
    workers = n_jobs or default_jobs()
    local = local_workers(backend, workers)
    units: list[RenderUnit] = plan_units(pending, local, batch_pixels) if local is not None else list(pending)
    if cost is not None:
        units.sort(key=lambda u: -sum(cost.get(job.id, math.inf) for job in jobs_of(u)))
    func: Callable[[RenderUnit], list[RenderRecord]] = render_unit
    if prepare is not None:
        if backend not in (THREADS, "serial"):
            raise ValueError(f"a job prepared where it renders needs the threads or serial backend, not {backend!r}")
        func = _prepared(prepare)
    cached: list[list[RenderRecord] | TaskLost[RenderUnit]] = [
        [record_maker(job)(RenderStatus.CACHED)] for job in fresh]

    summary = RenderSummary()
    show = progress and sys.stderr.isatty()
    with _progress_bar(len(jobs), label, show, unit) as bar:
        results: Iterator[list[RenderRecord] | TaskLost[RenderUnit]] = itertools.chain(
            cached, parallel_map(func, units, workers, options) if units else ())
        for answer in results:
            for result in lost_records(answer) if isinstance(answer, TaskLost) else answer:
                group = firsts[result.id]
                done = [result]
                for twin in group[1:]:
                    if result.ok:
                        done.append(_copy_render(group[0], twin))
                    else:
                        done.append(replace(result, id=twin.id, log=twin.log))
                for item in done:
                    summary.records.append(item)
                    if on_record is not None:
                        on_record(item)
                    bar.update(1)
    # a render killed with its command leaves its private folder; the next render of the same
    # picture removes it, but a worker still dying then keeps it: by now it is gone. A picture
    # whose writer was killed mid-write leaves a hidden temporary beside it: old ones go too.
    for folder in sorted({job.scene.parent for job in unique}):
        remove_abandoned(folder)
    for folder in sorted({job.output.parent for job in unique}):
        atomic.remove_stale_temporaries(folder)
    summary.records.sort(key=lambda r: r.id)
    return summary


#: A preview is this fraction of its picture's width and height: 320x240 previews at 64x48,
#: rendered in batches (terravolve.render.batch) before the pictures themselves.
PREVIEW_SCALE = 5


def preview_jobs(layout: Layout, jobs: Iterable[RenderJob]) -> list[RenderJob]:
    """Fifth-size drafts (renders/gen-N/<id>.preview.png) of the pictures of ``jobs`` that do
    not exist yet, so a person sees every scene within seconds, long before its picture.

    None for a picture small enough to render in a batch itself (it comes as soon), or one that
    exists (a stale picture stays what the person sees until it is replaced). The preview is
    the picture's own scene, at a fifth of its size: what the measures score is the picture,
    never the preview.
    """
    previews = []
    for job in jobs:
        width, height = job.size
        if job.output_kind != PICTURE or width * height <= BATCH_MAX_PIXELS or job.output.exists():
            continue
        previews.append(replace(
            job, output=output_path(layout.preview_file(job.id)),
            log=output_path(layout.preview_work_file(job.id, LOG_SUFFIX)),
            key_file=output_path(layout.preview_work_file(job.id, KEY_SUFFIX)),
            size=(max(1, width // PREVIEW_SCALE), max(1, height // PREVIEW_SCALE)), quality=Quality.DRAFT,
            retries=0))
    return previews


def remove_previews(layout: Layout, generation: int, ids: Iterable[str] | None = None) -> None:
    """Remove the previews of ``ids`` (None: every preview of the generation), under any name.

    A preview a person renamed with a rank (``1-g0003-07.preview.png``, ranking it in a file
    manager) hands its name to its picture when the picture is written as ``<id>.png``: the
    picture becomes ``1-g0003-07.png`` (unless that name is taken), with the tags and rating the
    person gave the preview, so the ranking is kept. Until then (the picture failed, or the
    command was interrupted before it) the renamed preview stays: it is the person's ranking,
    handed on by the render that writes its picture.
    """
    wanted = None if ids is None else set(ids)
    for path, (rank, gid) in layout.preview_files(generation).items():
        if wanted is not None and gid not in wanted:
            continue
        if rank is not None and not _hand_rank_to_picture(path, layout.picture_file(gid)):
            continue
        path.unlink(missing_ok=True)


def _hand_rank_to_picture(preview: Path, picture: Path) -> bool:
    """Give ``picture`` (``<id>.png``) the renamed preview's name and its user attributes;
    whether the preview's rank is the picture's now (or was already: its name is taken)."""
    target = picture.with_name(preview.name.removesuffix(PREVIEW_SUFFIX) + PICTURE_SUFFIX)
    if os.path.lexists(target):
        return True
    if not picture.is_file() or picture.is_symlink():
        return False
    attributes = atomic.user_attributes(preview)
    try:
        atomic.set_user_attributes(picture, attributes)
        os.rename(picture, target)
    except (OSError, TerravolveError):  # a read-only folder: the ranking stays the person's to redo
        return False
    return True


#: What POV-Ray's statistics say of a frame's isosurface work: how many times it ran a function
#: (most of a landscape's cost; a count the machine's load does not move).
_FUNCTION_CALLS = re.compile(rb"Function VM calls:\s+([0-9]+)")


def function_calls(log: Path) -> int | None:
    """How many function calls POV-Ray's log of one frame counts, or None (no such line, no log)."""
    try:
        match = _FUNCTION_CALLS.search(atomic.read_regular(log))
    except (OSError, InputError):
        return None
    return None if match is None else int(match[1])


def local_backend(backend: str) -> str:
    """What a generation's renders on this machine run on: loky's choice (this machine, in
    parallel) renders from this process's threads (render.backends.thread_map), which only wait
    on their POV-Rays: no worker process is started (or its imports waited for) between the
    passes, and a picture's scene can be bounded by the slopes measured in its thread."""
    return THREADS if backend == "loky" else backend


def render_previews(layout: Layout, jobs: list[RenderJob], settings: RenderSettings,
                    on_preview: Callable[[Path], None] | None = None) -> dict[str, float]:
    """Render the previews of ``jobs`` (preview_jobs) on this machine; a failed one is only missing.

    Returns what each rendered preview cost POV-Ray (id → its function calls): a fifth-size
    frame of the same scene, so the pictures' costs in proportion (render_generation renders the
    dearest first).
    """
    previews = preview_jobs(layout, jobs)
    if len(previews) < 2 or local_workers(settings.backend, settings.jobs or default_jobs()) is None:
        return {}  # one picture is its own first picture; a cluster's renders come back whole

    def shown(record: RenderRecord) -> None:
        if record.ok and on_preview is not None:
            on_preview(layout.preview_file(record.id))

    # POV-Rays started from this process's threads: no worker process is started (and its
    # imports waited for) before the first preview; the pictures' workers start after them
    summary = run_jobs(previews, n_jobs=settings.jobs, backend=local_backend(settings.backend), progress=False,
                       on_record=shown, options=settings.options, label="preview")
    costs = {}
    for record in summary.records:
        calls = function_calls(record.log) if record.status == RenderStatus.RENDERED else None
        if calls is not None:
            costs[record.id] = float(calls)
    return costs


class SlopesWhereRendered:
    """Each picture's terrain measured in the threads that render the pictures (``prepare`` for
    run_jobs): before its picture, a thread renders its slope map (render/slopes.py) unless kept
    already, and one more, of the last picture in ``order`` whose map is not begun (so the last
    pictures begin without one, and the cores stay busy to the end); then it writes the scene
    bounded by them. The same pictures as measure_slopes then plan_jobs, without a pass (and its
    last, lone maps) between the previews and the pictures.

    ``planned`` holds the jobs rendered in place of the planned ones. A map that fails measures
    nothing (it is tried once): its picture keeps the envelope's bound, as planned.
    """

    def __init__(self, layout: Layout, genomes: Iterable[Genome], settings: RenderSettings,
                 order: Iterable[str] = ()) -> None:
        self.layout = layout
        self.settings = settings
        pictures: dict[int, dict[str, Path]] = {}
        self.genomes: dict[str, Genome] = {}
        for genome in genomes:
            if genome.generation not in pictures:
                pictures[genome.generation] = layout.pictures_by_id(genome.generation)
            if measured(genome) and genome.id not in pictures[genome.generation]:
                self.genomes[genome.id] = genome
        self.planned: dict[str, RenderJob] = {}
        self._lock = threading.Lock()
        self._terrain_locks: dict[str, threading.Lock] = {}  # terrains shared by genomes: one map
        self._tried: set[str] = set()
        self._ahead = [gid for gid in order if gid in self.genomes]  # maps not begun, in the pictures' order

    def _measure(self, genome: Genome) -> bool:
        """Whether the genome's terrain has kept slopes, its map rendered here if none was yet."""
        values = scene_values(genome, Quality.DRAFT)
        found = slope_map(self.layout, genome, values, sandbox=self.settings.sandbox, timeout=self.settings.timeout)
        with self._lock:
            terrain = self._terrain_locks.setdefault(found.key, threading.Lock())
        with terrain:
            if cached_slopes(self.layout, values) is not None:
                return True
            if found.key in self._tried:
                return False
            self._tried.add(found.key)
            return render_one(found.job).ok and keep_slopes(self.layout, found) is not None

    def prepare(self, job: RenderJob) -> RenderJob:
        genome = self.genomes.get(job.id)
        if genome is None or is_up_to_date(job):
            return job
        with self._lock:
            if job.id in self._ahead:
                self._ahead.remove(job.id)
        kept = self._measure(genome)
        with self._lock:
            later = self._ahead.pop() if self._ahead else None
        if later is not None:
            self._measure(self.genomes[later])
        if not kept:
            self.planned[job.id] = job
            return job
        scene, text = write_bounded_scene(self.layout, genome, job.quality)
        bounded = replace(job, scene=output_path(scene), text=text)
        self.planned[job.id] = bounded
        return bounded

    def bounded(self, job: RenderJob) -> RenderJob:
        """The job as rendered; a twin's (a copy of its first's picture) planned again, bounded."""
        if job.id in self.planned or job.id not in self.genomes:
            return self.planned.get(job.id, job)
        scene, text = write_bounded_scene(self.layout, self.genomes[job.id], job.quality)
        return replace(job, scene=output_path(scene), text=text)


def measure_slopes(layout: Layout, genomes: Iterable[Genome], settings: RenderSettings) -> int:
    """Measure the slopes of the genomes' terrains that have no picture yet and none measured
    (render/slopes.py), their slope maps rendered on the backend; how many were measured.

    A map that fails measures nothing: its genome keeps the envelope's bound.
    """
    maps: list[SlopeMap] = []
    keys = set()
    pictures: dict[int, dict[str, Path]] = {}
    for genome in genomes:
        if genome.generation not in pictures:
            pictures[genome.generation] = layout.pictures_by_id(genome.generation)
        if not measured(genome) or genome.id in pictures[genome.generation]:
            continue
        values = scene_values(genome, Quality.DRAFT)
        if cached_slopes(layout, values) is not None:
            continue
        found = slope_map(layout, genome, values, sandbox=settings.sandbox, timeout=settings.timeout)
        if found.key not in keys:  # twins: one map
            keys.add(found.key)
            maps.append(found)
    if not maps:
        return 0
    by_id = {m.job.id: m for m in maps}
    summary = run_jobs([m.job for m in maps], n_jobs=settings.jobs, backend=settings.backend, progress=False,
                       options=settings.options, label="slopes", batch_pixels=0)
    return sum(1 for record in summary.records if record.ok and keep_slopes(layout, by_id[record.id]) is not None)


def generation_genomes(layout: Layout, generation: int) -> list[Genome]:
    return [read_genome(path) for path in layout.genome_files(generation)]


def _picture_size(path: Path) -> str:
    from terravolve.core.errors import ImageError
    from terravolve.core.images import image_size

    try:
        return format_size(image_size(path))
    except ImageError:
        return "unreadable"


def refuse_replacing(layout: Layout, generation: int, jobs: list[RenderJob], settings: RenderSettings) -> None:
    """Refuse to render over any picture of ``jobs`` that exists (a person ranked or is ranking them).

    Raises:
        SettingsError: naming the generation, the pictures' size and the settings asked for (exit 3).
    """
    stale = [job for job in jobs if job.output.is_file() and not is_up_to_date(job)]
    if not stale:
        return
    sizes = sorted({_picture_size(job.output) for job in stale})
    wanted = f"{format_size(settings.size)} {settings.quality}"
    differs = (f"its pictures are {', '.join(sizes)}, not {wanted}" if sizes != [format_size(settings.size)]
               else f"{len(stale)} of its pictures were not rendered as {wanted} from these genomes")
    raise SettingsError(
        f"generation {generation} has your ranking (or waits for it) and {differs}: it is not "
        f"rendered again, which would change what you ranked; set the run's to its pictures' "
        f"(`terravolve settings --size WxH --quality Q`) or render it yourself (`terravolve render {generation}`)",
        layout.render_dir(generation))


def render_generation(layout: Layout, generation: int, *, settings: RenderSettings = RenderSettings(),
                      progress: bool = True, shard: Shard | None = None,
                      on_record: Callable[[RenderRecord], None] | None = None,
                      never_replace: bool = False, preview: bool = False,
                      on_preview: Callable[[Path], None] | None = None) -> RenderSummary:
    """Render every genome of a generation (or one shard of it) to ``renders/gen-N/<id>.png``.

    Failed and timed-out renders are recorded, not raised; the others go on.
    Call ``raise_for_failures()`` on the result to turn failures into a
    RenderError (exit 4). A rerun renders only what is missing or stale.

    With ``shard`` only that shard's part is rendered and its manifest written
    (``.work/shard-KK-of-NN.tsv``); the generation's ``renders.tsv`` is written once
    the shards' manifests together name every genome.

    ``on_record`` is called once per picture as it is done (kept, copied or rendered),
    for progress shown elsewhere than on the terminal.

    The caller records the settings as the run's (terravolve.run.settings.record_render_settings):
    rendering writes only pictures and manifests.

    With ``never_replace`` (a generation a person ranks) only missing pictures are
    rendered: one that exists but is stale is refused (refuse_replacing), never replaced.

    With ``preview`` (a person waits for the pictures) the missing pictures larger than a
    batch's are first rendered as previews (preview_jobs), each ``renders/gen-N/<id>.preview.png``
    until its picture is written (``on_preview`` is told of each); a shard renders none.
    """
    atomic.remove_stale_temporaries(layout.genomes_dir)  # a killed breed's staged generation
    genomes = generation_genomes(layout, generation)
    # the genomes whose pictures are up to date by what their scenes were made of: no scene
    # generated (render/inputs.py); the others are planned
    unchanged_records = [] if shard is not None else recognise_unchanged(layout, generation, genomes, settings)
    recognised = {record.id for record in unchanged_records}

    def plan(chosen: list[Genome]) -> list[RenderJob]:
        return plan_jobs(layout, chosen, size=settings.size, quality=settings.quality, timeout=settings.timeout,
                         retries=settings.retries, sandbox=settings.sandbox)

    planned = plan([genome for genome in genomes if genome.id not in recognised])
    to_remember = list(planned)
    if shard is not None:
        planned = [job for group in select(group_identical(planned), shard) for job in group]
    kept, planned = adopt_renamed_pictures(layout, generation, planned)
    if never_replace:
        refuse_replacing(layout, generation, planned, settings)
    copies, pending = reuse_earlier_renders(layout, planned)
    if on_record is not None:
        for record in unchanged_records + kept + copies:
            on_record(record)

    by_id = {genome.id: genome for genome in genomes}
    rendered_as: Callable[[RenderJob], RenderJob] = lambda job: job  # noqa: E731 - the job a picture rendered
    remembered: set[str] = set()
    pending_by_id = {job.id: job for job in pending}

    def done(record: RenderRecord) -> None:
        if preview:
            remove_previews(layout, generation, [record.id])  # the picture (or its failure) is there
        job = pending_by_id.get(record.id)
        if record.ok and job is not None and record.id in by_id:  # remembered while the others render
            remember_inputs(layout, [by_id[record.id]], [rendered_as(job)], settings)
            remembered.add(record.id)
        if on_record is not None:
            on_record(record)

    try:  # the previews go however the command ends (an interrupt during them, or the pictures)
        costs: dict[str, float] = {}
        if preview and shard is None:
            costs = render_previews(layout, pending, settings, on_preview)
        # the new pictures' terrains measured (after the previews a person waits for, which keep
        # the envelope's bound), so they render with their own bound
        ids = {job.id for job in pending}
        chosen = [genome for genome in genomes if genome.id in ids]
        backend = local_backend(settings.backend)
        if backend in (THREADS, "serial"):  # measured in each picture's thread, right before it
            order = sorted((job.id for job in pending), key=lambda gid: -costs.get(gid, math.inf))  # as run_jobs begins them
            slopes = SlopesWhereRendered(layout, chosen, settings, order)
            rendered_as = slopes.bounded
            summary = run_jobs(pending, n_jobs=settings.jobs, backend=backend, progress=progress, on_record=done,
                               options=settings.options, prepare=slopes.prepare, cost=costs or None)
            rendered = {job.id: slopes.bounded(job) for job in pending}
            to_remember = [rendered.get(job.id, job) for job in to_remember]
        else:  # a cluster: the maps' pass, then the pictures'
            if measure_slopes(layout, chosen, settings):
                pending = plan(chosen)
                replanned = {job.id: job for job in pending}
                to_remember = [replanned.get(job.id, job) for job in to_remember]
                pending_by_id.update(replanned)
            summary = run_jobs(pending, n_jobs=settings.jobs, backend=backend, progress=progress,
                               on_record=done, options=settings.options)
    finally:
        if preview:
            remove_previews(layout, generation)
    summary.records = sorted(unchanged_records + kept + copies + summary.records, key=lambda r: r.id)
    remember_inputs(layout, genomes, [job for job in to_remember if job.id not in remembered], settings)
    if shard is None:
        record_manifest(layout, generation, summary, quality=settings.quality)
    else:
        write_shard_manifest(layout, generation, shard, [
            ShardRow(r.id, r.status, r.seconds, r.attempts) for r in summary.records])
        merge_shard_manifests(layout, generation, shard.count, quality=settings.quality)
    return summary


def recognise_unchanged(layout: Layout, generation: int, genomes: Iterable[Genome],
                        settings: RenderSettings) -> list[RenderRecord]:
    """Cached records of the genomes whose pictures are up to date by what their scenes were made
    of (render/inputs.py), their scenes not generated; a picture renamed with a rank counts too."""
    pictures = layout.pictures_by_id(generation)
    records = []
    for genome in genomes:
        picture = pictures.get(genome.id)
        if picture is not None and unchanged(layout, genome, picture, settings.size, settings.quality):
            message = "" if picture == layout.picture_file(genome.id) else f"kept as {picture.name}"
            records.append(RenderRecord(genome.id, RenderStatus.CACHED, 0.0, output_path(layout.log_file(genome.id)),
                                        message))
    return records


def remember_inputs(layout: Layout, genomes: Iterable[Genome], jobs: Iterable[RenderJob],
                    settings: RenderSettings) -> None:
    """Remember what the scenes of the planned jobs' pictures were made of, where they are up to
    date now (rendered, copied or found so), so the next render tells them without their scenes."""
    by_id = {genome.id: genome for genome in genomes}
    for job in jobs:
        genome = by_id.get(job.id)
        if genome is not None and job.output_kind == PICTURE:
            remember(layout, job, scene_inputs(layout, genome, settings.size, settings.quality))


def merge_shard_manifests(layout: Layout, generation: int, count: int, *, quality: str | None = None) -> bool:
    """Write renders.tsv from the ``count`` shards' manifests once they name every genome.

    Every shard calls it after writing its own manifest, so the last one to
    finish sees them all; ``quality`` is the shards' (they render with the run's
    settings). Returns whether renders.tsv was written.
    """
    rows = read_shard_manifests(layout, generation, count)
    if not set(layout.genome_ids(generation)) <= set(rows):
        return False
    records = [RenderRecord(row.id, row.status, row.seconds, layout.log_file(row.id))
               for row in rows.values() if row.id in set(layout.genome_ids(generation))]
    record_manifest(layout, generation, RenderSummary(sorted(records, key=lambda r: r.id)), quality=quality)
    return True


def record_manifest(layout: Layout, generation: int, summary: RenderSummary, *, quality: str | None = None) -> None:
    """Write renders.tsv; a picture found up to date keeps what made it earlier.

    ``quality`` is the one the pictures were rendered in (a picture up to date has it too: its
    render key holds the quality); it is recorded for every picture there is, not for failures.
    """
    try:
        earlier = {e.id: e for e in read_render_manifest(layout, generation) or []}
    except (LayoutError, InputError):
        earlier = {}  # a damaged manifest is only history: write it anew
    entries = []
    for record in summary.records:
        made = quality if record.ok else None
        entry = ManifestEntry(record.id, record.status.recorded, record.seconds, made)
        if record.status == RenderStatus.CACHED and record.id in earlier:
            entry = replace(earlier[record.id], quality=made)
        entries.append(entry)
    write_render_manifest(layout, generation, entries)
