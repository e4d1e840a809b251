"""One render job: POV-Ray turns a scene into a picture, safely and only once.

A render job is one scene → one 8-bit sRGB PNG. The scene text is generated
from the genome when the job is planned and written to the scene file right
before POV-Ray reads it: a ``.pov`` on disk is never trusted. POV-Ray runs
headless and single-threaded in its own process group, under a timeout, inside
the sandbox of :mod:`terravolve.render.sandbox`, writing linear light (Radiance
HDR) into a private folder; render/tone.py's tone curve makes the picture, which
is moved into place only on success. A key file beside the picture (hash of
scene text, size, quality and POV-Ray version) makes reruns skip what is up to
date; identical scenes in one generation (elites, duplicates) render once and
are copied.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import BinaryIO

from terravolve.core import atomic
from terravolve.core.errors import InputError, RenderError, TerravolveError
from terravolve.core.filestat import file_version
from terravolve.core.paths import (
    PovraySettings,
    parse_ranked_picture,
    povray_version_file,
    rendered_data,
    rendered_light,
)
from terravolve.core.png import is_whole_png
from terravolve.render.backends import orphaned, stop_if_abandoned
from terravolve.render.manifest import RenderStatus
from terravolve.render.sandbox import (
    PovrayLimits,
    apply_limits,
    bwrap_command,
    folder_overflow,
    povray_limits,
    private_folder,
    require_sandbox,
)
from terravolve.render.scene import PRESETS
from terravolve.render.settings import DEFAULT_RETRIES, DEFAULT_SIZE, Quality, quality_of

POVRAY = "povray"
POVRAY_INCLUDE_DIR = Path("/usr/share/povray-3.7/include")
LOG_TAIL_LINES = 12
#: The most of a log's tail an error message carries (the message names the log file).
LOG_TAIL_CHARS = 300
#: One of POV-Ray's progress banners in its log.
_BANNER = re.compile(r"=+ \[[^\]]*\] =+")
#: Bumped when the way a scene becomes a picture changes (options, PNG cleaning).
RENDER_FORMAT = 2

#: Scene directives that would make POV-Ray read or write files other than the
#: scene: the template never writes them, so a scene holding one is refused.
FORBIDDEN_DIRECTIVE = re.compile(r"#\s*(fopen|fclose|read|write|system|shell)\b")
INCLUDE_DIRECTIVE = re.compile(r'#\s*include\s+"([^"]*)"')
ALLOWED_INCLUDES = frozenset({"functions.inc"})
#: What POV-Ray's output becomes: a picture (linear light, tone-mapped into an 8-bit sRGB
#: PNG), data (a 16-bit grey PNG at gamma 1, kept as POV-Ray wrote it: a height map), or
#: light (POV-Ray's Radiance HDR as it wrote it: a band of rows of a picture, joined later).
PICTURE = "picture"
GREY16 = "grey16"
LIGHT = "light"
GRADIENT_WARNING = re.compile(r"The maximum gradient found was [0-9.]+, but max_gradient of\s+the\s+"
                              r"isosurface was set to [0-9.]+\. The isosurface may contain holes!")


@dataclass(frozen=True)
class RenderJob:
    """One picture to make; every path is absolute."""

    id: str
    #: Where ``text`` is written for POV-Ray to read (whatever the file held before).
    scene: Path
    output: Path
    log: Path
    key_file: Path
    settings_dir: Path
    #: The scene, generated from the genome: what is rendered, and what the key is made of.
    text: str
    size: tuple[int, int] = DEFAULT_SIZE
    quality: str = Quality.DRAFT
    timeout: float | None = None
    threads: int = 1
    #: POV-Ray runs again this many times after a non-zero exit (a timeout is final).
    retries: int = DEFAULT_RETRIES
    #: POV-Ray runs inside the bubblewrap sandbox (False: unconfined, ``--no-sandbox``).
    sandbox: bool = True
    #: What the output is: PICTURE (tone-mapped light), GREY16 (data, as POV-Ray writes it)
    #: or LIGHT (POV-Ray's HDR, as it writes it).
    output_kind: str = PICTURE
    #: Only these rows of the picture (first and last, from 1, as POV-Ray's +SR/+ER); the
    #: others stay black: one band of a picture rendered in parts.
    rows: tuple[int, int] | None = None

    @property
    def key(self) -> str:
        return render_key(self.text, self.size, self.quality, output_kind=self.output_kind, rows=self.rows)

    def partial(self, folder: Path) -> Path:
        """Where POV-Ray writes this job's output in its private ``folder`` until it is complete."""
        if self.output_kind == GREY16:
            return rendered_data(folder, self.output)
        return rendered_light(folder, self.output)


