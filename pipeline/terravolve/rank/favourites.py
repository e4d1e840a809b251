"""Favourites: the genomes a person keeps, in a plain file of the run (``renders/keep.txt``).

The file holds one genome id a line, in the order they were kept; blank lines
and ``#`` comments are allowed, so it may be edited by hand. ``terravolve keep``
writes it (atomically); the gallery and the studio mark what it names.
"""

from __future__ import annotations

from collections.abc import Iterable

from terravolve.core import atomic
from terravolve.core.errors import DamagedFileError, GenomeError, InputError
from terravolve.core.paths import Layout, format_id_lines, genome_id_of, id_lines

HEADER = "# favourites (terravolve keep): one genome id a line\n"


def genome_ids_of(layout: Layout, names: Iterable[str]) -> list[str]:
    """The ids that command-line arguments name (ids, or picture names like ``1-g0003-07.png``),
    each once, in order; every one must be a genome of the run.

    Raises:
        GenomeError: an argument is no id, or names no genome of the run: one line naming
            them (exit 3).
    """
    ids = list(dict.fromkeys(genome_id_of(name) for name in names))
    missing = [gid for gid in ids if not layout.genome_file(gid).is_file()]
    if missing:
        raise GenomeError(f"no genome {', '.join(missing)} in this run", layout.genomes_dir)
    return ids


def read_favourites(layout: Layout) -> list[str]:
    """The kept ids, in the file's order (none when there is no file).

    Raises:
        DamagedFileError: a line is not a genome id, or the file is not a regular file (exit 3).
    """
    path = layout.keep_file
    try:
        text = atomic.read_regular(path).decode("utf-8")
    except FileNotFoundError:
        return []
    except UnicodeDecodeError:
        raise DamagedFileError("is not UTF-8 text (one genome id a line)", path) from None
    except InputError as exc:
        raise DamagedFileError(exc.message, path) from None
    listed, bad = id_lines(text)
    if bad:
        number, entry = bad[0]
        raise DamagedFileError(f"line {number}: {entry[:40]!r} is not a genome id (like g0003-07)", path)
    return list(dict.fromkeys(gid for _, gid in listed))


def write_favourites(layout: Layout, ids: Iterable[str]) -> None:
    """Write the kept ids (atomically: a temporary file, then a rename)."""
    atomic.write_text(layout.keep_file, format_id_lines(HEADER, ids))


def keep(layout: Layout, names: Iterable[str]) -> tuple[list[str], list[str]]:
    """Mark genomes as favourites; (newly kept ids, all kept ids)."""
    wanted = genome_ids_of(layout, names)
    kept = read_favourites(layout)
    added = [gid for gid in wanted if gid not in kept]
    if added:
        write_favourites(layout, kept + added)
    return added, kept + added


def unkeep(layout: Layout, names: Iterable[str]) -> tuple[list[str], list[str]]:
    """Take genomes off the favourites (ids that are no genome any more may go too);
    (removed ids, the kept ids left)."""
    wanted = [genome_id_of(name) for name in names]
    kept = read_favourites(layout)
    removed = [gid for gid in kept if gid in wanted]
    left = [gid for gid in kept if gid not in wanted]
    if removed:
        write_favourites(layout, left)
    return removed, left


def favourites_or_none(layout: Layout) -> tuple[set[str], str | None]:
    """The kept ids for a page to mark, and the problem with the file if it cannot be read."""
    try:
        return set(read_favourites(layout)), None
    except DamagedFileError as exc:
        return set(), str(exc)
