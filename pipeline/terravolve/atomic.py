"""Atomic writes: a temporary name in the same folder, then a rename."""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from terravolve.errors import WriteError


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
        if name.startswith(USER_ATTRIBUTE_PREFIX):
            try:
                found[name] = os.getxattr(path, name, follow_symlinks=False)
            except OSError:
                continue
    return found


def set_user_attributes(path: Path | str, attributes: dict[str, bytes]) -> None:
    """Give a file extended attributes (those of the file it replaces); ignored where unsupported."""
    for name, value in attributes.items():
        try:
            os.setxattr(path, name, value, follow_symlinks=False)
        except OSError as exc:
            if exc.errno in _NO_XATTRS:
                return
            raise


def write_bytes(path: Path, data: bytes, attributes: dict[str, bytes] | None = None) -> None:
    """Write ``data`` to ``path`` so readers see the old file or the new, never half.

    ``attributes``: extended attributes the new file has from the start (user_attributes
    of the file it replaces, so a re-render keeps a person's tags).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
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
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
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


def write_if_changed(path: Path, data: bytes) -> bool:
    """Write only when the content differs (keeps make's timestamps meaningful)."""
    try:
        if path.read_bytes() == data:
            return False
    except FileNotFoundError:
        pass
    write_bytes(path, data)
    return True


@contextmanager
def staged_dir(final: Path, replace: bool = False) -> Iterator[Path]:
    """Fill a temporary folder beside ``final``; it becomes ``final`` on success.

    With ``replace`` an existing ``final`` is swapped out only once the new
    folder is complete; on error nothing at ``final`` changes.
    """
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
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
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
