"""The render sandbox: POV-Ray runs under bubblewrap, seeing only the system, its scene and one private folder.

Debian's POV-Ray 3.7 does not enforce its own ``[File I/O Security]`` settings,
and a text check of a scene can be fooled (a comment between ``#`` and the
directive, an ``#include`` of a string variable), so the confinement comes from
the operating system. Under bubblewrap (Debian package ``bubblewrap``) POV-Ray
runs in namespaces of its own where

* ``/usr``, the ``/lib*`` folders and ``/etc/povray*`` are read-only, and no other
  file of the host exists (no ``/etc``, no ``/home``, no ``/proc``);
* the scene's folder is read-only and one private output folder, made fresh for
  the render, is the only place it can write;
* there is no network (only a loopback of its own), a private empty ``/tmp`` and
  ``/dev/shm`` (in memory, gone with the sandbox, of 64 MiB and 16 MiB: not half the
  machine's memory), a read-only ``/dev``, no capabilities, and the renderer's short
  list of environment variables (``HOME`` and ``POVINI`` for its settings);
* it dies with the process that started it.

Inside or outside the sandbox, POV-Ray runs under limits that fit the picture asked
for (:func:`povray_limits`): its address space, the size of any file it writes, its
CPU time when the render has a time limit, and what its private folder may hold
(watched while it runs: past it, POV-Ray is stopped).

Whether bubblewrap works here is found out by running a trivial command in the
same sandbox once per process; a render that cannot be sandboxed stops with a
:class:`~terravolve.core.errors.SandboxError` naming the package and the opt-out.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import SandboxError, WriteError
from terravolve.core.paths import BATCH_LABEL, PRIVATE_OUTPUT, private_output_prefix, private_outputs

BWRAP = "bwrap"
#: Set to 1 to render without the sandbox (as ``--no-sandbox``), e.g. in the Makefile or a cluster script.
NO_SANDBOX_ENV = "TERRAVOLVE_NO_SANDBOX"
OPT_OUT = f"or render unconfined with --no-sandbox ({NO_SANDBOX_ENV}=1)"
#: Read-only in the sandbox: the system's programs and libraries (POV-Ray's includes are in /usr/share).
SYSTEM_TREE = Path("/usr")
#: Top-level folders that are a folder of their own or, with a merged /usr, a link into it.
SYSTEM_FOLDERS = ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32")
#: Files of /etc POV-Ray or the dynamic linker read, when they exist: its system conf and ini,
#: and the linker's cache.
SYSTEM_ETC = ("/etc/povray", "/etc/povray-3.7", "/etc/ld.so.cache")
SANDBOX_PATH = "/usr/local/bin:/usr/bin:/bin"
#: After the binds: the sandbox's own root (where bwrap made the binds' mount points) is read-only too.
SEAL = ["--remount-ro", "/"]
#: The sizes of the sandbox's in-memory /tmp and /dev/shm (bubblewrap's --size, from 0.8).
TMP_BYTES = 64 * 1024 * 1024
SHM_BYTES = 16 * 1024 * 1024

MIB = 1024 * 1024


@dataclass(frozen=True)
class PovrayLimits:
    """What one POV-Ray process may use (set as rlimits before it starts, the folder watched)."""

    address_space: int  # bytes of virtual memory (RLIMIT_AS)
    file_size: int  # bytes of any one file it writes (RLIMIT_FSIZE)
    cpu_seconds: int | None  # of all its threads together (RLIMIT_CPU); None: no limit
    folder_bytes: int  # what its private output folder may hold, all files together
    folder_files: int  # how many entries that folder may hold

    def describe(self) -> str:
        cpu = "no" if self.cpu_seconds is None else f"{self.cpu_seconds} s of"
        return (f"{self.address_space // MIB} MiB of memory, files of {self.file_size // MIB} MiB, "
                f"{cpu} CPU time, {self.folder_bytes // MIB} MiB in {self.folder_files} files of its folder")


def povray_limits(size: tuple[int, int], threads: int, timeout: float | None, frames: int = 1) -> PovrayLimits:
    """The limits of a POV-Ray rendering ``frames`` pictures of ``size`` with ``threads`` threads.

    Measured (POV-Ray 3.7, final quality): a 1920x1080 picture peaks at about 65 MiB resident
    and 560 MiB of address space with 2 threads (each thread reserves some 64 MiB of malloc
    arena and its stack: 430 MiB with one, 970 MiB with 8); its resident set grows by about
    21 bytes a pixel. The limits leave more than twice that: 1 GiB, 128 MiB a thread and 64
    bytes a pixel of address space; files of 64 MiB and 16 bytes a pixel (its Radiance HDR
    is at most 4, a 16-bit grey PNG 2); the folder twice that; CPU time of the time limit on
    every thread, plus a minute.
    """
    pixels = size[0] * size[1]
    file_size = 64 * MIB + 16 * pixels
    cpu = None if timeout is None else int(timeout * max(1, threads) * max(1, frames)) + 60
    return PovrayLimits(address_space=1024 * MIB + 128 * MIB * max(1, threads) + 64 * pixels,
                        file_size=file_size, cpu_seconds=cpu, folder_bytes=2 * file_size,
                        folder_files=2 * max(1, frames) + 16)


def apply_limits(limits: PovrayLimits) -> None:  # pragma: no cover - runs in the child before exec
    """Set ``limits`` as this process's rlimits (soft and hard: POV-Ray cannot raise them)."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (limits.address_space, limits.address_space))
    resource.setrlimit(resource.RLIMIT_FSIZE, (limits.file_size, limits.file_size))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if limits.cpu_seconds is not None:
        # soft: SIGXCPU, which ends POV-Ray; hard, a little later: SIGKILL
        resource.setrlimit(resource.RLIMIT_CPU, (limits.cpu_seconds, limits.cpu_seconds + 5))


