"""What the studio keeps between requests: files read once while they stay the same, thumbnails.

A long-running studio reads the same genome files on every page; they change only
when a generation is bred (new files) or a file is replaced (a new inode, a new
time). FileMemo keeps what a loader made of a file under the file's stat
(inode, size, modification and change times), and reads it again when any of
them changes. Fingerprint is the same idea for a value read from many files
(the agreement line reads every generation's ranking): its key is the stat of
each of them.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable
from pathlib import Path
from typing import Generic, TypeVar

from terravolve.core.filestat import FileVersion, file_version

T = TypeVar("T")

#: A file's identity and version (terravolve.core.filestat); None when absent.
StatKey = FileVersion | None


def stat_key(path: Path | str) -> StatKey:
    """What changes when a file is written, replaced, renamed or tagged (ctime); None if absent."""
    return file_version(path)


def folder_key(folder: Path) -> tuple[tuple[str, StatKey], ...]:
    """Every entry of a folder with its stat key (a rename, a new file or a new tag changes it)."""
    try:
        with os.scandir(folder) as entries:
            found = []
            for entry in entries:
                try:
                    found.append((entry.name, FileVersion.of(entry.stat(follow_symlinks=False))))
                except OSError:
                    continue
    except OSError:
        return ()
    return tuple(sorted(found))


class Memo(Generic[T]):
    """Values kept under a key that says when they are out of date (least recently used go first)."""

    def __init__(self, size: int = 4096) -> None:
        self.size = size
        self._values: OrderedDict[Hashable, tuple[Hashable, T]] = OrderedDict()
        self._lock = threading.Lock()

    def kept(self, name: Hashable, version: Hashable) -> tuple[bool, T | None]:
        """``(True, value)`` when ``name`` is kept at ``version``, else ``(False, None)``: no load."""
        with self._lock:
            kept = self._values.get(name)
            if kept is not None and kept[0] == version:
                self._values.move_to_end(name)
                return True, kept[1]
        return False, None

    def get(self, name: Hashable, version: Hashable, load: Callable[[], T]) -> T:
        """The value of ``name`` at ``version``: kept, or ``load()``-ed (and kept) when out of date.

        The version is taken before loading, so a file that changes while it is read
        is read again next time.
        """
        with self._lock:
            kept = self._values.get(name)
            if kept is not None and kept[0] == version:
                self._values.move_to_end(name)
                return kept[1]
        value = load()  # outside the lock: loads of different names run side by side
        with self._lock:
            self._values[name] = (version, value)
            self._values.move_to_end(name)
            while len(self._values) > self.size:
                self._values.popitem(last=False)
        return value


class FileMemo(Generic[T]):
    """``load(path)`` of files, kept while each file's stat key stays the same."""

    def __init__(self, load: Callable[[Path], T], size: int = 4096) -> None:
        self.load = load
        self._memo: Memo[T] = Memo(size)

    def __call__(self, path: Path) -> T:
        return self._memo.get(str(path), stat_key(path), lambda: self.load(path))


def fingerprint(files: Iterable[Path], folders: Iterable[Path] = ()) -> Hashable:
    """The stat keys of ``files`` and of every entry of ``folders``: a version of what they hold."""
    return (tuple((str(path), stat_key(path)) for path in files),
            tuple((str(folder), folder_key(folder)) for folder in folders))
