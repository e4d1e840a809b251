"""Tab-separated tables: the one reader and writer of every TSV a run keeps.

The tables are ``scores.tsv`` (terravolve.score.scores), the render manifest
``renders.tsv`` (terravolve.render.manifest), the shard manifests
(terravolve.render.shard), ``ranking.tsv`` (terravolve.rank.ranking) and
``history.tsv`` (terravolve.report.history). Each is text in one shape::

    # comment lines (a format version, what the columns mean)
    id      status    seconds
    g0003-00  copied  0.0

``#`` lines and blank lines may stand anywhere; the first other line is the
header, every later one a row, cells separated by tabs. The modules that own
a table say what its comments and columns mean; this one only reads and
writes the shape. A table is read only from a regular file, opened without
blocking (terravolve.core.atomic.read_text): a FIFO or a folder where a table
should be is refused with one line naming it, never waited on. It is written
atomically (a temporary file, then a rename), and by default only when its
text changes, so make's timestamps stay meaningful.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import TerravolveError

#: Starts a comment line.
COMMENT = "#"
#: Separates the cells of a line.
SEPARATOR = "\t"

#: What kept a table from being read: it cannot be opened (OSError), or it is not UTF-8 text.
Unreadable = OSError | UnicodeDecodeError
#: Makes the error a table's owner raises when its file cannot be read (cannot_read, mostly).
Problem = Callable[[Unreadable, Path], Exception]


def cannot_read(kind: type[TerravolveError]) -> Problem:
    """The Problem of most tables: a ``kind`` error saying ``cannot read: <why>``, naming the file."""
    def problem(exc: Unreadable, path: Path) -> Exception:
        return kind(f"cannot read: {exc}", path)

    return problem


@dataclass(frozen=True)
class Table:
    """A table as read: its comment lines, its header and its rows, cells as written."""

    comments: tuple[str, ...]
    header: tuple[str, ...] | None
    rows: tuple[tuple[str, ...], ...]

    def missing(self, columns: Iterable[str]) -> list[str]:
        """The ``columns`` the header (cells stripped of spaces) lacks, in the order given."""
        names = {name.strip() for name in self.header or ()}
        return [column for column in columns if column not in names]

    def require(self, columns: Iterable[str], kind: type[TerravolveError], path: Path) -> None:
        """A ``kind`` error naming ``path`` and the ``columns`` its header lacks, if any."""
        missing = self.missing(columns)
        if missing:
            raise kind(f"missing column(s) {', '.join(missing)}", path)

    def records(self) -> list[dict[str, str]]:
        """Every row as header name → cell, names and cells stripped of spaces; a short row's
        missing cells are empty, a long row's extra cells are dropped."""
        names = [name.strip() for name in self.header or ()]
        return [{name: (row[i].strip() if i < len(row) else "") for i, name in enumerate(names)}
                for row in self.rows]


def parse_table(text: str) -> Table:
    """The comments, header and rows of a table's text (blank lines skipped)."""
    comments: list[str] = []
    header: tuple[str, ...] | None = None
    rows: list[tuple[str, ...]] = []
    for line in text.splitlines():
        if line.startswith(COMMENT):
            comments.append(line)
        elif not line.strip():
            continue
        elif header is None:
            header = tuple(line.split(SEPARATOR))
        else:
            rows.append(tuple(line.split(SEPARATOR)))
    return Table(tuple(comments), header, tuple(rows))


def read_table_text(path: Path, problem: Problem, *, required: bool = False) -> str | None:
    """The UTF-8 text of the table at ``path``, or None when there is no file (with ``required``,
    a missing file is a problem like any other that keeps it from being opened).

    Raises:
        InputError: it is not a regular file (a FIFO, a folder): one line naming it (exit 3).
        what ``problem`` makes of an OSError (it cannot be opened) or a UnicodeDecodeError.
    """
    try:
        return atomic.read_text(path)
    except (OSError, UnicodeDecodeError) as exc:
        if isinstance(exc, FileNotFoundError) and not required:
            return None
        raise problem(exc, path) from None


def read_table(path: Path, problem: Problem, *, required: bool = False) -> Table | None:
    """The table at ``path``, or None when there is no file (as for read_table_text)."""
    text = read_table_text(path, problem, required=required)
    return None if text is None else parse_table(text)


def read_run_table(path: Path, kind: type[TerravolveError], columns: Iterable[str]) -> Table | None:
    """A run's table with at least ``columns``, or None when there is none; every problem is a
    ``kind`` error naming the file (``cannot read: …``, ``missing column(s) …``)."""
    table = read_table(path, cannot_read(kind))
    if table is not None:
        table.require(columns, kind, path)
    return table


def format_table(header: Sequence[str], rows: Iterable[Sequence[str]], comments: Iterable[str] = ()) -> str:
    """A table's text: the comment lines (each starting ``#``), the header, the rows, in that order."""
    lines = [*comments, SEPARATOR.join(header), *(SEPARATOR.join(row) for row in rows)]
    return "\n".join(lines) + "\n"


def write_table(path: Path, text: str, *, always: bool = False) -> bool:
    """Write a table's text atomically; only when it changes unless ``always``. Whether it was written.

    Raises:
        WriteError: it cannot be written.
    """
    if always:
        atomic.write_text(path, text)
        return True
    return atomic.write_if_changed(path, text.encode("utf-8"))
