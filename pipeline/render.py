"""Rendering: POV-Ray turns each generation's scenes into pictures, safely and only once.

A render job is one scene → one 8-bit RGB PNG. POV-Ray runs headless and
single-threaded in its own process group, under a timeout, writing to a
hidden partial name that becomes the picture only on success. A key file
beside the picture (hash of scene text, size, quality and POV-Ray version)
makes reruns skip what is up to date; identical scenes in one generation
(elites, duplicates) render once and are copied.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from . import atomic
from .backends import BACKENDS, BackendOptions, TaskLost
from .errors import EvoscapeError, LayoutError, RenderError
from .genome import Genome
from .genome_xml import read_genome
from .manifest import (CACHED, COPIED, FAILED, RENDERED, ManifestEntry, read_render_manifest,
                       write_render_manifest)
from .paths import TEMPLATES_DIR, Layout, partial_picture
from .scene import QUALITIES, write_scenes
from .shard import Shard, ShardRow, read_shard_manifests, select, write_shard_manifest

POVRAY = "povray"
POVRAY_INCLUDE_DIR = Path("/usr/share/povray-3.7/include")
DEFAULT_SIZE = (320, 240)
LOG_TAIL_LINES = 12
DEFAULT_RETRIES = 1
#: Bumped when the way a scene becomes a picture changes (options, PNG cleaning).
RENDER_FORMAT = 1

#: Scene directives that would make POV-Ray read or write files other than the
#: scene: the template never writes them, so a scene holding one is refused.
FORBIDDEN_DIRECTIVE = re.compile(r"#\s*(fopen|fclose|read|write|system|shell)\b")
INCLUDE_DIRECTIVE = re.compile(r'#\s*include\s+"([^"]*)"')
ALLOWED_INCLUDES = frozenset({"functions.inc"})
GRADIENT_WARNING = re.compile(r"The maximum gradient found was [0-9.]+, but max_gradient of\s+the\s+"
                              r"isosurface was set to [0-9.]+\. The isosurface may contain holes!")

STATUSES = ("done", "copied", "skipped", "failed", "timeout")


@dataclass(frozen=True)
class RenderJob:
    """One picture to make; every path is absolute."""

    id: str
    scene: Path
    output: Path
    log: Path
    key_file: Path
    settings_dir: Path
    size: tuple[int, int] = DEFAULT_SIZE
    quality: str = "draft"
    timeout: float | None = None
    threads: int = 1
    #: POV-Ray runs again this many times after a non-zero exit (a timeout is final).
    retries: int = DEFAULT_RETRIES

    @property
    def key(self) -> str:
        return render_key(self.scene.read_text(encoding="utf-8"), self.size, self.quality)


@dataclass(frozen=True)
class RenderRecord:
    """What became of one job (never the picture itself)."""

    id: str
    status: str
    seconds: float
    log: Path
    message: str = ""
    warnings: tuple[str, ...] = ()
    #: How many times POV-Ray ran for it (0: skipped, copied, or refused before POV-Ray).
    attempts: int = 0

    @property
    def ok(self) -> bool:
        return self.status in ("done", "copied", "skipped")


@dataclass
class RenderSummary:
    """Every record of a generation's render, and which ids failed."""

    records: list[RenderRecord] = field(default_factory=list)

    @property
    def failed(self) -> list[str]:
        return sorted(r.id for r in self.records if not r.ok)

    def count(self, status: str) -> int:
        return sum(1 for r in self.records if r.status == status)

    def raise_for_failures(self) -> None:
        """RenderError naming each failed id with the tail of its log (exit 4)."""
        bad = sorted((r for r in self.records if not r.ok), key=lambda r: r.id)
        if bad:
            lines = [f"{len(bad)} of {len(self.records)} render(s) failed:"]
            for record in bad:
                lines.append(f"{record.id}: {record.status}: {record.message}")
            raise RenderError("\n".join(lines))


@lru_cache(maxsize=1)
def povray_version() -> str:
    """The first line of ``povray --version`` (part of every cache key)."""
    try:
        result = subprocess.run([POVRAY, "--version"], capture_output=True, text=True, timeout=30)
    except FileNotFoundError:
        raise RenderError("POV-Ray is not installed (run `make setup`)", POVRAY) from None
    for line in (result.stdout + result.stderr).splitlines():
        if line.startswith("POV-Ray"):
            return line.strip()
    raise RenderError("cannot tell POV-Ray's version from `povray --version`", POVRAY)


