"""Atomic writes: a temporary name in the same folder, then a rename.

Every write creates a new file (a temporary name made with O_EXCL, then a
rename over the old name, or :func:`create_new`): a symbolic link, FIFO or
other file already at the name is replaced, never written through, so a link
planted in a run folder cannot make Terravolve overwrite its target.
:func:`read_regular` is the matching read: it opens only regular files, so a
FIFO named like an input cannot hang a command.
"""

from __future__ import annotations

import errno
import io
import os
import re
import stat
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from terravolve.core.errors import InputError, WriteError


def _write_error(path: Path, exc: OSError) -> WriteError:
    return WriteError(f"cannot write: {exc.strerror or exc}", path)


def _file_mode() -> int:
    """The mode a plain ``open`` would give a new file (mkstemp's is 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: Read once at import: os.umask is process-wide, so reading it later races with threads.
FILE_MODE = _file_mode()


#: Extended attributes a file manager keeps for a person (tags, ratings, comments): the ``user.`` namespace.
USER_ATTRIBUTE_PREFIX = "user."
#: errno values that mean "this filesystem or platform has no extended attributes".
_NO_XATTRS = {errno.ENOTSUP, errno.EOPNOTSUPP, errno.ENOSYS}


def user_attribute(path: Path, name: str) -> bytes | None:
    """One extended attribute of a file, read from the file itself (never through a symbolic
    link); None when it is not set, the file is missing or the platform has none."""
    getxattr = getattr(os, "getxattr", None)
    if getxattr is None:  # pragma: no cover - not Linux
        return None
    try:
        return bytes(getxattr(path, name, follow_symlinks=False))
    except OSError:  # ENODATA (not set), ENOTSUP (a filesystem without xattrs), a missing file
        return None


def user_attributes(path: Path) -> dict[str, bytes]:
    """The ``user.*`` extended attributes of a file (a person's tags, rating); {} if none or unsupported."""
    listxattr = getattr(os, "listxattr", None)
    if listxattr is None:  # pragma: no cover - not Linux
        return {}
    try:
        names = listxattr(path, follow_symlinks=False)
    except OSError:  # missing file, or no xattrs here
        return {}
    found = {}
    for name in names:
        if name.startswith(USER_ATTRIBUTE_PREFIX) and (value := user_attribute(path, name)) is not None:
            found[name] = value
    return found


def set_user_attributes(path: Path | str, attributes: dict[str, bytes]) -> None:
    """Give a file extended attributes (those of the file it replaces); ignored where unsupported."""
    for name, value in attributes.items():
        try:
            os.setxattr(path, name, value, follow_symlinks=False)
        except OSError as exc:
            if exc.errno in _NO_XATTRS:
                return
            raise _write_error(Path(path), exc) from None


def make_dir(path: Path) -> None:
    """``mkdir -p``, a failure (a full disk, a read-only folder, a file in the way) a WriteError."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _write_error(path, exc) from None


#: Every temporary this module makes beside a file is named
#: ``.<name>.tmp-<host>-<pid>-<random><suffix>``: hidden (no reader takes it for the file) and
#: recognisable, with its writer's host and process, so one a killed process left is swept at
#: once by the next command on that host (remove_stale_temporaries).
TEMPORARY_MARK = ".tmp-"
#: The writer a temporary's name carries: the host label and the process id.
TEMPORARY_OWNER = re.compile(r"\.tmp-(?P<host>[A-Za-z0-9-]+)-(?P<pid>[0-9]+)-")
#: A temporary this much older than now (seconds), of a writer that cannot be asked (another
#: host's, or named before names carried their writer), is no longer being written: writers
#: hold one for the time it takes to write a file.
STALE_AFTER = 3600.0


def host_label() -> str:
    """This machine's name as temporaries and private folders carry it (letters, digits, dashes)."""
    import socket

    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:40] or "host"


