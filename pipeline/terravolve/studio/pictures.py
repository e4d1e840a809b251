"""The studio's pictures: their versions, thumbnails made once, and responses a browser keeps.

A picture's version is its modification time and size; its address carries it
(``/picture/<id>?v=<version>``), so the browser may keep what it fetched for
good (``immutable``) and a re-rendered picture gets a new address. A generation's
grid shows thumbnails (JPEG, at most THUMB_WIDTH wide), made from the picture
the first time they are asked for, kept in ``renders/gen-N/.work/thumbs/`` under
the picture's version (so they survive a restart and are remade when the picture
changes) and in memory.

A generation's grid asks for one picture per 16 cards: a sheet (a contact sheet
of 4 x 4 thumbnails, in id order, each fitted into a 4:3 cell) that every card
shows a cell of (studio.css's ``.cell-cN``/``.cell-rN``). Sixteen thumbnails
fetched one by one cost a first view about 150 ms more on this machine (measured
against one sheet: bench/studio.py); the browser fetches a sheet once for its 16
``<img>``. A sheet's version is a hash of its pictures' versions.
"""

from __future__ import annotations

import hashlib
import logging
import os
import stat
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from email.utils import formatdate
from pathlib import Path

from starlette.requests import Request
from starlette.responses import Response

from terravolve.core import atomic
from terravolve.core.errors import TerravolveError
from terravolve.core.filestat import file_version
from terravolve.core.paths import Layout, id_of_picture_name
from terravolve.studio.cache import Memo

#: Thumbnails are this wide at most (the grid shows them 240-400 CSS pixels wide).
THUMB_WIDTH = 480
THUMB_QUALITY = 85
THUMB_FILTER = "blackman-harris"
#: A sheet holds SHEET_COLUMNS x SHEET_ROWS cells (studio.css places a cell by these counts).
SHEET_COLUMNS = 4
SHEET_ROWS = 4
SHEET_CELLS = SHEET_COLUMNS * SHEET_ROWS
#: For addresses that carry a version: the content behind them never changes.
FOREVER = "private, max-age=31536000, immutable"
#: For addresses without one: ask every time (answered 304 when unchanged).
REVALIDATE = "private, no-cache"

log = logging.getLogger(__name__)


def servable(layout: Layout, path: Path | None) -> Path | None:
    """``path`` if the studio may send it: a regular file itself (not a link, not hard-linked
    elsewhere), in a folder inside the run; else None. A picture of the run is written by a
    rename, so it is never linked: a link, or a second name of a file outside, is someone
    else's file and is not served."""
    if path is None:
        return None
    try:
        found = path.lstat()
        root = os.path.realpath(layout.root)
        folder = os.path.realpath(path.parent)
    except OSError:
        return None
    inside = folder == root or folder.startswith(root + os.sep)
    return path if stat.S_ISREG(found.st_mode) and found.st_nlink == 1 + _gallery_names(layout, path, found) and inside else None


def _gallery_names(layout: Layout, path: Path, found: os.stat_result) -> int:
    """1 when the run's gallery (``terravolve report``) holds its own name of this picture (its
    report/pictures/<id>.png is a hard link of it, by design), else 0."""
    if found.st_nlink < 2 or (gid := id_of_picture_name(path.name)) is None:
        return 0
    try:
        linked = layout.report_picture(gid).lstat()
    except OSError:
        return 0
    return int((linked.st_dev, linked.st_ino) == (found.st_dev, found.st_ino))


def picture_version(picture: Path | None) -> str | None:
    """``<mtime ns>-<size>`` in hex: changes whenever the picture is rendered again; None if absent."""
    if picture is None or (version := file_version(picture)) is None:
        return None
    return f"{version.mtime_ns:x}-{version.size:x}"


def versioned(url: str, version: str | None) -> str | None:
    return None if version is None else f"{url}?v={version}"


def _http_date(mtime: float) -> str:
    return formatdate(mtime, usegmt=True)


def _not_modified(request: Request, etag: str) -> bool:
    given = request.headers.get("if-none-match", "")
    return any(tag.strip() in (etag, f"W/{etag}", "*") for tag in given.split(",")) if given else False


def caching_headers(request: Request, etag: str, modified: float) -> dict[str, str]:
    """ETag, Last-Modified, and Cache-Control (for good when the address names the version asked for)."""
    return {"ETag": etag, "Last-Modified": _http_date(modified),
            "Cache-Control": FOREVER if request.query_params.get("v") == etag.strip('"') else REVALIDATE}