def folder_overflow(folder: Path, limits: PovrayLimits) -> str | None:
    """What ``folder`` holds beyond ``limits`` (its bytes on disk, its entries), or None."""
    used = files = 0
    try:
        with os.scandir(folder) as entries:
            for entry in entries:
                files += 1
                if files > limits.folder_files:
                    return f"more than {limits.folder_files} files"
                try:
                    used += entry.stat(follow_symlinks=False).st_blocks * 512
                except OSError:
                    continue
    except OSError:
        return None
    if used > limits.folder_bytes:
        return f"{used // MIB} MiB, more than its {limits.folder_bytes // MIB} MiB"
    return None


def system_arguments() -> list[str]:
    """bwrap's options for the confinement every sandboxed program shares."""
    args = ["--unshare-all", "--die-with-parent", "--cap-drop", "ALL",
            "--ro-bind", str(SYSTEM_TREE), str(SYSTEM_TREE)]
    for name in SYSTEM_FOLDERS:
        folder = Path(name)
        if folder.is_symlink():
            args += ["--symlink", os.readlink(folder), name]
        elif folder.is_dir():
            args += ["--ro-bind", name, name]
    args += [arg for name in SYSTEM_ETC if os.path.exists(name) for arg in ("--ro-bind", name, name)]
    return args + ["--dev", "/dev", "--size", str(SHM_BYTES), "--tmpfs", "/dev/shm", "--remount-ro", "/dev",
                   "--size", str(TMP_BYTES), "--tmpfs", "/tmp", "--setenv", "PATH", SANDBOX_PATH]


def _executable(name: str) -> Path:
    """A program's real path on the host (links resolved: the sandbox has no /etc/alternatives)."""
    found = shutil.which(name)
    if found is None:
        raise SandboxError(f"{name} is not installed", name)
    return Path(os.path.realpath(found))


def bwrap_command(command: Sequence[str], readable: Sequence[Path], writable: Path) -> list[str]:
    """The command line that runs ``command`` in the sandbox.

    Args:
        command: the program and its arguments; every path in them must lie in
            ``readable``, ``writable`` or the system folders.
        readable: folders the program may read (bound read-only at the same path).
        writable: the one folder it may write, and its working folder.
    """
    program = _executable(command[0])
    binds: list[Path] = []
    if not program.is_relative_to(SYSTEM_TREE):
        binds.append(program.parent)
    binds += [Path(os.path.realpath(folder)) for folder in readable]
    args = [str(_executable(BWRAP)), *system_arguments()]
    for folder in binds:
        args += ["--ro-bind", str(folder), str(folder)]
    out = os.path.realpath(writable)
    # after the read-only binds: the private folder may lie inside the scene's folder
    args += ["--bind", out, out, *SEAL, "--chdir", out, "--", str(program), *command[1:]]
    return args


@cache
def _probe(bwrap: Path, true: Path) -> str | None:
    """Why the sandbox cannot run a trivial program here, or None when it can (run once per process)."""
    try:
        result = subprocess.run([str(bwrap), *system_arguments(), *SEAL, "--", str(true)],
                                stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return str(exc)
    if result.returncode == 0:
        return None
    lines = [line.strip() for line in result.stderr.splitlines() if line.strip()]
    return (lines[0][:200] if lines else f"exit {result.returncode}")


def require_sandbox() -> None:
    """Raise SandboxError (one line: what is wrong and what to do) unless bubblewrap works here."""
    try:
        bwrap = _executable(BWRAP)
    except SandboxError:
        raise SandboxError("POV-Ray renders inside a bubblewrap sandbox, but bubblewrap is not installed: "
                           f"install it with `apt-get install bubblewrap`, {OPT_OUT}", BWRAP) from None
    problem = _probe(bwrap, _executable("true"))
    if problem is not None:
        raise SandboxError(f"bubblewrap cannot run here ({problem}): it needs unprivileged user namespaces "
                           f"(or a setuid bwrap), {OPT_OUT}", str(bwrap))


host_label = atomic.host_label  # one label: private folders and temporaries carry the same


def remove_abandoned(folder: Path, gid: str = "*") -> None:
    """Remove private folders of ``gid`` (or of every render) whose render was killed with its
    process (on this host); those of a living process are left alone: it may be rendering."""
    host = host_label()
    for path in private_outputs(folder, gid):
        match = PRIVATE_OUTPUT.fullmatch(path.name)
        if match is None or (gid != "*" and match["id"] != gid) or match["host"] != host:
            continue
        try:
            os.kill(int(match["pid"]), 0)
        except ProcessLookupError:
            shutil.rmtree(path, ignore_errors=True)
        except PermissionError:
            pass  # the process lives, under another user


@contextmanager
def private_folder(folder: Path, gid: str) -> Iterator[Path]:
    """A new folder only this render writes (in ``folder``, removed afterwards, partial files and all).

    Folders left by a render of ``gid`` whose process was killed are removed first, and
    those of a killed batch (terravolve.render.batch), so a rerun leaves nothing behind
    whether it renders the pictures one by one or in batches.
    """
    for label in dict.fromkeys((gid, BATCH_LABEL)):
        remove_abandoned(folder, label)
    try:
        path = Path(tempfile.mkdtemp(prefix=private_output_prefix(gid, host_label(), os.getpid()), dir=folder))
    except OSError as exc:
        raise WriteError(f"cannot make POV-Ray's private folder: {exc.strerror or exc}", folder) from None
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
