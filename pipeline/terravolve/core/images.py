"""The one module that reads and writes images, through OpenImageIO.

No other module imports OpenImageIO: the report draws its contact sheets on a
:class:`Canvas` and reads back the digests its images carry with
:func:`read_text_attribute`.

Every picture a measure sees goes through :func:`read_grey8`, which turns any
PNG, JPEG, TIFF or EXR (8 or 16 bit, float or half; grey, RGB or RGBA) into
the 8-bit grey image of docs/architecture.md: channels are first brought to 8 bits, then
``k = round(0.299 R + 0.587 G + 0.114 B)``. Alpha is ignored.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from terravolve.core import atomic
from terravolve.core.errors import ImageError, InputError, TerravolveError, WriteError
from terravolve.core.png import MAX_IMAGE_BYTES as MAX_IMAGE_BYTES
from terravolve.core.png import MAX_PIXELS as MAX_PIXELS
from terravolve.core.png import PNG_SIGNATURE as PNG_SIGNATURE
from terravolve.core.png import is_whole_png as is_whole_png
from terravolve.core.png import png_chunks as png_chunks
from terravolve.core.png import png_file_problem as _png_file_problem

#: Integer luma weights (x1000) so the grey conversion is exact integer arithmetic.
_LUMA_WEIGHTS = (299, 587, 114)
_WRITABLE_TYPES = {np.dtype(np.uint8): "uint8", np.dtype(np.uint16): "uint16",
                   np.dtype(np.float32): "float"}


def _first_line(message: str) -> str:
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    return lines[0] if lines else "unknown error"


def _require_regular(path: Path) -> None:
    """ImageError unless ``path`` is a regular file (or missing: OpenImageIO names that), so a FIFO
    named like a picture is refused instead of blocking the reader."""
    try:
        atomic.open_regular(path).close()
    except OSError:
        return
    except InputError as exc:
        raise ImageError(f"cannot read image: {exc.message}", path) from None


def _check_png(path: Path, whole: bool = True) -> None:
    """ImageError for a file named .png that is no PNG (a JPEG renamed), is too large, declares
    too many pixels, or (``whole``) is cut short, before libpng or OpenImageIO see it.

    libpng reports a truncated file on the process's stderr itself, above the
    one-line error; walking the chunks up to IEND finds the cut without decoding
    anything (or reading more than their headers).
    """
    try:
        problem = _png_file_problem(path, whole)
    except OSError:
        return  # OpenImageIO reports what cannot be read
    if problem is not None:
        raise ImageError(f"cannot read image: {problem}", path)


def _check_size(path: Path) -> None:
    """ImageError for an image file above MAX_IMAGE_BYTES, from its size alone."""
    try:
        size = path.stat().st_size
    except OSError:
        return
    if size > MAX_IMAGE_BYTES:
        raise ImageError(f"cannot read image: file of {size} bytes is above the limit of "
                         f"{MAX_IMAGE_BYTES // (1024 * 1024)} MiB for an image (refused before reading)", path)


def _open(path: Path, whole: bool = True) -> Any:
    """An open OpenImageIO ImageInput of ``path``; ImageError when it is no image.

    ``whole=False`` is for reading the header only: a PNG is then not checked
    for truncation (its pixels are never decoded).
    """
    import OpenImageIO as oiio

    _require_regular(path)
    if path.suffix.lower() == ".png":
        _check_png(path, whole)
    else:
        _check_size(path)

    # Colours as stored: a PNG's colour under alpha 0 is not premultiplied away.
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)
    image = oiio.ImageInput.open(str(path), config)
    if image is None:
        raise ImageError(f"cannot read image: {_first_line(oiio.geterror())}", path)
    spec = image.spec()
    if spec.width < 1 or spec.height < 1 or spec.nchannels < 1:
        image.close()
        raise ImageError("image has no pixels", path)
    if spec.width * spec.height > MAX_PIXELS:
        image.close()
        raise ImageError(f"image of {spec.width}x{spec.height} pixels is above the limit of "
                         f"{MAX_PIXELS // 1_000_000} megapixels (refused before decoding)", path)
    return image


def image_size(path: Path | str) -> tuple[int, int]:
    """(width, height) of an image, from its header only."""
    image = _open(Path(path), whole=False)
    spec = image.spec()
    image.close()
    return spec.width, spec.height


def _read_channels(path: Path) -> npt.NDArray[Any]:
    """The colour channels (at most three) of subimage 0, as 8-bit values (H, W, C)."""
    import OpenImageIO as oiio

    image = _open(path)
    try:
        spec = image.spec()
        # One channel is grey, two are grey + alpha, three or more start with R, G, B.
        channels = 3 if spec.nchannels >= 3 else 1
        basetype = spec.format.basetype
        # (Compared through TypeDesc: the BASETYPE enum's aliases do not compare equal.)
        # 8 and 16 bit are read as integers so the conversion is exact; the rest
        # (float, half, other integer widths) as float64, where round(x * 255) is exact enough.
        if basetype == oiio.TypeDesc("uint8").basetype:
            kind = "uint8"
        elif basetype == oiio.TypeDesc("uint16").basetype:
            kind = "uint16"
        else:
            kind = "double"
        pixels = image.read_image(0, 0, 0, channels, kind)
        # Some readers return data and only record the error (a truncated JPEG).
        error = image.geterror()
        if pixels is None or error:
            raise ImageError(f"cannot read image: {_first_line(error or oiio.geterror())}", path)
    finally:
        image.close()
    pixels = np.asarray(pixels).reshape(spec.height, spec.width, channels)
    if kind == "uint8":
        return pixels
    if kind == "uint16":
        # round(v * 255 / 65535) exactly; no value sits on a half, so no tie rule is needed.
        return ((pixels.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    return np.asarray(np.floor(np.clip(pixels, 0.0, 1.0) * 255.0 + 0.5), dtype=np.uint8)  # halves up


def grey8(pixels: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """The 8-bit grey image of 8-bit pixels (H, W), (H, W, 1) or (H, W, 3+; alpha ignored).

    ``k = round(0.299 R + 0.587 G + 0.114 B)``, computed in integers (halves round up).
    """
    if pixels.dtype != np.uint8:
        raise ValueError(f"grey8 wants 8-bit pixels, not {pixels.dtype}")
    if pixels.ndim == 2:
        return pixels
    if pixels.shape[2] < 3:
        return np.ascontiguousarray(pixels[:, :, 0])
    r, g, b = (pixels[:, :, i].astype(np.uint32) for i in range(3))
    wr, wg, wb = _LUMA_WEIGHTS
    return np.asarray((r * wr + g * wg + b * wb + 500) // 1000, dtype=np.uint8)


def read_grey8(path: Path | str) -> npt.NDArray[np.uint8]:
    """Read any supported image as the 8-bit grey image (H, W) the measures use.

    Raises:
        ImageError: the file is missing, empty, truncated or not an image.
    """
    return grey8(_read_channels(Path(path)))


def read_rgb8(path: Path | str) -> npt.NDArray[np.uint8]:
    """Read any supported image as 8-bit RGB (H, W, 3); a grey image gives three equal channels.

    Raises:
        ImageError: the file is missing, empty, truncated or not an image.
    """
    pixels = _read_channels(Path(path))
    if pixels.shape[2] >= 3:
        return np.ascontiguousarray(pixels[:, :, :3]) if pixels.shape[2] > 3 else pixels
    return np.repeat(pixels[:, :, :1], 3, axis=2)


def read_grey16(path: Path | str) -> npt.NDArray[np.uint16]:
    """Read a one-channel 16-bit PNG (a height map) as its 16-bit values (H, W), unconverted.

    Raises:
        ImageError: the file is missing, truncated, not an image, or not 16-bit grey.
    """
    import OpenImageIO as oiio

    path = Path(path)
    image = _open(path)
    try:
        spec = image.spec()
        if spec.nchannels != 1 or spec.format.basetype != oiio.TypeDesc("uint16").basetype:
            raise ImageError(f"not a 16-bit grey image ({spec.nchannels} channel(s) of {spec.format})", path)
        pixels = image.read_image(0, 0, 0, 1, "uint16")
        error = image.geterror()
        if pixels is None or error:
            raise ImageError(f"cannot read image: {_first_line(error or oiio.geterror())}", path)
    finally:
        image.close()
    return np.asarray(pixels).reshape(spec.height, spec.width)


def read_linear_rgb(path: Path | str) -> npt.NDArray[np.float32]:
    """Read a high-dynamic-range image (Radiance HDR, EXR) as linear float RGB (H, W, 3).

    Raises:
        ImageError: the file is missing, truncated or not an image.
    """
    import OpenImageIO as oiio

    path = Path(path)
    image = _open(path)
    try:
        spec = image.spec()
        channels = 3 if spec.nchannels >= 3 else 1
        pixels = image.read_image(0, 0, 0, channels, "float")
        error = image.geterror()
        if pixels is None or error:
            raise ImageError(f"cannot read image: {_first_line(error or oiio.geterror())}", path)
    finally:
        image.close()
    array = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, channels)
    return array if channels == 3 else np.repeat(array, 3, axis=2)


#: Above this many pixels a picture drawn on a Canvas is read reduced (read_reduced_rgb), never whole.
REDUCE_ABOVE_PIXELS = 4_000_000


def read_reduced_rgb(path: Path | str, at_least: tuple[int, int]) -> npt.NDArray[np.float32]:
    """An image as linear float RGB (H, W, 3) in 0..1 of its stored values, reduced by the
    largest whole factor that keeps it at least ``at_least`` (width, height): each output pixel
    the mean of a factor x factor block (an odd last row or column of blocks dropped). It is
    read one band of rows at a time, so memory is the reduced image's and one band's.

    Raises:
        ImageError: the file is missing, truncated, too large or not an image.
    """
    path = Path(path)
    image = _open(path)
    try:
        spec = image.spec()
        factor = max(1, min(spec.width // max(1, at_least[0]), spec.height // max(1, at_least[1])))
        channels = 3 if spec.nchannels >= 3 else 1
        out_w, out_h = spec.width // factor, spec.height // factor
        reduced = np.empty((out_h, out_w, channels), dtype=np.float32)
        for row in range(out_h):
            band = image.read_scanlines(0, 0, row * factor, (row + 1) * factor, 0, 0, channels, "float")
            error = image.geterror()
            if band is None or error:
                raise ImageError(f"cannot read image: {_first_line(error or 'no pixels')}", path)
            band = np.asarray(band, dtype=np.float32).reshape(factor, spec.width, channels)
            blocks = band[:, :out_w * factor].reshape(factor, out_w, factor, channels)
            reduced[row] = blocks.mean(axis=(0, 2))
    finally:
        image.close()
    return reduced if channels == 3 else np.repeat(reduced, 3, axis=2)


def _check_written(tmp: Path, path: Path) -> None:
    """WriteError unless the image written to ``tmp`` is whole, before it becomes ``path``.

    OpenImageIO can report success for a file a full disk cut short (even to 0 bytes);
    a PNG must run to its IEND chunk, any other format must at least not be empty.
    """
    try:
        whole = is_whole_png(tmp) if tmp.suffix.lower() == ".png" else tmp.stat().st_size > 0
        full = os.statvfs(tmp.parent).f_bavail == 0
    except OSError as exc:
        raise WriteError(f"cannot write: {exc.strerror}", path) from None
    if not whole:
        cause = os.strerror(errno.ENOSPC) if full else "the image came out incomplete"
        raise WriteError(f"cannot write: {cause}", path)


def write_image(path: Path | str, pixels: npt.ArrayLike, attributes: dict[str, bytes] | None = None) -> None:
    """Write pixels (H, W) or (H, W, C) atomically; the format follows the suffix.

    uint8 and uint16 keep their depth, float32 is written as float (e.g. EXR).
    The file appears under its name only once complete, with the extended
    ``attributes`` given (those of the picture it replaces: atomic.user_attributes).
    """
    import OpenImageIO as oiio

    path = Path(path)
    array = np.ascontiguousarray(pixels)
    if array.dtype not in _WRITABLE_TYPES:
        raise ValueError(f"cannot write {array.dtype} pixels (use uint8, uint16 or float32)")
    if array.ndim == 2:
        array = array[:, :, np.newaxis]
    if array.ndim != 3 or 0 in array.shape:
        raise ValueError(f"pixels must be (H, W) or (H, W, C), not {array.shape}")
    height, width, channels = array.shape
    # The temporary name keeps the suffix: OpenImageIO picks the format from it.
    with atomic.replacing(path, suffix=path.suffix, attributes=attributes) as tmp:
        output = oiio.ImageOutput.create(str(tmp))
        if output is None:
            raise TerravolveError(f"cannot write image: {_first_line(oiio.geterror())}", path)
        spec = oiio.ImageSpec(width, height, channels, _WRITABLE_TYPES[array.dtype])
        spec.attribute("oiio:UnassociatedAlpha", 1)  # pixels are written as given
        ok = output.open(str(tmp), spec) and output.write_image(array)
        error = output.geterror()
        output.close()
        if not ok or error:
            raise ImageError(f"cannot write image: {_first_line(error)}", path)
        _check_written(tmp, path)

def write_png(path: Path | str, pixels: npt.ArrayLike, attributes: dict[str, bytes] | None = None) -> None:
    """Write a grey or RGB(A) PNG atomically (uint8, or uint16 for a 16-bit PNG), with ``attributes``."""
    if Path(path).suffix.lower() != ".png":
        raise ValueError(f"{path}: write_png writes .png files")
    write_image(path, pixels, attributes)


def read_text_attribute(path: Path | str, key: str) -> str | None:
    """The text attribute ``key`` of an image (a PNG text chunk), from its header only.

    None when there is no such file, it cannot be read as an image, or it has
    no text under ``key``: a caller treats all three as "nothing stored".
    """
    path = Path(path)
    if not path.is_file():
        return None
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    if image is None:
        oiio.geterror()  # clear it: a damaged file simply has no attribute
        return None
    try:
        value = image.spec().getattribute(key)
    finally:
        image.close()
    return value if isinstance(value, str) else None


Colour = tuple[float, float, float]


class Canvas:
    """An 8-bit RGB picture to draw on: filled boxes, text and other pictures fitted in boxes.

    Coordinates are pixels from the top-left corner; colours are RGB in 0..1.
    Fonts are OpenImageIO's font names (e.g. the DroidSans its wheel ships).
    """

    def __init__(self, width: int, height: int, background: Colour = (0.0, 0.0, 0.0)) -> None:
        import OpenImageIO as oiio

        self._oiio = oiio
        self._iba = oiio.ImageBufAlgo
        self._buf = oiio.ImageBuf(oiio.ImageSpec(width, height, 3, "uint8"))
        self.fill(background, 0, 0, width, height)

    def fill(self, colour: Colour, x: int, y: int, width: int, height: int) -> None:
        roi = self._oiio.ROI(x, x + width, y, y + height, 0, 1, 0, 3)
        self._iba.fill(self._buf, colour, roi)

    def text_width(self, text: str, size: int, font: str) -> int:
        roi = self._iba.text_size(text, size, font)
        return int(roi.width) if roi.defined else len(text) * size

    def fitted(self, text: str, width: int, size: int, font: str) -> str:
        """``text``, shortened with an ellipsis until it fits ``width`` pixels."""
        if self.text_width(text, size, font) <= width:
            return text
        while len(text) > 1 and self.text_width(text + "…", size, font) > width:
            text = text[:-1]
        return text.rstrip() + "…"

    def text(self, x: int, baseline: int, text: str, size: int, font: str, colour: Colour) -> int:
        """Draw text with its baseline at ``baseline``; returns the x after it.

        Raises:
            TerravolveError: the font cannot be found or drawn with.
        """
        if not text:
            return x
        if not self._iba.render_text(self._buf, x, baseline, text, size, font, colour):
            raise TerravolveError(f"cannot draw text with font {font!r}: "
                                  f"{self._buf.geterror() or self._oiio.geterror()}")
        return x + self.text_width(text, size, font)

    def picture(self, path: Path | str, x: int, y: int, width: int, height: int,
                filtername: str = "") -> bool:
        """Paste a picture fitted (letterboxed) into the box; False when it cannot be read.

        ``filtername`` names OpenImageIO's resize filter ("": its default, lanczos3).
        """
        try:
            source_size = image_size(path)  # the header: refuses what is above MAX_PIXELS before decoding
        except TerravolveError:
            return False
        if source_size[0] * source_size[1] > REDUCE_ABOVE_PIXELS:
            try:
                source = self._reduced(Path(path), width, height)
            except TerravolveError:
                return False
        else:
            source = self._oiio.ImageBuf(str(path))
        if source.has_error or source.spec().nchannels < 1:
            source.geterror()
            return False
        channels = source.spec().nchannels
        rgb = self._iba.channels(source, (0, 1, 2) if channels >= 3 else (0, 0, 0))
        roi = self._oiio.ROI(0, width, 0, height, 0, 1, 0, 3)
        fitted = self._iba.fit(rgb, filtername=filtername, roi=roi, fillmode="letterbox")
        if fitted.has_error or source.has_error:
            source.geterror()
            fitted.geterror()
            return False
        return bool(self._iba.paste(self._buf, x, y, 0, 0, fitted))

    def _reduced(self, path: Path, width: int, height: int) -> Any:
        """The picture at ``path`` read a few rows at a time and box-averaged down to about twice
        the box (``width`` x ``height``), as an ImageBuf of its (at most three) colour channels:
        a large picture is never held whole, so drawing it costs memory for its reduction only."""
        pixels = read_reduced_rgb(path, (2 * width, 2 * height))
        reduced = self._oiio.ImageBuf(self._oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 3, "float"))
        reduced.set_pixels(self._oiio.ROI(0, pixels.shape[1], 0, pixels.shape[0], 0, 1, 0, 3), pixels)
        return reduced

    def write(self, path: Path | str, text: Mapping[str, str] | None = None) -> None:
        """Write the picture atomically (the format follows the suffix) with ``text`` attributes.

        Raises:
            TerravolveError: the file cannot be written (the error names ``path``).
        """
        path = Path(path)
        for key, value in (text or {}).items():
            self._buf.specmod().attribute(key, value)
        with atomic.replacing(path, suffix=path.suffix) as tmp:
            if not self._buf.write(str(tmp)):
                error = self._buf.geterror() or self._oiio.geterror()
                raise TerravolveError(f"cannot write image: {_first_line(error)}", path)
            _check_written(tmp, path)
