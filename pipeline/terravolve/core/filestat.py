"""A file's version as its stat tells it: what changes when the file is written, replaced or tagged.

The studio's caches (inode, size, times), the addresses of its pictures (time
and size) and the report's inputs digest (size and time) all tell a file's
version from one FileVersion, read by :func:`file_version`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple


class FileVersion(NamedTuple):
    """A file's identity and version: inode, size, and modification and change times in nanoseconds
    (the change time moves when a file is renamed or tagged, too)."""

    inode: int
    size: int
    mtime_ns: int
    ctime_ns: int

    @classmethod
    def of(cls, stat: os.stat_result) -> FileVersion:
        return cls(stat.st_ino, stat.st_size, stat.st_mtime_ns, stat.st_ctime_ns)


def file_version(path: Path | str, *, follow_symlinks: bool = True) -> FileVersion | None:
    """The version of the file at ``path`` (of a link itself unless ``follow_symlinks``); None when
    there is none to stat."""
    try:
        return FileVersion.of(os.stat(path, follow_symlinks=follow_symlinks))
    except OSError:
        return None
