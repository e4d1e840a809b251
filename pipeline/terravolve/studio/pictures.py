"""The studio's pictures: their versions, thumbnails made once, and responses a browser keeps.

A picture's version is its modification time and size; its address carries it
(``/picture/<id>?v=<version>``), so the browser may keep what it fetched for
good (``immutable``) and a re-rendered picture gets a new address. A generation's
grid shows thumbnails (JPEG, at most THUMB_WIDTH wide), made from the picture
the first time they are asked for, kept in ``renders/gen-N/.work/thumbs/`` under
the picture's version (so they survive a restart and are remade when the picture
changes) and in memory.
"""

from __future__ import annotations

import hashlib
import logging
from email.utils import formatdate
from pathlib import Path

from starlette.requests import Request
from starlette.responses import FileResponse, Response

from terravolve import atomic
from terravolve.errors import TerravolveError
from terravolve.paths import Layout
from terravolve.studio.cache import Memo

#: Thumbnails are this wide at most (the grid shows them 240-400 CSS pixels wide).
THUMB_WIDTH = 480
THUMB_QUALITY = 85
THUMB_FILTER = "blackman-harris"
#: For addresses that carry a version: the content behind them never changes.
FOREVER = "private, max-age=31536000, immutable"
#: For addresses without one: ask every time (answered 304 when unchanged).
REVALIDATE = "private, no-cache"

log = logging.getLogger(__name__)


def picture_version(picture: Path | None) -> str | None:
    """``<mtime ns>-<size>`` in hex: changes whenever the picture is rendered again; None if absent."""
    if picture is None:
        return None
    try:
        stat = picture.stat()
    except OSError:
        return None
    return f"{stat.st_mtime_ns:x}-{stat.st_size:x}"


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
    """The file with caching headers, or 304 when the browser has this version already."""
    etag = f'"{version}"'
    headers = caching_headers(request, etag, path.stat().st_mtime)
    if _not_modified(request, etag):
        return Response(status_code=304, headers=headers)
    return FileResponse(path, media_type=media_type, headers=headers)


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
    from terravolve.imageio import Canvas, image_size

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

    def prepare(self, generation: int) -> None:
        """Make (or read) the thumbnails of a generation's pictures, so its first view is quick."""
        try:
            pictures = self.layout.pictures_by_id(generation)
        except TerravolveError:
            return
        for gid, picture in pictures.items():
            version = picture_version(picture)
            if version is not None:
                self.get(gid, picture, version)

    def _load(self, gid: str, picture: Path, version: str) -> bytes | None:
        target = self.layout.thumbnail_file(gid, version)
        try:
            return atomic.read_regular(target)
        except FileNotFoundError:
            pass
        except TerravolveError:  # not a regular file: make it anew below
            pass
        try:
            make_thumbnail(picture, target)
            for old in self.layout.thumbnail_files(gid):
                if old != target:
                    old.unlink(missing_ok=True)
            return atomic.read_regular(target)
        except (TerravolveError, OSError) as exc:
            log.warning("no thumbnail of %s: %s", picture, exc)
            return None


def content_version(data: bytes) -> str:
    """A short hash of a file's bytes, for the address of a static file."""
    return hashlib.sha256(data).hexdigest()[:16]