@dataclass(frozen=True)
class RenderRecord:
    """What became of one job (never the picture itself)."""

    id: str
    status: RenderStatus
    seconds: float
    log: Path
    message: str = ""
    warnings: tuple[str, ...] = ()
    #: How many times POV-Ray ran for it (0: skipped, copied, or refused before POV-Ray).
    attempts: int = 0

    @property
    def ok(self) -> bool:
        return self.status.ok


@dataclass
class RenderSummary:
    """Every record of a generation's render, and which ids failed."""

    records: list[RenderRecord] = field(default_factory=list)

    @property
    def failed(self) -> list[str]:
        return sorted(r.id for r in self.records if not r.ok)

    def count(self, status: RenderStatus) -> int:
        return sum(1 for r in self.records if r.status == status)

    def to_dict(self) -> dict[str, object]:
        """The summary for ``render --json``: counts per status and every record."""
        return {"counts": {status.value: self.count(status) for status in RenderStatus},
                "failed": self.failed,
                "pictures": [{"id": r.id, "status": r.status.value, "seconds": r.seconds,
                              "attempts": r.attempts, "message": r.message,
                              "warnings": list(r.warnings)} for r in self.records]}

    def raise_for_failures(self) -> None:
        """RenderError naming each failed id with the tail of its log (exit 4)."""
        bad = sorted((r for r in self.records if not r.ok), key=lambda r: r.id)
        if bad:
            lines = [f"{len(bad)} of {len(self.records)} render(s) failed:"]
            for record in bad:
                lines.append(f"{record.id}: {record.status}: {record.message}")
            raise RenderError("\n".join(lines))


def _ask_povray_version(binary: str) -> str:
    result = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=30)
    for line in (result.stdout + result.stderr).splitlines():
        if line.startswith("POV-Ray"):
            return line.strip()
    raise RenderError("cannot tell POV-Ray's version from `povray --version`", POVRAY)


@lru_cache(maxsize=1)
def povray_version() -> str:
    """The first line of ``povray --version`` (part of every cache key).

    Asked once per POV-Ray binary, not per command: the line is kept in
    core.paths.povray_version_file with the binary's path and stat (inode, size, times), and
    asked again when any of them changes (POV-Ray upgraded or replaced). A cache that cannot
    be read or written is only asked around.
    """
    found = shutil.which(POVRAY)
    if found is None:
        raise RenderError("POV-Ray 3.7 is not installed: install it with `apt-get install povray` "
                          "(Debian, Ubuntu) or your system's package manager", POVRAY)
    binary = os.path.realpath(found)
    version = file_version(binary)
    stamp = [binary, *version] if version is not None else None
    cache = povray_version_file()
    try:
        saved = json.loads(atomic.read_text(cache))
        if stamp is not None and saved["binary"] == stamp and isinstance(saved["version"], str):
            return saved["version"]
    except (OSError, InputError, ValueError, KeyError, TypeError):
        pass  # never asked, or a damaged cache: ask POV-Ray
    line = _ask_povray_version(binary)
    if stamp is not None:
        try:
            atomic.write_text(cache, json.dumps({"binary": stamp, "version": line}) + "\n")
        except TerravolveError:
            pass  # a read-only home: asked again next time
    return line


def render_key(text: str, size: tuple[int, int], quality: str, *, output_kind: str = PICTURE,
               rows: tuple[int, int] | None = None) -> str:
    """The content address of a picture: same inputs, same key, same bytes."""
    digest = hashlib.sha256()
    # a picture's key is what it always was; another kind of output adds its name, a band its rows
    kind: tuple[str, ...] = () if output_kind == PICTURE else (output_kind,)
    if rows is not None:
        kind += (f"rows {rows[0]}-{rows[1]}",)
    for part in (f"format {RENDER_FORMAT}", povray_version(), f"{size[0]}x{size[1]}", quality, *kind, text):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def is_up_to_date(job: RenderJob, key: str | None = None) -> bool:
    """True when the picture exists, is a whole PNG (not cut short), and its key file names this very render."""
    try:
        stored = atomic.read_regular(job.key_file).decode("ascii").strip()
    except (OSError, InputError, UnicodeDecodeError):
        return False
    if stored != (key or job.key):
        return False
    if job.output_kind == LIGHT:  # an HDR, read whole when the bands are joined
        return atomic.has_content(job.output)
    return is_whole_png(job.output)


