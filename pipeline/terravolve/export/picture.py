"""Exports: chosen genomes of any generation rendered at any size and quality into ``exports/``.

An export is a render like a generation's: a RenderJob (the scene generated from
the genome, POV-Ray sandboxed, the picture moved into place only when whole) with
its own cache key, so exporting the same id at the same size and quality again
renders nothing. Each picture is named by id, size and quality
(``exports/g0003-07-1920x1080-final.png``); its scene, log and key are in
``exports/.work/``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from terravolve.core import atomic
from terravolve.core.errors import RenderError, SettingsError, TerravolveError
from terravolve.core.images import read_linear_rgb, write_png
from terravolve.core.paths import Layout, output_path
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.rank.favourites import genome_ids_of
from terravolve.render.generation import cores, run_jobs
from terravolve.render.job import LIGHT, RenderJob, RenderRecord, RenderSummary, is_up_to_date, write_settings
from terravolve.render.manifest import RenderStatus
from terravolve.render.scene import TEMPLATE_NAME, render_template, scene_values, with_slopes
from terravolve.render.settings import RenderSettings, quality_of, size_problem
from terravolve.render.slopes import bound_slopes
from terravolve.render.tone import tone_map

#: What an export renders at unless told otherwise.


@dataclass(frozen=True)
class Export:
    """One exported picture."""

    id: str
    path: Path
    size: tuple[int, int]
    quality: str


def plan_exports(layout: Layout, ids: Iterable[str], settings: RenderSettings, *, threads: int = 1
                 ) -> list[RenderJob]:
    """One job per genome id (each a genome of the run, of any generation): absolute paths,
    POV-Ray's settings written, ``threads`` render threads each; the scene is written by the
    render itself.

    Raises:
        GenomeError: an id names no genome of the run (exit 3).
        SettingsError: an unknown quality or an empty size (exit 3).
    """
    check_export_settings(settings)
    size, quality = settings.size, settings.quality
    genomes = export_genomes(layout, ids)
    settings_dir = export_settings(layout)
    return [RenderJob(
        id=genome.id,
        scene=output_path(layout.export_scene_file(genome.id, size, quality)),
        output=output_path(layout.export_file(genome.id, size, quality)),
        log=output_path(layout.export_log_file(genome.id, size, quality)),
        key_file=output_path(layout.export_key_file(genome.id, size, quality)),
        settings_dir=settings_dir, text=export_text(layout, genome, quality), size=size, quality=quality,
        timeout=settings.timeout, threads=threads, retries=settings.retries, sandbox=settings.sandbox)
        for genome in genomes]


def export_text(layout: Layout, genome: Genome, quality: str) -> str:
    """An exported picture's scene: bounded by its terrain's measured slopes when its generation's
    render measured them (render/slopes.py), else by the envelope."""
    values = scene_values(genome, quality)
    return render_template(TEMPLATE_NAME, with_slopes(genome, values, bound_slopes(layout, genome, values), quality))


def check_export_settings(settings: RenderSettings) -> None:
    """SettingsError (exit 3) for an unknown quality or a size no render makes (RenderSettings
    checks both; settings made otherwise are checked again here)."""
    quality_of(settings.quality)
    problem = size_problem(settings.size)
    if problem is not None:
        raise SettingsError(problem)


def export_genomes(layout: Layout, ids: Iterable[str]) -> list[Genome]:
    """The genomes of the run named by ``ids`` (any generation; GenomeError, exit 3, for one it lacks)."""
    return [read_genome(layout.genome_file(gid)) for gid in genome_ids_of(layout, ids)]


def export_settings(layout: Layout) -> Path:
    """POV-Ray's settings for renders into ``exports/`` (written when they change): their folder."""
    atomic.make_dir(layout.export_work_dir)
    work = layout.export_work_dir.resolve()
    settings_dir = layout.export_povray_dir.resolve()
    # POV-Ray writes into a private folder in the work folder (terravolve.render.sandbox)
    write_settings(settings_dir, work, work)
    return settings_dir


