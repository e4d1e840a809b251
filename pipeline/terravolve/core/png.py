"""Whole-PNG checks that decode nothing: what "up to date" asks of a picture.

Here, apart from :mod:`terravolve.core.images`, so that telling a picture up to date imports
neither OpenImageIO nor numpy (core.images re-exports these names).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import ImageError, InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_chunks(data: bytes) -> Iterator[tuple[bytes, int, int]]:
    """(type, start, end) of each chunk of a PNG, up to and including IEND.

    A chunk is ``data[start:end]``: length, type, data, CRC (its data is
    ``data[start + 8:end - 4]``). Nothing is decoded and CRCs are not checked;
    anything after IEND is ignored.

    Raises:
        ImageError: ``data`` has no PNG signature, or is cut short (inside a
            chunk, or before IEND). It names no file: callers add theirs.
    """
    if not data.startswith(PNG_SIGNATURE):
        raise ImageError("not a PNG (no PNG signature)")
    position = len(PNG_SIGNATURE)
    while position + 8 <= len(data):
        length = int.from_bytes(data[position:position + 4], "big")
        kind = data[position + 4:position + 8]
        end = position + 12 + length
        if end > len(data):
            raise ImageError(f"truncated PNG (cut inside its {kind.decode('latin-1')!r} chunk)")
        yield kind, position, end
        if kind == b"IEND":
            return
        position = end
    raise ImageError("truncated PNG (no IEND chunk)")


def is_whole_png(path: Path | str) -> bool:
    """True when ``path`` is a regular file holding a PNG that is not cut short (it reaches IEND).

    What "up to date" asks of a picture: a render or copy interrupted by a full
    disk or a kill leaves a file that looks like a PNG but is not whole.
    """
    try:
        data = atomic.read_regular(Path(path))
        for _ in png_chunks(data):
            pass
    except (OSError, ImageError, InputError):
        return False
    return True