# ---- POV-Ray's settings ------------------------------------------------------

def io_restrictions_conf(scene_dir: Path, output_dir: Path) -> str:
    """povray.conf: POV-Ray may read its includes and the scenes, write only the pictures.

    POV-Ray reads it as ``$HOME/.povray/3.7/povray.conf``; the renderer runs
    POV-Ray with HOME set to the settings folder, so no user's own conf applies.
    """
    reads = [f"read* = {POVRAY_INCLUDE_DIR}", f"read = {scene_dir}"]
    return "\n".join([
        "; Written by terravolve render: POV-Ray's file I/O for this folder's renders.",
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
        "; Written by terravolve render.",
        f"Library_Path={POVRAY_INCLUDE_DIR}",
        "Output_File_Type=H",  # Radiance HDR: linear and unclipped, for render/tone.py
        "Output_Alpha=off",
        "Display=off",
        "Pause_When_Done=off",
        "Verbose=off",
        "Jitter=off",
        "",
    ])


def write_settings(settings_dir: Path, scene_dir: Path, output_dir: Path) -> None:
    """The ini and the I/O-restriction conf (rewritten only when they change)."""
    files = PovraySettings(settings_dir)
    atomic.write_if_changed(files.ini, render_ini().encode("utf-8"))
    atomic.write_if_changed(files.conf, io_restrictions_conf(scene_dir, output_dir).encode("utf-8"))


def check_scene(text: str, path: Path) -> None:
    """Refuse a scene that would read or write other files.

    A first line of defence only: the text check can be fooled (a comment
    inside a directive, an ``#include`` of a variable) and some POV-Ray builds
    ignore the conf's [File I/O Security] setting; the sandbox is what confines
    POV-Ray (terravolve.render.sandbox).
    """
    match = FORBIDDEN_DIRECTIVE.search(text)
    if match:
        raise RenderError(f"scene uses #{match[1]}: file and shell access are not allowed", path)
    for include in INCLUDE_DIRECTIVE.findall(text):
        if include not in ALLOWED_INCLUDES:
            raise RenderError(f"scene includes {include!r}: only {', '.join(sorted(ALLOWED_INCLUDES))} "
                              "may be included", path)


#: What POV-Ray's command-line parser takes in a file name: a space, ``=``, a quote or a
#: non-ASCII letter makes it fail ("Failed to parse command-line option").
PLAIN_PATH = re.compile(r"[A-Za-z0-9._/+-]+")


def relative_to_output(path: Path, partial: Path) -> str:
    """``path`` as POV-Ray's command line names it: relative to ``partial``'s folder, its working folder.

    The run folder's own path (which may hold spaces, ``=`` or any letter) then never
    reaches POV-Ray's parser; only file names Terravolve chose do. Both are resolved
    first, so the sandbox, which binds folders at their real paths, sees the same.
    """
    relative = os.path.relpath(os.path.realpath(path), os.path.realpath(partial.parent))
    if not PLAIN_PATH.fullmatch(relative):
        raise RenderError(f"POV-Ray cannot be given this file name ({relative!r} from its working folder)", path)
    return relative


def povray_command(job: RenderJob, partial: Path) -> list[str]:
    """POV-Ray's command line, run from ``partial``'s folder: every file by a relative name."""
    quality = PRESETS[quality_of(job.quality)]
    width, height = job.size
    ini, scene, output = (relative_to_output(path, partial)
                          for path in (PovraySettings(job.settings_dir).ini, job.scene, partial))
    command = [POVRAY, ini, "-D", f"+WT{job.threads}",
               f"+W{width}", f"+H{height}", f"+I{scene}", f"+O{output}", "-GP"]
    if job.output_kind == GREY16:
        # over the ini's Radiance HDR: a 16-bit grey PNG of the values themselves (gamma 1)
        command += ["+FN16", "File_Gamma=1.0", "Grayscale_Output=on"]
    if job.rows is not None:
        command += [f"+SR{job.rows[0]}", f"+ER{job.rows[1]}"]
    if quality.antialias is None or job.output_kind == GREY16:
        # a height map is one exact sample at each pixel's centre, never a blend of several
        command.append("-A")
    else:
        command += [f"+A{quality.antialias}", f"+R{quality.aa_depth}", "+AM2", "-J"]
    return command


