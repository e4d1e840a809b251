"""The render manifest ``renders/gen-N/renders.tsv``: what rendering did for each picture.

The render stage writes one row per genome: its id, a status, the seconds it
took and the quality its picture was rendered in. The history counts new
renders from it; the studio tells from it the quality a picture has::

    # terravolve renders, format 2
    id        status    seconds  quality
    g0003-00  copied    0.0      draft
    g0003-01  rendered  4.21     draft
    g0003-02  failed    0.5

Statuses are :class:`RenderStatus`, the one vocabulary of render records,
shard manifests and this file: ``rendered`` (POV-Ray ran), ``cached`` (the
picture was up to date), ``copied`` (an identical scene's picture, of this or
an earlier generation, was copied), ``failed``; a ``timeout`` is recorded here
as ``failed``. The quality is empty where no picture was made (a failure).

Format 1 had no version line and no quality column; it is still read (every
quality unknown), and written over as format 2 at the next render.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum

from terravolve.core import tables
from terravolve.core.errors import LayoutError, shown
from terravolve.core.paths import Layout, is_genome_id
from terravolve.render.settings import QUALITY_NAMES


class RenderStatus(StrEnum):
    """What became of one picture's render."""

    RENDERED = "rendered"  # POV-Ray made it
    CACHED = "cached"  # it was up to date
    COPIED = "copied"  # an identical scene's picture was copied
    FAILED = "failed"
    TIMEOUT = "timeout"  # POV-Ray was killed after the time allowed

    @property
    def ok(self) -> bool:
        """The picture is there and up to date."""
        return self in (RenderStatus.RENDERED, RenderStatus.CACHED, RenderStatus.COPIED)

    @property
    def recorded(self) -> RenderStatus:
        """The status renders.tsv keeps (a timeout is a failure there)."""
        return RenderStatus.FAILED if self is RenderStatus.TIMEOUT else self


#: The statuses renders.tsv holds.
MANIFEST_STATUSES = tuple(s for s in RenderStatus if s is s.recorded)
#: The version of renders.tsv written (format 1: no version line, no quality column).
MANIFEST_VERSION = 2
#: The columns every version has; format 2 adds QUALITY_COLUMN.
MANIFEST_COLUMNS = ("id", "status", "seconds")
QUALITY_COLUMN = "quality"


@dataclass(frozen=True)
class ManifestEntry:
    """What the render stage did for one genome."""

    id: str
    status: RenderStatus
    seconds: float = 0.0
    #: The quality its picture was rendered in (None: unknown, or no picture made).
    quality: str | None = None


@dataclass(frozen=True)
class RenderCounts:
    """How a generation's pictures came about."""

    rendered: int = 0
    cached: int = 0
    copied: int = 0
    failed: int = 0
    seconds: float = 0.0

    @property
    def reused(self) -> int:
        """Pictures that cost no render: cached or copied."""
        return self.cached + self.copied

    def by_status(self) -> dict[str, int]:
        """Status → its count, for each status renders.tsv holds, in MANIFEST_STATUSES order."""
        return {status.value: getattr(self, status.value) for status in MANIFEST_STATUSES}


def format_render_manifest(records: Iterable[ManifestEntry]) -> str:
    """The text of a renders.tsv, rows in id order."""
    rows = []
    for record in sorted(records, key=lambda r: r.id):
        if record.status not in MANIFEST_STATUSES:
            raise ValueError(f"unknown render status {record.status!r}")
        rows.append((record.id, record.status, repr(float(record.seconds)), record.quality or ""))
    return tables.format_table((*MANIFEST_COLUMNS, QUALITY_COLUMN), rows,
                               [f"# terravolve renders, format {MANIFEST_VERSION}"])


def write_render_manifest(layout: Layout, generation: int, records: Iterable[ManifestEntry]) -> None:
    """Write (atomically, only when it changes) a generation's renders.tsv."""
    tables.write_table(layout.render_manifest(generation), format_render_manifest(records))


def read_render_manifest(layout: Layout, generation: int) -> list[ManifestEntry] | None:
    """The rows of a generation's renders.tsv, or None when the render stage wrote none.

    Raises:
        LayoutError: the file is unreadable or malformed.
        InputError: it is not a regular file (a FIFO, a folder).
    """
    path = layout.render_manifest(generation)
    table = tables.read_run_table(path, LayoutError, MANIFEST_COLUMNS)
    if table is None:
        return None
    records = []
    for number, row in enumerate(table.records(), start=1):
        gid, status, seconds = (row[c] for c in MANIFEST_COLUMNS)
        quality = row.get(QUALITY_COLUMN) or None  # format 1 has no such column
        if not is_genome_id(gid) or status not in MANIFEST_STATUSES:
            raise LayoutError(f"row {number}: want a genome id and one of "
                              f"{', '.join(MANIFEST_STATUSES)}, not {gid!r} {status!r}", path)
        if quality is not None and quality not in QUALITY_NAMES:
            raise LayoutError(f"row {number}: quality {shown(quality)} is none of {', '.join(QUALITY_NAMES)}", path)
        try:
            duration = float(seconds) if seconds else 0.0
        except ValueError:
            raise LayoutError(f"row {number}: seconds {seconds!r} is not a number", path) from None
        records.append(ManifestEntry(gid, RenderStatus(status), duration if math.isfinite(duration) else 0.0,
                                     quality))
    return records


def count_renders(records: Iterable[ManifestEntry]) -> RenderCounts:
    """Totals per status, and the seconds spent."""
    listed = list(records)
    by_status = Counter(r.status for r in listed)
    return RenderCounts(**{status.value: by_status[status] for status in MANIFEST_STATUSES},
                        seconds=sum(r.seconds for r in listed))