def temporary_prefix(path: Path) -> str:
    return f".{path.name}{TEMPORARY_MARK}{host_label()}-{os.getpid()}-"


def writer_is_gone(name: str) -> bool:
    """Whether the process a temporary's (or private folder's) name says wrote it is dead, on
    this host; False when the name says no writer, another host's, or one that lives."""
    match = TEMPORARY_OWNER.search(name)
    if match is None or match["host"] != host_label():
        return False
    pid = int(match["pid"])
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except (PermissionError, OverflowError):
        return False
    return False


def is_temporary(name: str) -> bool:
    """Whether a file name is one of this module's temporaries."""
    return name.startswith(".") and TEMPORARY_MARK in name


def remove_stale_temporaries(folder: Path, older_than: float = STALE_AFTER) -> list[str]:
    """Remove the temporaries in ``folder`` (files or staged folders, never followed through a
    link) left by a process killed while it wrote: those whose writer (named in them) is dead on
    this host, and any last written over ``older_than`` seconds ago. The rest may be another
    process's, being written: left alone. Returns
    the names removed; a folder that cannot be read or an entry that cannot be removed is
    skipped (a sweep never fails the command that makes it)."""
    limit = time.time() - older_than
    removed: list[str] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not is_temporary(entry.name):
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            if info.st_mtime >= limit and not writer_is_gone(entry.name):
                continue
        except OSError:
            continue
        if remove_entry(entry):
            removed.append(entry.name)
    return sorted(removed)


def remove_entry(entry: os.DirEntry[str]) -> bool:
    """Remove a folder's entry (a folder with all it holds, never through a link); False when it
    cannot be removed (a sweep goes on)."""
    import shutil

    try:
        if entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path)
        else:
            os.unlink(entry.path)
    except OSError:
        return False
    return True


def stamp_not_older(path: Path, newest_input_ns: int) -> None:
    """Touch an unchanged output older than its newest input, so make sees it up to date: to
    now, or to the input's time if that is later (an input stamped in the future, by another
    machine's clock or within the clock's resolution); a failure a WriteError."""
    if path.stat().st_mtime_ns >= newest_input_ns:
        return
    stamp = max(time.time_ns(), newest_input_ns)
    try:
        os.utime(path, ns=(stamp, stamp))
    except OSError as exc:
        raise _write_error(path, exc) from None