def render_key(text: str, size: tuple[int, int], quality: str) -> str:
    """The content address of a picture: same inputs, same key, same bytes."""
    digest = hashlib.sha256()
    for part in (f"format {RENDER_FORMAT}", povray_version(), f"{size[0]}x{size[1]}", quality, text):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def is_up_to_date(job: RenderJob, key: str | None = None) -> bool:
    """True when the picture exists and its key file names this very render."""
    try:
        stored = job.key_file.read_text(encoding="ascii").strip()
    except (FileNotFoundError, UnicodeDecodeError):
        return False
    return job.output.is_file() and stored == (key or job.key)


# ---- POV-Ray's settings ------------------------------------------------------

def io_restrictions_conf(scene_dir: Path, output_dir: Path) -> str:
    """povray.conf: POV-Ray may read its includes and the scenes, write only the pictures.

    POV-Ray reads it as ``$HOME/.povray/3.7/povray.conf``; the renderer runs
    POV-Ray with HOME set to the settings folder, so no user's own conf applies.
    """
    reads = [f"read* = {POVRAY_INCLUDE_DIR}", f"read* = {TEMPLATES_DIR}", f"read = {scene_dir}"]
    return "\n".join([
        "; Written by evoscape render: POV-Ray's file I/O for this folder's renders.",
        "[File I/O Security]",
        "restricted",
        "[Shellout Security]",
        "forbidden",
        "[Permitted Paths]",
        *reads,
        f"read+write = {output_dir}",
        "",
    ])


def render_ini() -> str:
    """Options every render shares (size, quality and files go on the command line)."""
    return "\n".join([
        "; Written by evoscape render.",
        f"Library_Path={POVRAY_INCLUDE_DIR}",
        f"Library_Path={TEMPLATES_DIR}",
        "Output_File_Type=N",
        "Bits_Per_Color=8",
        "Output_Alpha=off",
        "File_Gamma=sRGB",
        "Display=off",
        "Pause_When_Done=off",
        "Verbose=off",
        "Jitter=off",
        "",
    ])


def write_settings(settings_dir: Path, scene_dir: Path, output_dir: Path) -> None:
    """The ini and the I/O-restriction conf (rewritten only when they change)."""
    atomic.write_if_changed(settings_dir / "render.ini", render_ini().encode("utf-8"))
    conf = settings_dir / "home" / ".povray" / "3.7" / "povray.conf"
    atomic.write_if_changed(conf, io_restrictions_conf(scene_dir, output_dir).encode("utf-8"))


def check_scene(text: str, path: Path) -> None:
    """Refuse a scene that would read or write other files.

    POV-Ray 3.7's own restrictions are configured too, but some builds ignore
    the conf's [File I/O Security] setting, so the scene is checked first.
    """
    match = FORBIDDEN_DIRECTIVE.search(text)
    if match:
        raise RenderError(f"scene uses #{match[1]}: file and shell access are not allowed", path)
    for include in INCLUDE_DIRECTIVE.findall(text):
        if include not in ALLOWED_INCLUDES:
            raise RenderError(f"scene includes {include!r}: only {', '.join(sorted(ALLOWED_INCLUDES))} "
                              "may be included", path)


def povray_command(job: RenderJob, partial: Path) -> list[str]:
    quality = QUALITIES[job.quality]
    width, height = job.size
    command = [POVRAY, str(job.settings_dir / "render.ini"), "-D", f"+WT{job.threads}",
               f"+W{width}", f"+H{height}", f"+I{job.scene}", f"+O{partial}", "-GP"]
    command += [f"Declare={name}={value}" for name, value in quality.declarations().items()]
    if quality.antialias is None:
        command.append("-A")
    else:
        command += [f"+A{quality.antialias}", f"+R{quality.aa_depth}", "+AM2", "-J"]
    return command


def _povray_env(job: RenderJob) -> dict[str, str]:
    env = {key: os.environ[key] for key in ("PATH", "LANG", "LC_ALL") if key in os.environ}
    env["HOME"] = str(job.settings_dir / "home")
    env["POVINI"] = str(job.settings_dir / "render.ini")
    return env


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Ask Linux to kill POV-Ray if the worker that started it dies."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


# ---- PNG cleaning ------------------------------------------------------------

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Chunks POV-Ray fills with the render date and platform: dropped, so that the
#: same render gives the same bytes (POV-Ray 3.7 has no option to leave them out).
VOLATILE_CHUNKS = frozenset({b"tIME", b"tEXt", b"zTXt", b"iTXt"})