def _povray_env(job: RenderJob) -> dict[str, str]:
    env = {key: os.environ[key] for key in ("PATH", "LANG", "LC_ALL") if key in os.environ}
    files = PovraySettings(job.settings_dir)
    env["HOME"] = str(files.home)
    env["POVINI"] = str(files.ini)
    return env


@lru_cache(maxsize=1)
def _prctl() -> Callable[..., int] | None:
    """libc's prctl, looked up in the parent (a child forked from a process with threads must
    not load a library: another thread may have held the loader's lock at the fork)."""
    try:
        import ctypes

        prctl: Callable[..., int] = ctypes.CDLL("libc.so.6", use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    return prctl


def die_with_parent(prctl: Callable[..., int] | None) -> None:  # pragma: no cover - runs in the child before exec
    """Ask Linux to kill this process (POV-Ray) when the one that started it dies."""
    if prctl is not None:
        prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def job_limits(job: RenderJob, frames: int = 1) -> PovrayLimits:
    """The limits POV-Ray renders ``job`` (and ``frames`` - 1 more of its size, a batch) under."""
    return povray_limits(job.size, job.threads, job.timeout, frames)


def _child_setup(limits: PovrayLimits) -> Callable[[], None]:
    """What the child runs before POV-Ray; everything it calls is loaded here, in the parent
    (POV-Rays are started from threads, too: render.backends.thread_map)."""
    import resource  # noqa: F401 - loaded before the fork: apply_limits only finds it

    prctl = _prctl()

    def setup() -> None:  # pragma: no cover - runs in the child before exec
        die_with_parent(prctl)
        apply_limits(limits)
    return setup


class OverLimit(RenderError):
    """POV-Ray wrote more into its private folder than its limits allow, and was stopped."""


#: How often a running POV-Ray's private folder is looked at (seconds).
FOLDER_POLL = 0.5

#: What POV-Ray's exit status says when a limit ended it (negative: a signal; bubblewrap
#: passes a signal on as 128 + its number).
LIMIT_SIGNALS = {signal.SIGXFSZ: "its file-size limit", signal.SIGXCPU: "its CPU-time limit"}


def limit_message(returncode: int, limits: PovrayLimits) -> str:
    """The words for a POV-Ray a limit stopped, or "" for another exit."""
    for number, what in LIMIT_SIGNALS.items():
        if returncode in (-number, 128 + number):
            return f"POV-Ray was stopped by {what} ({limits.describe()})"
    return ""


# ---- one render --------------------------------------------------------------

def log_tail(log: Path, lines: int = LOG_TAIL_LINES, limit: int = LOG_TAIL_CHARS) -> str:
    """Where POV-Ray's log is, then its last lines on one line: at most about ``limit`` characters
    of them (where it says what went wrong), so an error line stays short."""
    try:
        text = atomic.read_regular(log).decode("utf-8", errors="replace")
    except (OSError, InputError):
        return f"{log} (no log)"
    # without POV-Ray's progress banners ("==== [Parsing...] ===="): they say nothing of
    # what went wrong, and come before or after its words as its threads happen to run
    kept = [" ".join(line.split()) for line in text.splitlines()
            if line.strip() and not _BANNER.fullmatch(line.strip())]
    tail = " | ".join(kept[-lines:])
    if len(tail) > limit:
        tail = "…" + tail[-limit:]
    return f"{log}: {tail}"


def kill_group(process: subprocess.Popen[bytes]) -> None:
    """Kill POV-Ray's process group (the sandbox and POV-Ray in it) and reap it."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


#: Makes a job's record: status, message, warnings and attempts (the seconds are its own).
RecordMaker = Callable[..., RenderRecord]


@dataclass(frozen=True)
class Prepared:
    """A job ready for POV-Ray: its key, and the extended attributes its new picture keeps."""

    key: str
    attributes: dict[str, bytes]


def record_maker(job: RenderJob, start: float | None = None) -> RecordMaker:
    """``record(status, message, warnings, attempts)``: a job's record, timed from ``start`` (now)."""
    begun = time.monotonic() if start is None else start

    def record(status: RenderStatus, message: str = "", warnings: tuple[str, ...] = (), attempts: int = 0
               ) -> RenderRecord:
        return RenderRecord(job.id, status, round(time.monotonic() - begun, 3), job.log, message,
                            warnings, attempts)
    return record


def prepare_render(job: RenderJob, record: RecordMaker) -> Prepared | RenderRecord:
    """Everything before POV-Ray runs: a cached record when the picture is up to date, a failed
    one when the scene is refused or cannot be written, else the scene written and the stale
    picture and key out of the way."""
    try:
        key = job.key
        if is_up_to_date(job, key):
            return record(RenderStatus.CACHED)
        check_scene(job.text, job.scene)
        if job.sandbox:
            require_sandbox()
        atomic.write_if_changed(job.scene, job.text.encode("utf-8"))
        # the new picture keeps what a person gave the old one (tags, rating)
        attributes = atomic.user_attributes(job.output)
        # A picture of an older scene must not outlive a failed render of the new one, unless
        # it carries a person's ranking (renamed or tagged): that one is only replaced by a
        # whole new picture, and stays (stale: no key, so rendered again next time) on failure.
        job.key_file.unlink(missing_ok=True)
        if not (attributes or job.output.stem != job.id):
            job.output.unlink(missing_ok=True)
    except TerravolveError as exc:
        return record(RenderStatus.FAILED, str(exc))
    except OSError as exc:
        return record(RenderStatus.FAILED, f"cannot replace {exc.filename}: {exc.strerror or exc}")
    return Prepared(key, attributes)


def render_one(job: RenderJob) -> RenderRecord:
    """Render one job (or skip it when its picture is up to date); never raises for POV-Ray's failures."""
    record = record_maker(job)
    prepared = prepare_render(job, record)
    if isinstance(prepared, RenderRecord):
        return prepared
    try:
        with private_folder(job.scene.parent, job.id) as folder:
            return _render(job, job.partial(folder), prepared, record)
    except TerravolveError as exc:  # no room for the private folder, the picture or its key
        return record(RenderStatus.FAILED, str(exc))


def _render(job: RenderJob, partial: Path, prepared: Prepared, record: RecordMaker) -> RenderRecord:
    """POV-Ray into ``partial`` (retried after a crash), then the picture into place."""
    attempts = 0
    while True:
        attempts += 1
        try:
            returncode = run_povray(job, partial)
        except subprocess.TimeoutExpired:
            return record(RenderStatus.TIMEOUT, timeout_message(job), attempts=attempts)
        except OverLimit as exc:  # it would do so again: final
            return record(RenderStatus.FAILED, f"{exc.message}; log: {log_tail(job.log)}", attempts=attempts)
        limited = limit_message(returncode, job_limits(job))
        if limited:  # it would be again: final
            return record(RenderStatus.FAILED, f"{limited}; log: {log_tail(job.log)}", attempts=attempts)
        # A crash (a signal, a full disk) may not recur: try again, a bounded number of times.
        if (returncode == 0 and partial.is_file()) or attempts > job.retries:
            break
    if returncode != 0 or not partial.is_file():
        return record(RenderStatus.FAILED, f"POV-Ray exit {returncode} ({attempts} attempt(s)); "
                      f"log: {log_tail(job.log)}", log_warnings(job.log), attempts)
    return deliver(job, partial, prepared, record, attempts)


def timeout_message(job: RenderJob) -> str:
    """What a record of a render killed after the job's timeout says (the tail of its log)."""
    return f"killed after {job.timeout:g} s; log: {log_tail(job.log)}"


def log_warnings(log: Path) -> tuple[str, ...]:
    """The warnings of POV-Ray's log a person should see (an isosurface's too small max_gradient)."""
    try:
        text = atomic.read_regular(log).decode("utf-8", errors="replace")
    except (OSError, InputError):
        text = ""
    return tuple(" ".join(m.split()) for m in GRADIENT_WARNING.findall(text))


def deliver(job: RenderJob, partial: Path, prepared: Prepared, record: RecordMaker,
            attempts: int = 1) -> RenderRecord:
    """POV-Ray's whole output in ``partial`` becomes the job's file (a picture keeps the extended
    attributes of the one it replaces), then its key; its record, with the log's warnings."""
    from terravolve.core.images import read_linear_rgb, write_png  # only a render decodes pictures
    from terravolve.render.tone import tone_map

    warnings = log_warnings(job.log)
    if orphaned():  # the command that asked for it was killed: nothing is written after it
        return record(RenderStatus.FAILED, "not delivered: the command that asked for it is gone",
                      warnings, attempts)
    try:
        if job.output_kind == GREY16:
            if not is_whole_png(partial):
                raise RenderError("POV-Ray wrote no whole PNG", partial)
            atomic.write_bytes(job.output, atomic.read_regular(partial), prepared.attributes)
        elif job.output_kind == LIGHT:
            read_linear_rgb(partial)  # whole, or it fails here
            atomic.write_bytes(job.output, atomic.read_regular(partial))
        else:
            write_png(job.output, tone_map(read_linear_rgb(partial)), prepared.attributes)
            follow_rename(job)
    except TerravolveError as exc:
        return record(RenderStatus.FAILED, f"{exc}; log: {log_tail(job.log)}", warnings, attempts)
    except OSError as exc:
        return record(RenderStatus.FAILED, f"cannot move the picture to its new name: {exc.strerror or exc}",
                      warnings, attempts)
    atomic.write_text(job.key_file, prepared.key + "\n")
    return record(RenderStatus.RENDERED, warnings=warnings, attempts=attempts)


def follow_rename(job: RenderJob) -> None:
    """When the person renamed a generation's picture while it was rendered anew (``g0003-07.png``
    to ``2-g0003-07.png``, or one rank name to another), the rename wins: the new picture takes
    the name the old one has now, with its tags and rating, and replaces it. Several other names
    of the id are a conflict the ranking reports: left as they are."""
    if not (job.output.stem == job.id or parse_ranked_picture(job.output.name) is not None):
        return  # an export, not a generation's picture
    others = [path for path in job.output.parent.glob(f"*{job.id}{job.output.suffix}")
              if path != job.output and not path.name.startswith(".")
              and (path.stem == job.id or (parse_ranked_picture(path.name) or (0, ""))[1] == job.id)]
    if len(others) != 1:
        return
    [renamed] = others
    attributes = atomic.user_attributes(renamed)
    if attributes:
        atomic.set_user_attributes(job.output, attributes)
    os.replace(job.output, renamed)


def run_povray(job: RenderJob, partial: Path) -> int:
    """POV-Ray once on the scene file, in its own process group, into ``partial``; its exit code.

    With ``job.sandbox`` it can read only the system, the scene's folder and its
    settings, and write only ``partial``'s folder.

    Raises:
        subprocess.TimeoutExpired: it ran past the job's timeout (the group is killed).
    """
    partial.unlink(missing_ok=True)
    limits = job_limits(job)
    with atomic.create_new(job.log) as log:  # a new file: never written through a link
        process = start_povray(job, povray_command(job, partial), partial.parent, log)
        try:
            return watch(process, partial.parent, limits, job.timeout)
        except BaseException:
            kill_group(process)
            partial.unlink(missing_ok=True)
            raise


def watch(process: subprocess.Popen[bytes], folder: Path, limits: PovrayLimits, timeout: float | None) -> int:
    """Wait for POV-Ray, looking at its private folder every FOLDER_POLL seconds; its exit code.

    Raises:
        OverLimit: the folder holds more than ``limits`` allow (the caller kills the group).
        subprocess.TimeoutExpired: it ran past ``timeout``.
    """
    deadline = None if timeout is None else time.monotonic() + timeout
    returncode: int | None = None
    while returncode is None:
        wait = FOLDER_POLL if deadline is None else min(FOLDER_POLL, max(0.0, deadline - time.monotonic()))
        try:
            returncode = process.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            if deadline is not None and time.monotonic() >= deadline:
                raise subprocess.TimeoutExpired(process.args, timeout or 0.0) from None
            stop_if_abandoned()  # the command stopped waiting (the caller kills the group)
        overflow = folder_overflow(folder, limits)  # also once it is done: what it left counts
        if overflow is not None:
            raise OverLimit(f"POV-Ray was stopped: its private folder held {overflow} "
                            f"(its limits: {limits.describe()})", folder)
    return returncode


def start_povray(job: RenderJob, command: list[str], folder: Path, log: BinaryIO, frames: int = 1
                 ) -> subprocess.Popen[bytes]:
    """Start POV-Ray's ``command`` in ``folder`` (its private output folder), in a process group
    of its own, its output into ``log``; with ``job.sandbox`` inside the sandbox, where it can
    read only the system, the scene's folder and its settings, and write only ``folder``. It
    dies with the process that started it, and runs under the limits of ``frames`` pictures of
    the job's size (job_limits)."""
    if job.sandbox:
        command = bwrap_command(command, [job.scene.parent, job.settings_dir], folder)
    setup = _child_setup(job_limits(job, frames)) if sys.platform == "linux" else None
    return subprocess.Popen(command, cwd=folder, env=_povray_env(job), stdin=subprocess.DEVNULL, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=setup)