def file_response(request: Request, path: Path, media_type: str, version: str) -> Response:
    """The file with caching headers, or 304 when the browser has this version already; 404 when
    it is no regular file by the time it is read (it is opened without following a link)."""
    etag = f'"{version}"'
    try:
        modified = path.lstat().st_mtime
        headers = caching_headers(request, etag, modified)
        if _not_modified(request, etag):
            return Response(status_code=304, headers=headers)
        data = atomic.read_regular(path, follow=False)
    except (OSError, TerravolveError):
        return Response("404: no such file\n", status_code=404, media_type="text/plain")
    headers["Accept-Ranges"] = "bytes"
    wanted = byte_range(request.headers.get("range", ""), len(data))
    if wanted is not None:  # a video player asks for parts (to seek)
        start, end = wanted
        if start >= len(data):
            return Response(status_code=416, headers={**headers, "Content-Range": f"bytes */{len(data)}"})
        headers["Content-Range"] = f"bytes {start}-{end}/{len(data)}"
        return Response(data[start:end + 1], status_code=206, media_type=media_type, headers=headers)
    return Response(data, media_type=media_type, headers=headers)


def byte_range(header: str, size: int) -> tuple[int, int] | None:
    """The first and last byte of a Range header's single range (``bytes=0-``, ``bytes=100-199``,
    ``bytes=-500``), the last cut to the file; None for no header, or one this does not answer
    with a part (several ranges: the whole file is sent)."""
    unit, _, spec = header.strip().partition("=")
    if unit.strip().lower() != "bytes" or "," in spec or "-" not in spec:
        return None
    first, _, last = (part.strip() for part in spec.partition("-"))
    if not (first.isdigit() or last.isdigit()) or (first and not first.isdigit()) or (last and not last.isdigit()):
        return None
    if not first:  # the last N bytes
        count = int(last)
        return (max(0, size - count), size - 1) if count else None
    start = int(first)
    end = min(int(last), size - 1) if last else size - 1
    return (start, end) if end >= start or start >= size else None


def bytes_response(request: Request, data: bytes, media_type: str, version: str, modified: float) -> Response:
    """Bytes held in memory, with caching headers, or 304."""
    etag = f'"{version}"'
    headers = caching_headers(request, etag, modified)
    if _not_modified(request, etag):
        return Response(status_code=304, headers=headers)
    return Response(data, media_type=media_type, headers=headers)


def make_thumbnail(picture: Path, target: Path, width: int = THUMB_WIDTH) -> None:
    """Write a JPEG of ``picture`` at most ``width`` wide (its aspect kept), atomically.

    Raises:
        TerravolveError: the picture cannot be read, or the thumbnail written.
    """
    from terravolve.core.images import Canvas, image_size

    source_width, source_height = image_size(picture)
    thumb_width = min(width, source_width)
    thumb_height = max(1, round(source_height * thumb_width / source_width))
    canvas = Canvas(thumb_width, thumb_height)
    if not canvas.picture(picture, 0, 0, thumb_width, thumb_height, THUMB_FILTER):
        raise TerravolveError("cannot read the picture to make its thumbnail", picture)
    target.parent.mkdir(parents=True, exist_ok=True)
    canvas.write(target, {"Compression": f"jpeg:{THUMB_QUALITY}"})


class Thumbnails:
    """A run's thumbnails: on disk once made, in memory once read."""

    def __init__(self, layout: Layout, size: int = 512) -> None:
        self.layout = layout
        self._memo: Memo[bytes | None] = Memo(size)

    def get(self, gid: str, picture: Path, version: str) -> bytes | None:
        """The thumbnail of this version of ``picture``; None when it cannot be made (a damaged picture)."""
        return self._memo.get(gid, version, lambda: self._load(gid, picture, version))

    def kept(self, gid: str, version: str) -> tuple[bool, bytes | None]:
        """``(True, thumbnail)`` when it is in memory already (no file is touched), else ``(False, None)``."""
        return self._memo.kept(gid, version)

    def _load(self, gid: str, picture: Path, version: str) -> bytes | None:
        target = self.layout.thumbnail_file(gid, version)
        try:
            return atomic.read_regular(target, follow=False)
        except FileNotFoundError:
            pass
        except TerravolveError:  # not a regular file: make it anew below
            pass
        try:
            make_thumbnail(picture, target)
            for old in self.layout.thumbnail_files(gid):
                if old != target:
                    old.unlink(missing_ok=True)
            return atomic.read_regular(target, follow=False)
        except (TerravolveError, OSError) as exc:
            log.warning("no thumbnail of %s: %s", picture, exc)
            return None


def content_version(data: bytes) -> str:
    """A short hash of a file's bytes, for the address of a static file."""
    return hashlib.sha256(data).hexdigest()[:16]


@dataclass(frozen=True)
class Cell:
    """Where a card's thumbnail is: sheet ``block`` of its generation, at ``column``, ``row``."""

    block: int
    column: int
    row: int


def sheet_cell(index: int) -> Cell:
    """The cell of the ``index``-th genome (in id order) of a generation."""
    block, place = divmod(index, SHEET_CELLS)
    row, column = divmod(place, SHEET_COLUMNS)
    return Cell(block, column, row)


def sheet_pictures(ids: Sequence[str], pictures: Mapping[str, Path], block: int) -> list[tuple[str, Path | None]]:
    """The genome ids of sheet ``block`` of a generation (ids in id order) and their pictures (None: none)."""
    return [(gid, pictures.get(gid)) for gid in ids[block * SHEET_CELLS:(block + 1) * SHEET_CELLS]]