def export_pictures(layout: Layout, ids: Iterable[str], settings: RenderSettings, *, progress: bool = True,
                    on_record: Callable[[RenderRecord], None] | None = None
                    ) -> tuple[RenderSummary, list[Export]]:
    """Render the genomes ``ids`` into ``exports/`` at ``settings``' size and quality.

    What is up to date is skipped (status cached); failures are recorded, not
    raised (``raise_for_failures()`` on the summary makes them exit 4). Returns the
    summary and the exports, in the order of ``ids``.

    On this machine, fewer pictures than cores are each cut into bands of rows
    (band_count), one single-threaded POV-Ray per band, and joined: measured faster
    than one POV-Ray on every core (+WT), see bench/export.py and docs/benchmarks.md.
    ``on_record`` hears of each whole picture, not of its bands.
    """
    ids = list(ids)
    jobs = plan_exports(layout, ids, settings)
    bands = band_count(settings, len(jobs), settings.size[1])
    if bands == 1:
        threads = local_threads(settings, len(ids))
        if threads > 1:
            jobs = [replace(job, threads=threads) for job in jobs]
        workers = settings.jobs if threads == 1 else max(1, (settings.jobs or cores()) // threads)
        summary = run_jobs(jobs, n_jobs=workers, backend=settings.backend, progress=progress, on_record=on_record, options=settings.options,
                           label="export")
    else:
        summary = render_in_bands(layout, jobs, bands, settings, progress, on_record)
    failed = set(summary.failed)
    return summary, [Export(job.id, job.output, job.size, job.quality) for job in jobs if job.id not in failed]


#: A band is at least this many rows: below it, parsing the scene once more per band costs
#: more than the band saves.
MIN_BAND_ROWS = 32

#: Bands per core a picture would share. A picture's rows cost unevenly (the sky and the
#: water little, the mountains most: the top half of a 1920x1080 final took 3.8 times the
#: CPU of the bottom half), so with one band per core one core waits for the other; with
#: more, the workers take the next band as they finish. Measured on 2 cores, quiet, an
#: experiment1 best at final: `terravolve export` at 1920x1080 in 2 bands 114 s, in 8 bands
#: 77 s; bench/export.py at 1920x1080, one POV-Ray +WT2 76 s, 4 bands 65 s, 8 bands 64 s,
#: 16 bands 65 s; at 960x540, four bands at a time, +WT2 23.1 s, 2 bands 28.9 s, 8 bands
#: 21.9 s, 16 bands 23.0 s.
BANDS_PER_CORE = 4


def band_count(settings: RenderSettings, pictures: int, height: int) -> int:
    """Into how many bands of rows each of ``pictures`` exports is cut: BANDS_PER_CORE for
    each core it would otherwise share with +WT (local_threads), while a band keeps
    MIN_BAND_ROWS rows; 1 where it would share none, and on a Dask cluster, whose workers
    each render one picture."""
    shared = local_threads(settings, pictures)
    if shared == 1:
        return 1
    return max(1, min(shared * BANDS_PER_CORE, height // MIN_BAND_ROWS))


def band_jobs(layout: Layout, job: RenderJob, count: int) -> list[RenderJob]:
    """``job``'s picture as ``count`` jobs of consecutive rows, each POV-Ray's light (HDR) of
    the whole frame with only its rows rendered, single-threaded, cached by its own key."""
    height = job.size[1]
    edges = [round(height * k / count) for k in range(count + 1)]
    bands = []
    for index in range(1, count + 1):
        light, log, key = layout.export_band_files(job.id, job.size, job.quality, index, count)
        bands.append(replace(job, id=light.stem, output=output_path(light), log=output_path(log),
                             key_file=output_path(key), threads=1, output_kind=LIGHT,
                             rows=(edges[index - 1] + 1, edges[index])))
    return bands


def render_in_bands(layout: Layout, jobs: list[RenderJob], count: int, settings: RenderSettings,
                    progress: bool, on_record: Callable[[RenderRecord], None] | None) -> RenderSummary:
    """Every picture of ``jobs`` not up to date rendered as ``count`` bands in parallel, then
    joined (join_bands); a picture with a failed band fails with that band's message."""
    records: list[RenderRecord] = []
    pending: dict[str, list[RenderJob]] = {}
    for job in jobs:
        if is_up_to_date(job):
            records.append(RenderRecord(job.id, RenderStatus.CACHED, 0.0, job.log))
            if on_record is not None:
                on_record(records[-1])
        else:
            pending[job.id] = band_jobs(layout, job, count)
    start = time.monotonic()
    bands = run_jobs([band for group in pending.values() for band in group], n_jobs=settings.jobs,
                     backend=settings.backend, progress=progress, options=settings.options, label="export", unit="band")
    by_id = {record.id: record for record in bands.records}
    for job in jobs:
        if job.id not in pending:
            continue
        done = [by_id[band.id] for band in pending[job.id]]
        bad = next((record for record in done if not record.ok), None)
        if bad is not None:
            record = RenderRecord(job.id, bad.status, round(time.monotonic() - start, 3), bad.log,
                                  f"band {bad.id}: {bad.message}", bad.warnings, bad.attempts)
        else:
            record = join_bands(job, pending[job.id], time.monotonic() - start,
                                warnings=tuple(w for r in done for w in r.warnings))
        records.append(record)
        if on_record is not None:
            on_record(record)
    return RenderSummary(sorted(records, key=lambda r: r.id))


def join_bands(job: RenderJob, bands: list[RenderJob], seconds: float, *, warnings: tuple[str, ...] = ()
               ) -> RenderRecord:
    """The bands' rows, in order, tone-mapped into ``job``'s picture (atomically, with the
    extended attributes of the picture it replaces) and its key; the bands' light removed."""
    try:
        rows = []
        for band in bands:
            assert band.rows is not None
            light = read_linear_rgb(band.output)
            if light.shape[:2] != (job.size[1], job.size[0]):
                raise RenderError(f"POV-Ray wrote {light.shape[1]}x{light.shape[0]}, not the frame's "
                                  f"{job.size[0]}x{job.size[1]}", band.output)
            rows.append(light[band.rows[0] - 1:band.rows[1]])
        write_png(job.output, tone_map(np.concatenate(rows)), atomic.user_attributes(job.output))
        atomic.write_text(job.key_file, job.key + "\n")
    except TerravolveError as exc:
        for band in bands:  # a damaged band is rendered again next time
            band.key_file.unlink(missing_ok=True)
        return RenderRecord(job.id, RenderStatus.FAILED, round(seconds, 3), job.log, str(exc), warnings)
    for band in bands:
        band.output.unlink(missing_ok=True)
        band.key_file.unlink(missing_ok=True)
    return RenderRecord(job.id, RenderStatus.RENDERED, round(seconds, 3), bands[0].log, "", warnings,
                        max(1, len(bands)))


def local_threads(settings: RenderSettings, count: int) -> int:
    """POV-Ray's render threads per export: on this machine, fewer pictures than cores share
    the cores out (one 1920x1080 export uses every core, +WT); on a Dask cluster, one (each
    worker renders on one core)."""
    if settings.backend == "dask" or count < 1:
        return 1
    return max(1, (settings.jobs or cores()) // count)


def list_exports(layout: Layout) -> list[Export]:
    """The run's exported pictures, sorted by name."""
    return [Export(gid, path, size, quality) for path, gid, size, quality in layout.export_files()]


def list_flyovers(layout: Layout) -> list[Export]:
    """The run's fly-over videos (``export --flyover``), sorted by name."""
    return [Export(gid, path, size, quality) for path, gid, size, quality in layout.flyover_files()]