def strip_png_metadata(data: bytes) -> bytes:
    """The PNG without its time and text chunks; pixel data untouched."""
    if not data.startswith(PNG_SIGNATURE):
        raise RenderError("POV-Ray's output is not a PNG")
    out = [PNG_SIGNATURE]
    pos = len(PNG_SIGNATURE)
    while pos < len(data):
        if pos + 8 > len(data):
            raise RenderError("POV-Ray's PNG is truncated")
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        end = pos + 12 + length
        if end > len(data):
            raise RenderError("POV-Ray's PNG is truncated")
        if kind not in VOLATILE_CHUNKS:
            out.append(data[pos:end])
        pos = end
        if kind == b"IEND":
            break
    return b"".join(out)


# ---- one render --------------------------------------------------------------

def log_tail(log: Path, lines: int = LOG_TAIL_LINES) -> str:
    try:
        text = log.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return "(no log)"
    kept = [line for line in text.splitlines() if line.strip()]
    return " | ".join(kept[-lines:])


def _kill_group(process: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


def render_one(job: RenderJob) -> RenderRecord:
    """Render one job (or skip it when its picture is up to date); never raises for POV-Ray's failures."""
    start = time.monotonic()

    def record(status: str, message: str = "", warnings: tuple[str, ...] = (), attempts: int = 0
               ) -> RenderRecord:
        return RenderRecord(job.id, status, round(time.monotonic() - start, 3), job.log, message,
                            warnings, attempts)

    try:
        text = job.scene.read_text(encoding="utf-8")
        key = render_key(text, job.size, job.quality)
        if is_up_to_date(job, key):
            return record("skipped")
        check_scene(text, job.scene)
    except OSError as exc:
        return record("failed", f"cannot read the scene {job.scene}: {exc.strerror}")
    except EvoscapeError as exc:
        return record("failed", str(exc))

    partial = partial_picture(job.output)
    # a picture of an older scene must not outlive a failed render of the new one
    job.key_file.unlink(missing_ok=True)
    job.output.unlink(missing_ok=True)
    attempts = 0
    while True:
        attempts += 1
        try:
            returncode = _run_povray(job, partial)
        except subprocess.TimeoutExpired:
            return record("timeout", f"killed after {job.timeout:g} s; log: {log_tail(job.log)}",
                          attempts=attempts)
        # A crash (a signal, a full disk) may not recur: try again, a bounded number of times.
        if (returncode == 0 and partial.is_file()) or attempts > job.retries:
            break
    warnings = tuple(" ".join(m.split()) for m in GRADIENT_WARNING.findall(
        job.log.read_text(encoding="utf-8", errors="replace")))
    if returncode != 0 or not partial.is_file():
        partial.unlink(missing_ok=True)
        return record("failed", f"POV-Ray exit {returncode} ({attempts} attempt(s)); "
                      f"log: {log_tail(job.log)}", warnings, attempts)
    try:
        atomic.write_bytes(job.output, strip_png_metadata(partial.read_bytes()))
    except EvoscapeError as exc:
        return record("failed", f"{exc}; log: {log_tail(job.log)}", warnings, attempts)
    finally:
        partial.unlink(missing_ok=True)
    atomic.write_text(job.key_file, key + "\n")
    return record("done", warnings=warnings, attempts=attempts)


def _run_povray(job: RenderJob, partial: Path) -> int:
    """POV-Ray once, in its own process group, into ``partial``; its exit code.

    Raises:
        subprocess.TimeoutExpired: it ran past the job's timeout (the group is killed).
    """
    partial.unlink(missing_ok=True)
    with open(job.log, "wb") as log:
        process = subprocess.Popen(povray_command(job, partial), cwd=job.output.parent,
                                   env=_povray_env(job), stdin=subprocess.DEVNULL, stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True,
                                   preexec_fn=_die_with_parent if sys.platform == "linux" else None)
        try:
            return process.wait(timeout=job.timeout)
        except BaseException:
            _kill_group(process)
            partial.unlink(missing_ok=True)
            raise


# ---- a generation ------------------------------------------------------------

def plan_jobs(layout: Layout, genomes: Iterable[Genome], size: tuple[int, int] = DEFAULT_SIZE,
              quality: str = "draft", timeout: float | None = None, threads: int = 1) -> list[RenderJob]:
    """Write the scenes and POV-Ray's settings; one job per genome, absolute paths."""
    if quality not in QUALITIES:
        raise RenderError(f"unknown quality {quality!r} (known: {', '.join(QUALITIES)})")
    if size[0] < 1 or size[1] < 1:
        raise RenderError(f"picture size {size[0]}x{size[1]} is empty")
    genome_list = list(genomes)
    scenes = write_scenes(layout, genome_list, quality, only_stale=True)
    jobs = []
    for genome, scene in zip(genome_list, scenes):
        generation = genome.generation
        settings_dir = layout.povray_dir(generation).resolve()
        out_dir = layout.render_dir(generation).resolve()
        write_settings(settings_dir, out_dir, out_dir)
        jobs.append(RenderJob(
            id=genome.id, scene=scene.resolve(),
            output=layout.render_file(genome.id, ".png").resolve(),
            log=layout.render_file(genome.id, ".log").resolve(),
            key_file=layout.render_file(genome.id, ".key").resolve(),
            settings_dir=settings_dir, size=size, quality=quality, timeout=timeout, threads=threads))
    return jobs


def _copy_render(source: RenderJob, target: RenderJob) -> RenderRecord:
    """Give a duplicate scene the picture of its twin (same key, same bytes)."""
    start = time.monotonic()
    key = source.key_file.read_text(encoding="ascii").strip()
    if is_up_to_date(target, key):
        return RenderRecord(target.id, "skipped", 0.0, target.log)
    atomic.write_bytes(target.output, source.output.read_bytes())
    shutil.copyfile(source.log, target.log)
    atomic.write_text(target.key_file, key + "\n")
    return RenderRecord(target.id, "copied", round(time.monotonic() - start, 3), target.log,
                        f"same scene as {source.id}")


def keep_renamed_pictures(layout: Layout, generation: int,
                          jobs: list[RenderJob]) -> tuple[list[RenderRecord], list[RenderJob]]:
    """Pictures the user renamed to rank them (``1-<id>.png``) count as up to date.

    Their key file still sits under the plain id; a changed scene renders anew.
    """
    pictures = layout.pictures_by_id(generation)
    kept, rest = [], []
    for job in jobs:
        picture = pictures.get(job.id)
        if picture is not None and picture.resolve() != job.output and is_up_to_date(
                replace(job, output=picture.resolve())):
            kept.append(RenderRecord(job.id, "skipped", 0.0, job.log, f"kept as {picture.name}"))
        else:
            rest.append(job)
    return kept, rest


def reuse_earlier_renders(layout: Layout, jobs: list[RenderJob]) -> tuple[list[RenderRecord], list[RenderJob]]:
    """Copy pictures whose scene another generation of the run rendered already.

    An elite, or any child identical to an earlier genome, is never rendered
    twice in a run. Returns the records of the copies and the jobs still to run.
    """
    wanted = {}
    for job in jobs:
        if not is_up_to_date(job):
            try:
                wanted[job.id] = job.key
            except OSError:
                continue  # render_one reports the unreadable scene
    if not wanted:
        return [], jobs
    known: dict[str, Path] = {}
    own = {job.key_file for job in jobs}
    for key_file in sorted(layout.renders_dir.glob("gen-*/*.key")):
        if key_file.resolve() in own or not key_file.with_suffix(".png").is_file():
            continue
        try:
            known.setdefault(key_file.read_text(encoding="ascii").strip(), key_file)
        except (FileNotFoundError, UnicodeDecodeError):
            continue  # another shard is re-rendering that picture right now
    copies, rest = [], []
    for job in jobs:
        source = known.get(wanted.get(job.id, ""))
        try:
            picture = source.with_suffix(".png").read_bytes() if source is not None else None
        except FileNotFoundError:
            picture = None
        if source is None or picture is None:
            rest.append(job)
            continue
        start = time.monotonic()
        atomic.write_bytes(job.output, picture)
        if source.with_suffix(".log").is_file():
            shutil.copyfile(source.with_suffix(".log"), job.log)
        atomic.write_text(job.key_file, wanted[job.id] + "\n")
        copies.append(RenderRecord(job.id, "copied", round(time.monotonic() - start, 3), job.log,
                                   f"same scene as {source.stem} of {source.parent.name}"))
    return copies, rest


MANIFEST_STATUS = {"done": RENDERED, "copied": COPIED, "skipped": CACHED, "failed": FAILED, "timeout": FAILED}


def cores() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_jobs() -> int:
    """POV-Rays at once by default: one per core, plus one.

    POV-Ray's console front end idles about 0.6 s per picture (it polls its
    render thread); the extra worker renders meanwhile. Measured on 2 cores,
    16 draft pictures: 35.4 s with 2 workers, 31.4 s with 3.
    """
    return cores() + 1


def lost_record(lost: TaskLost[RenderJob]) -> RenderRecord:
    """A failed record for a render the parallel engine gave up on (workers kept dying, or none was left)."""
    return RenderRecord(lost.job.id, "failed", 0.0, lost.job.log, f"lost by the cluster: {lost.reason}")


def group_identical(jobs: Iterable[RenderJob]) -> list[list[RenderJob]]:
    """Jobs whose scenes render alike, together; groups in the order of their first job."""
    by_key: dict[str, list[RenderJob]] = {}
    for job in jobs:
        try:
            key = job.key
        except OSError:  # render_one reports the unreadable scene
            key = f"unreadable {job.id}"
        by_key.setdefault(key, []).append(job)
    return list(by_key.values())


def run_jobs(jobs: list[RenderJob], n_jobs: int | None = None, backend: str = "loky",
             progress: bool = True, on_record: Callable[[RenderRecord], None] | None = None,
             options: BackendOptions = BackendOptions()) -> RenderSummary:
    """Render every job through a backend; identical scenes render once."""
    try:
        parallel_map = BACKENDS[backend]
    except KeyError:
        raise RenderError(f"unknown render backend {backend!r} (known: {', '.join(BACKENDS)})") from None
    groups = group_identical(jobs)
    firsts = {group[0].id: group for group in groups}
    unique = [group[0] for group in groups]

    from tqdm import tqdm

    summary = RenderSummary()
    show = progress and sys.stderr.isatty()
    with tqdm(total=len(jobs), unit="picture", desc="render", disable=not show,
              dynamic_ncols=True) as bar:
        results: Iterator[RenderRecord | TaskLost[RenderJob]] = parallel_map(
            render_one, unique, n_jobs or default_jobs(), options)
        for answer in results:
            result = lost_record(answer) if isinstance(answer, TaskLost) else answer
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
    summary.records.sort(key=lambda r: r.id)
    return summary


def generation_genomes(layout: Layout, generation: int) -> list[Genome]:
    return [read_genome(path) for path in layout.genome_files(generation)]


def render_generation(layout: Layout, generation: int, jobs: int | None = None,
                      size: tuple[int, int] = DEFAULT_SIZE, quality: str = "draft",
                      timeout: float | None = None, backend: str = "loky",
                      progress: bool = True, options: BackendOptions = BackendOptions(),
                      shard: Shard | None = None) -> RenderSummary:
    """Render every genome of a generation (or one shard of it) to ``renders/gen-N/<id>.png``.

    Failed and timed-out renders are recorded, not raised; the others go on.
    Call ``raise_for_failures()`` on the result to turn failures into a
    RenderError (exit 4). A rerun renders only what is missing or stale.

    With ``shard`` only that shard's part is rendered and its manifest written
    (``shard-KK-of-NN.tsv``); the generation's ``renders.tsv`` is written once
    the shards' manifests together name every genome.
    """
    genomes = generation_genomes(layout, generation)
    planned = plan_jobs(layout, genomes, size, quality, timeout)
    if shard is not None:
        planned = [job for group in select(group_identical(planned), shard) for job in group]
    kept, planned = keep_renamed_pictures(layout, generation, planned)
    copies, pending = reuse_earlier_renders(layout, planned)
    summary = run_jobs(pending, jobs, backend, progress, options=options)
    summary.records = sorted(kept + copies + summary.records, key=lambda r: r.id)
    if shard is None:
        record_manifest(layout, generation, summary)
    else:
        write_shard_manifest(layout, generation, shard, [
            ShardRow(r.id, r.status, r.seconds, r.attempts) for r in summary.records])
        merge_shard_manifests(layout, generation, shard.count)
    return summary


def merge_shard_manifests(layout: Layout, generation: int, count: int) -> bool:
    """Write renders.tsv from the ``count`` shards' manifests once they name every genome.

    Every shard calls it after writing its own manifest, so the last one to
    finish sees them all. Returns whether renders.tsv was written.
    """
    rows = read_shard_manifests(layout, generation, count)
    if not set(layout.genome_ids(generation)) <= set(rows):
        return False
    records = [RenderRecord(row.id, row.status, row.seconds, layout.render_file(row.id, ".log"))
               for row in rows.values() if row.id in set(layout.genome_ids(generation))]
    record_manifest(layout, generation, RenderSummary(sorted(records, key=lambda r: r.id)))
    return True


def record_manifest(layout: Layout, generation: int, summary: RenderSummary) -> None:
    """Write renders.tsv; a picture found up to date keeps what made it earlier."""
    try:
        earlier = {e.id: e for e in read_render_manifest(layout, generation) or []}
    except LayoutError:
        earlier = {}  # a damaged manifest is only history: write it anew
    entries = []
    for record in summary.records:
        entry = ManifestEntry(record.id, MANIFEST_STATUS[record.status], record.seconds)
        if record.status == "skipped" and record.id in earlier:
            entry = earlier[record.id]
        entries.append(entry)
    write_render_manifest(layout, generation, entries)