def sheet_version(cells: Sequence[tuple[str, Path | None]]) -> str | None:
    """A hash of the sheet's ids and their pictures' versions; None when it has no picture at all."""
    versions = [(gid, picture_version(picture)) for gid, picture in cells]
    if all(version is None for _, version in versions):
        return None
    return hashlib.sha256(repr(versions).encode()).hexdigest()[:16]


def cell_size(cells: Sequence[tuple[str, Path | None]], width: int = THUMB_WIDTH) -> tuple[int, int]:
    """A 4:3 cell as wide as the widest picture of the sheet, up to ``width`` (at least 4 x 3)."""
    from terravolve.core.images import image_size

    widest = 4
    for _, picture in cells:
        if picture is None:
            continue
        try:
            widest = max(widest, image_size(picture)[0])
        except TerravolveError:
            continue
    cell_width = min(width, widest) // 4 * 4
    return cell_width, cell_width * 3 // 4


def make_sheet(cells: Sequence[tuple[str, Path | None]], target: Path) -> None:
    """Write a JPEG of the sheet's pictures, each fitted (letterboxed) into its 4:3 cell, atomically.

    A picture that cannot be read leaves its cell dark (its card's large view shows the problem).

    Raises:
        TerravolveError: the sheet cannot be written.
    """
    from terravolve.core.images import Canvas

    width, height = cell_size(cells)
    canvas = Canvas(width * SHEET_COLUMNS, height * SHEET_ROWS)
    for index, (_, picture) in enumerate(cells):
        if picture is not None:
            cell = sheet_cell(index)
            canvas.picture(picture, cell.column * width, cell.row * height, width, height, THUMB_FILTER)
    target.parent.mkdir(parents=True, exist_ok=True)
    canvas.write(target, {"Compression": f"jpeg:{THUMB_QUALITY}"})


class Sheets:
    """A run's sheets of thumbnails: on disk once made, in memory once read."""

    def __init__(self, layout: Layout, size: int = 64) -> None:
        self.layout = layout
        self._memo: Memo[bytes | None] = Memo(size)
        self._making: set[int] = set()
        self._making_lock = threading.Lock()

    def prepare_soon(self, generation: int) -> threading.Thread | None:
        """Make a generation's sheets in a background thread (one at a time per generation: None when
        one is at it already); a page that showed its pictures instead shows the sheets next time."""
        with self._making_lock:
            if generation in self._making:
                return None
            self._making.add(generation)

        def make() -> None:
            try:
                self.prepare(generation)
            finally:
                with self._making_lock:
                    self._making.discard(generation)
        thread = threading.Thread(target=make, name=f"studio-sheets-{generation}", daemon=True)
        thread.start()
        return thread

    def cells(self, generation: int, block: int) -> list[tuple[str, Path | None]]:
        from terravolve.report.gather import generation_pictures

        found, _ = generation_pictures(self.layout, generation)
        pictures = {gid: path for gid, path in found.items() if servable(self.layout, path) is not None}
        return sheet_pictures(self.layout.genome_ids(generation), pictures, block)

    def kept(self, generation: int, block: int, version: str) -> tuple[bool, bytes | None]:
        """``(True, sheet)`` when it is in memory already (no file is touched), else ``(False, None)``."""
        return self._memo.kept((generation, block), version)

    def ready(self, generation: int, block: int, version: str) -> bool:
        """Whether the sheet is made at this version (in memory, or its file on disk): a page shows
        its cells only then, and the pictures themselves until it is."""
        found, data = self.kept(generation, block, version)
        if found:
            return data is not None
        return self.layout.sheet_file(generation, block, version).is_file()

    def get(self, generation: int, block: int, cells: Sequence[tuple[str, Path | None]],
            version: str) -> bytes | None:
        """The sheet of these cells at this version; None when it cannot be made."""
        return self._memo.get((generation, block), version,
                              lambda: self._load(generation, block, cells, version))

    def prepare(self, generation: int) -> None:
        """Make (or read) a generation's sheets, so its first view is quick."""
        try:
            count = len(self.layout.genome_ids(generation))
        except (TerravolveError, OSError):
            return
        for block in range((count + SHEET_CELLS - 1) // SHEET_CELLS):
            cells = self.cells(generation, block)
            version = sheet_version(cells)
            if version is not None:
                self.get(generation, block, cells, version)

    def _load(self, generation: int, block: int, cells: Sequence[tuple[str, Path | None]],
              version: str) -> bytes | None:
        target = self.layout.sheet_file(generation, block, version)
        try:
            return atomic.read_regular(target, follow=False)
        except FileNotFoundError:
            pass
        except TerravolveError:  # not a regular file: make it anew below
            pass
        try:
            make_sheet(cells, target)
            for old in self.layout.sheet_files(generation, block):
                if old != target:
                    old.unlink(missing_ok=True)
            return atomic.read_regular(target, follow=False)
        except (TerravolveError, OSError) as exc:
            log.warning("no sheet %d of generation %d: %s", block, generation, exc)
            return None
