"""Exports: chosen genomes of any generation rendered at any size and quality into ``exports/``.

An export is a render like a generation's: a RenderJob (the scene generated from
the genome, POV-Ray sandboxed, the picture moved into place only when whole) with
its own cache key, so exporting the same id at the same size and quality again
renders nothing. Each picture is named by id, size and quality
(``exports/g0003-07-1920x1080-final.png``); its scene, log and key are in
``exports/.work/``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from terravolve import atomic
from terravolve.errors import SettingsError
from terravolve.genome import Genome
from terravolve.genome_xml import read_genome
from terravolve.keepers import genome_ids_of
from terravolve.paths import Layout
from terravolve.render.generation import _file_path, cores, run_jobs
from terravolve.render.job import RenderJob, RenderRecord, RenderSummary, write_settings
from terravolve.render.scene import QUALITIES, scene_text
from terravolve.render.settings import RenderSettings

#: What an export renders at unless told otherwise.
EXPORT_SIZE = (1920, 1080)
EXPORT_QUALITY = "final"


@dataclass(frozen=True)
class Export:
    """One exported picture."""

    id: str
    path: Path
    size: tuple[int, int]
    quality: str


def plan_exports(layout: Layout, ids: Iterable[str], settings: RenderSettings, threads: int = 1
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
        scene=_file_path(layout.export_scene_file(genome.id, size, quality)),
        output=_file_path(layout.export_file(genome.id, size, quality)),
        log=_file_path(layout.export_log_file(genome.id, size, quality)),
        key_file=_file_path(layout.export_key_file(genome.id, size, quality)),
        settings_dir=settings_dir, text=scene_text(genome, quality), size=size, quality=quality,
        timeout=settings.timeout, threads=threads, retries=settings.retries, sandbox=settings.sandbox)
        for genome in genomes]


def check_export_settings(settings: RenderSettings) -> None:
    """SettingsError (exit 3) for an unknown quality or an empty size."""
    size, quality = settings.size, settings.quality
    if quality not in QUALITIES:
        raise SettingsError(f"unknown quality {quality!r} (known: {', '.join(QUALITIES)})")
    if size[0] < 1 or size[1] < 1:
        raise SettingsError(f"picture size {size[0]}x{size[1]} is empty")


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


def export_pictures(layout: Layout, ids: Iterable[str], settings: RenderSettings, progress: bool = True,
                    on_record: Callable[[RenderRecord], None] | None = None
                    ) -> tuple[RenderSummary, list[Export]]:
    """Render the genomes ``ids`` into ``exports/`` at ``settings``' size and quality.

    What is up to date is skipped (status cached); failures are recorded, not
    raised (``raise_for_failures()`` on the summary makes them exit 4). Returns the
    summary and the exports, in the order of ``ids``.
    """
    ids = list(ids)
    threads = local_threads(settings, len(ids))
    jobs = plan_exports(layout, ids, settings, threads)
    workers = settings.jobs if threads == 1 else max(1, (settings.jobs or cores()) // threads)
    summary = run_jobs(jobs, workers, settings.backend, progress, on_record, settings.options,
                       label="export")
    failed = set(summary.failed)
    return summary, [Export(job.id, job.output, job.size, job.quality) for job in jobs if job.id not in failed]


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