def write_bytes(path: Path, data: bytes, attributes: dict[str, bytes] | None = None) -> None:
    """Write ``data`` to ``path`` so readers see the old file or the new, never half.

    ``attributes``: extended attributes the new file has from the start (user_attributes
    of the file it replaces, so a re-render keeps a person's tags).
    """
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=temporary_prefix(path), suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _write_error(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.chmod(tmp, FILE_MODE)
        if attributes:
            set_user_attributes(tmp, attributes)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise _write_error(path, exc) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def replacing(path: Path, suffix: str = ".tmp",
              attributes: dict[str, bytes] | None = None) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that wants a name, not bytes.

    The file becomes ``path`` when the block succeeds and is removed if it fails.
    ``suffix`` ends the temporary name (writers that pick a format from it need it);
    ``attributes`` are set on it before it takes ``path``'s name (as for write_bytes).
    """
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=temporary_prefix(path), suffix=suffix, dir=path.parent)
    except OSError as exc:
        raise _write_error(path, exc) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, FILE_MODE)
        if attributes:
            set_user_attributes(tmp, attributes)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _write_error(path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a special file"


def open_regular(path: Path, follow: bool = True) -> io.BufferedReader:
    """``path`` open for reading if it is a regular file (see :func:`read_regular`)."""
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(path, flags)
    except OSError:
        if not follow and os.path.islink(path):
            raise InputError("is a symbolic link, not a regular file", path) from None
        raise
    try:
        mode = os.fstat(fd).st_mode
    except OSError:
        os.close(fd)
        raise
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise InputError(f"is {_kind(mode)}, not a regular file", path)
    return os.fdopen(fd, "rb")


def has_content(path: Path) -> bool:
    """True when ``path`` is a regular file (not a link) of at least one byte: what an output
    needs before it can count as up to date (a file of zero bytes never does)."""
    try:
        found = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISREG(found.st_mode) and found.st_size > 0


def read_text(path: Path) -> str:
    """The UTF-8 text of ``path`` if it is a regular file (a FIFO is refused, not waited on).

    Raises:
        InputError: not a regular file (exit 3). OSError: it cannot be opened.
        UnicodeDecodeError: it is not UTF-8.
    """
    return read_regular(path).decode("utf-8")


def read_regular(path: Path, follow: bool = True) -> bytes:
    """The bytes of ``path`` if it is a regular file.

    It is opened without blocking (a FIFO is refused, not waited on) and, with
    ``follow=False``, not through a symbolic link.

    Raises:
        InputError: it is a FIFO, a folder, a device or a socket (or, with
            ``follow=False``, a link): one line naming the file (exit 3).
        OSError: it cannot be opened (FileNotFoundError when it is missing).
    """
    with open_regular(path, follow) as handle:
        return handle.read()


def write_if_changed(path: Path, data: bytes) -> bool:
    """Write only when the content differs (keeps make's timestamps meaningful).

    Only a regular file is compared: a link or anything else at ``path`` is replaced.
    """
    try:
        if read_regular(path, follow=False) == data:
            return False
    except (FileNotFoundError, InputError):
        pass  # nothing there, or a link, FIFO or the like: replaced
    except OSError as exc:
        raise _write_error(path, exc) from None
    write_bytes(path, data)
    return True


@contextmanager
def create_new(path: Path) -> Iterator[BinaryIO]:
    """A new file at ``path`` open for writing (a live log): whatever was there (a link too) is
    removed first, and the file is created exclusively, so nothing is written through a link.

    Raises:
        WriteError: it cannot be created (naming the path and the cause).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.unlink(missing_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, FILE_MODE)
    except OSError as exc:
        raise _write_error(path, exc) from None
    with os.fdopen(fd, "wb") as handle:
        yield handle


def copy_file(source: Path, target: Path) -> None:
    """Copy a regular file's bytes to ``target`` atomically (a link at ``target`` is replaced)."""
    write_bytes(target, read_regular(source))


def link_file(source: Path, target: Path) -> bool:
    """Make ``target`` name the same file as the regular file ``source`` (a hard link, or a
    copy where the filesystem has none), atomically; False when it already does.

    A link at ``target`` (symbolic or hard, to another file) is replaced, never written through.
    """
    import secrets

    try:
        if target.is_file() and not target.is_symlink() and os.path.samefile(source, target):
            return False
    except OSError:
        pass
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(f"{temporary_prefix(target)}{secrets.token_hex(6)}.tmp")
        os.link(source, tmp, follow_symlinks=False)
    except OSError as exc:
        if exc.errno not in (errno.EXDEV, errno.EPERM, errno.EMLINK, errno.ENOTSUP):
            raise _write_error(target, exc) from None
        copy_file(source, target)
        return True
    try:
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _write_error(target, exc) from None
    return True


@contextmanager
def staged_dir(final: Path, replace: bool = False) -> Iterator[Path]:
    """Fill a temporary folder beside ``final``; it becomes ``final`` on success.

    With ``replace`` an existing ``final`` is swapped out only once the new
    folder is complete; on error nothing at ``final`` changes.
    """
    import shutil
    import tempfile

    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(final.parent)  # what a killed stager left beside it
        tmp = Path(tempfile.mkdtemp(prefix=temporary_prefix(final), suffix=".tmp", dir=final.parent))
    except OSError as exc:
        raise _write_error(final, exc) from None
    try:
        yield tmp
        if final.exists() and replace:
            old = final.with_name(f".{final.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(final, old)
            os.replace(tmp, final)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, final)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _write_error(final, exc) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
