"""PNG files checked without decoding them: signature, size, header and chunks up to IEND.

What "up to date" asks of a picture, apart from :mod:`terravolve.core.images` so that telling a
picture up to date imports neither OpenImageIO nor numpy (core.images re-exports these names).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import ImageError, InputError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: The most pixels an image may declare (50 megapixels; an 8K UHD picture, 7680x4320, is 33).
#: The header is read first, so a small file declaring 60000x60000 never allocates gigabytes.
MAX_PIXELS = 50_000_000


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


#: The most bytes an image file may hold (a PNG of 50 megapixels of 16-bit RGBA stored without
#: compression is 400 MB): checked from the file's size before anything is read, so a huge or
#: sparse file is refused at once.
MAX_IMAGE_BYTES = 512 * 1024 * 1024

#: What a file that is not a PNG starts with, to say what it is.
_MAGIC = ((b"\xff\xd8\xff", "a JPEG"), (b"GIF8", "a GIF"), (b"II*\x00", "a TIFF"), (b"MM\x00*", "a TIFF"),
          (b"v/1\x01", "an OpenEXR image"), (b"#?RADIANCE", "a Radiance HDR"), (b"#?RGBE", "a Radiance HDR"),
          (b"BM", "a BMP"), (b"RIFF", "a RIFF (WebP) file"))


def _what_it_is(head: bytes) -> str:
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    return "empty" if not head else "no image format known here"


def png_file_problem(path: Path, whole: bool) -> str | None:
    """What is wrong with the PNG at ``path``, from its size, signature and header (and, when
    ``whole``, its chunks up to IEND, walked by seeking: no chunk's data is read); None when
    nothing is. Memory stays small however large the file claims or is.

    Raises:
        InputError: it is not a regular file. OSError: it cannot be opened.
    """
    with atomic.open_regular(path) as handle:
        size = os.fstat(handle.fileno()).st_size
        if size > MAX_IMAGE_BYTES:
            return (f"file of {size} bytes is above the limit of {MAX_IMAGE_BYTES // (1024 * 1024)} MiB "
                    "for an image (refused before reading)")
        head = handle.read(len(PNG_SIGNATURE) + 16)  # signature, then IHDR's length, type, width, height
        if not head.startswith(PNG_SIGNATURE):
            return f"named .png but is not a PNG ({_what_it_is(head)})"
        if len(head) < len(PNG_SIGNATURE) + 16 or head[12:16] != b"IHDR":
            return "truncated PNG (no IHDR chunk first)"
        width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        if width * height > MAX_PIXELS:
            return (f"image of {width}x{height} pixels is above the limit of "
                    f"{MAX_PIXELS // 1_000_000} megapixels (refused before decoding)")
        if not whole:
            return None
        position = len(PNG_SIGNATURE)
        while position + 8 <= size:
            handle.seek(position)
            header = handle.read(8)
            if len(header) < 8:
                break
            length, kind = int.from_bytes(header[:4], "big"), header[4:8]
            end = position + 12 + length
            if end > size:
                return f"truncated PNG (cut inside its {kind.decode('latin-1')!r} chunk)"
            if kind == b"IEND":
                return None
            position = end
        return "truncated PNG (no IEND chunk)"


def is_whole_png(path: Path | str) -> bool:
    """True when ``path`` is a regular file holding a PNG that is not cut short (it reaches IEND),
    within the size and pixel limits.

    What "up to date" asks of a picture: a render or copy interrupted by a full
    disk or a kill leaves a file that looks like a PNG but is not whole.
    """
    try:
        return png_file_problem(Path(path), whole=True) is None
    except (OSError, InputError):
        return False
