"""Reading any picture as the 8-bit grey image of docs/architecture.md; atomic PNG writes."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import ImageError, TerravolveError
from terravolve.core.images import (
    PNG_SIGNATURE,
    Canvas,
    grey8,
    image_size,
    is_whole_png,
    png_chunks,
    read_grey8,
    read_reduced_rgb,
    read_text_attribute,
    write_image,
    write_png,
)
from tests.helpers.pictures import noise


def luma(rgb: np.ndarray) -> np.ndarray:
    """round(0.299 R + 0.587 G + 0.114 B) with halves up, in exact integers."""
    r, g, b = (rgb[..., i].astype(np.int64) for i in range(3))
    grey: np.ndarray = ((299 * r + 587 * g + 114 * b + 500) // 1000).astype(np.uint8)
    return grey


def smooth_rgb(height: int = 36, width: int = 48) -> np.ndarray:
    y, x = np.mgrid[:height, :width]
    return np.dstack([x * 5, y * 7, 255 - x * 3 - y * 2]).clip(0, 255).astype(np.uint8)


def test_grey_png_reads_back_exactly(tmp_path: Path) -> None:
    grey = noise(1, (37, 53))
    write_png(tmp_path / "a.png", grey)
    assert np.array_equal(read_grey8(tmp_path / "a.png"), grey)


def test_rgb_png_gives_the_luma_of_design(tmp_path: Path) -> None:
    rgb = noise(2, (31, 45, 3))
    write_png(tmp_path / "rgb.png", rgb)
    grey = read_grey8(tmp_path / "rgb.png")
    assert grey.dtype == np.uint8 and grey.shape == (31, 45)
    assert np.array_equal(grey, luma(rgb))


@pytest.mark.parametrize(("rgb", "expected"), [
    ((255, 0, 0), 76),     # 76.245
    ((0, 255, 0), 150),    # 149.685
    ((0, 0, 255), 29),     # 29.07
    ((10, 20, 30), 18),    # 18.15
    ((200, 200, 200), 200),
    ((1, 0, 0), 0),        # 0.299
    ((0, 1, 0), 1),        # 0.587
])
def test_known_grey_values(rgb: tuple[int, int, int], expected: int) -> None:
    pixel = np.array(rgb, dtype=np.uint8).reshape(1, 1, 3)
    assert grey8(pixel)[0, 0] == expected


def test_exact_halves_round_up() -> None:
    values = np.arange(256, dtype=np.int64)
    r, g, b = (c.ravel() for c in np.meshgrid(values, values, [0, 5, 77], indexing="ij"))
    thousandths = 299 * r + 587 * g + 114 * b
    halves = thousandths % 1000 == 500  # the grey value is exactly n + 0.5
    assert halves.sum() > 100
    rgb = np.stack([r[halves], g[halves], b[halves]], axis=-1).astype(np.uint8)[np.newaxis]
    assert np.array_equal(grey8(rgb)[0], thousandths[halves] // 1000 + 1)


@pytest.mark.parametrize("alpha", [0, 128, 255])
def test_alpha_is_ignored(tmp_path: Path, alpha: int) -> None:
    rgb = smooth_rgb()
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], alpha, np.uint8)])
    write_png(tmp_path / "rgba.png", rgba)
    assert np.array_equal(read_grey8(tmp_path / "rgba.png"), luma(rgb))


def test_grey_alpha_uses_the_grey_channel(tmp_path: Path) -> None:
    grey = noise(3, (20, 30))
    write_png(tmp_path / "ga.png", np.dstack([grey, np.zeros_like(grey)]))
    assert np.array_equal(read_grey8(tmp_path / "ga.png"), grey)


def test_16_bit_copy_of_an_8_bit_png_reads_identically(tmp_path: Path) -> None:
    rgb = noise(4, (29, 41, 3))
    write_png(tmp_path / "8.png", rgb)
    write_png(tmp_path / "16.png", rgb.astype(np.uint16) * 257)
    assert np.array_equal(read_grey8(tmp_path / "16.png"), read_grey8(tmp_path / "8.png"))


def test_16_bit_values_round_to_nearest_8_bit(tmp_path: Path) -> None:
    values = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    write_png(tmp_path / "all16.png", values)
    expected = np.floor(values.astype(np.float64) * 255 / 65535 + 0.5).astype(np.uint8)
    assert np.array_equal(read_grey8(tmp_path / "all16.png"), expected)


@pytest.mark.parametrize("suffix", [".tif", ".png"])
def test_8_and_16_bit_tiff_and_png(tmp_path: Path, suffix: str) -> None:
    rgb = noise(5, (17, 23, 3))
    write_image(tmp_path / f"a{suffix}", rgb)
    write_image(tmp_path / f"b{suffix}", rgb.astype(np.uint16) * 257)
    assert np.array_equal(read_grey8(tmp_path / f"a{suffix}"), luma(rgb))
    assert np.array_equal(read_grey8(tmp_path / f"b{suffix}"), luma(rgb))


@pytest.mark.parametrize("suffix", [".exr", ".tif"])
def test_float_images_are_quantised_to_8_bit(tmp_path: Path, suffix: str) -> None:
    rgb = noise(6, (19, 27, 3))
    write_image(tmp_path / f"f{suffix}", rgb.astype(np.float32) / 255)
    assert np.array_equal(read_grey8(tmp_path / f"f{suffix}"), luma(rgb))


def test_half_float_exr(tmp_path: Path) -> None:
    import OpenImageIO as oiio

    rgb = noise(7, (13, 21, 3))
    path = tmp_path / "half.exr"
    output = oiio.ImageOutput.create(str(path))
    assert output is not None
    assert output.open(str(path), oiio.ImageSpec(21, 13, 3, "half"))
    assert output.write_image(rgb.astype(np.float32) / 255)
    output.close()
    assert np.array_equal(read_grey8(path), luma(rgb))


def test_float_values_outside_0_1_are_clamped(tmp_path: Path) -> None:
    pixels = np.array([[-0.5, 0.0, 1.0, 7.0]], dtype=np.float32)
    write_image(tmp_path / "hdr.exr", pixels)
    assert read_grey8(tmp_path / "hdr.exr").tolist() == [[0, 0, 255, 255]]


def test_jpeg_reads_close_to_its_source(tmp_path: Path) -> None:
    rgb = smooth_rgb(64, 80)
    write_image(tmp_path / "a.jpg", rgb)
    grey = read_grey8(tmp_path / "a.jpg")
    assert grey.shape == (64, 80)
    assert np.abs(grey.astype(int) - luma(rgb)).mean() < 2.0


def _truncated(tmp_path: Path, suffix: str) -> Path:
    source = tmp_path / f"whole{suffix}"
    write_image(source, noise(8, (64, 64, 3)))
    data = source.read_bytes()
    path = tmp_path / f"cut{suffix}"
    path.write_bytes(data[: len(data) // 2])
    return path


@pytest.mark.parametrize("suffix", [".png", ".jpg", ".tif", ".exr"])
def test_truncated_files_are_an_image_error_naming_them(tmp_path: Path, suffix: str) -> None:
    path = _truncated(tmp_path, suffix)
    with pytest.raises(ImageError) as info:
        read_grey8(path)
    assert str(path) in str(info.value)
    assert info.value.exit_code == 3


@pytest.mark.parametrize("keep", [0.3, 0.5, 0.99, -12])
def test_a_truncated_png_is_one_line_and_nothing_on_stderr(tmp_path: Path, keep: float,
                                                            capfd: pytest.CaptureFixture[str]) -> None:
    source = tmp_path / "whole.png"
    write_image(source, noise(8, (64, 64, 3)))
    data = source.read_bytes()
    path = tmp_path / "cut.png"
    path.write_bytes(data[:int(keep * len(data))] if keep > 0 else data[:int(keep)])  # -12: no IEND
    with pytest.raises(ImageError, match="cut.png: cannot read image: truncated PNG") as info:
        read_grey8(path)
    assert "\n" not in str(info.value)
    assert capfd.readouterr().err == ""  # libpng never saw it


def test_a_whole_png_passes_the_chunk_check(tmp_path: Path) -> None:
    write_image(tmp_path / "a.png", noise(3, (9, 7, 3)))
    assert np.array_equal(read_grey8(tmp_path / "a.png"), luma(noise(3, (9, 7, 3))))


def test_png_chunks_cover_the_file_from_ihdr_to_iend(tmp_path: Path) -> None:
    write_image(tmp_path / "a.png", noise(3, (9, 7, 3)))
    data = tmp_path.joinpath("a.png").read_bytes()
    chunks = list(png_chunks(data + b"after IEND"))
    assert chunks[0][0] == b"IHDR" and chunks[-1][0] == b"IEND"
    assert chunks[0][1] == len(PNG_SIGNATURE) and chunks[-1][2] == len(data)
    assert all(a[2] == b[1] for a, b in zip(chunks, chunks[1:], strict=False))


@pytest.mark.parametrize("cut, message", [(-12, "no IEND"), (-13, "cut inside its 'IDAT' chunk"),
                                          (10, "no IEND")])
def test_png_chunks_say_where_a_png_is_cut(tmp_path: Path, cut: int, message: str) -> None:
    write_image(tmp_path / "a.png", noise(3, (9, 7, 3)))
    data = tmp_path.joinpath("a.png").read_bytes()
    with pytest.raises(ImageError, match=f"truncated PNG \\({message}"):
        list(png_chunks(data[:cut]))
    with pytest.raises(ImageError, match="not a PNG"):
        list(png_chunks(b"GIF89a...."))


@pytest.mark.parametrize("content", [b"", b"not an image at all\n"])
def test_empty_and_junk_files_are_image_errors(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.png"
    path.write_bytes(content)
    with pytest.raises(ImageError, match="bad.png: cannot read image"):
        read_grey8(path)


def test_missing_file_is_an_image_error(tmp_path: Path) -> None:
    with pytest.raises(ImageError, match="nothing.png"):
        read_grey8(tmp_path / "nothing.png")


def test_write_png_leaves_no_temporary_file_and_replaces(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "p.png"
    write_png(path, noise(9, (5, 6)))
    write_png(path, noise(10, (5, 6, 3)))
    assert sorted(p.name for p in path.parent.iterdir()) == ["p.png"]
    assert np.array_equal(read_grey8(path), luma(noise(10, (5, 6, 3))))


def test_write_png_refuses_what_it_cannot_write(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        write_png(tmp_path / "a.jpg", noise(1, (4, 4)))
    with pytest.raises(ValueError):
        write_png(tmp_path / "a.png", np.zeros((4, 4), dtype=np.int64))
    with pytest.raises(ValueError):
        write_png(tmp_path / "a.png", np.zeros((0, 4), dtype=np.uint8))
    assert list(tmp_path.iterdir()) == []


def test_image_size_reads_the_header(tmp_path: Path) -> None:
    write_png(tmp_path / "a.png", noise(1, (7, 11, 3)))
    assert image_size(tmp_path / "a.png") == (11, 7)
    (tmp_path / "b.png").write_bytes(b"")
    with pytest.raises(ImageError, match="b.png"):
        image_size(tmp_path / "b.png")


def test_a_canvas_writes_its_pixels_and_text_attributes(tmp_path: Path) -> None:
    canvas = Canvas(6, 4, (1.0, 1.0, 1.0))
    canvas.fill((0.0, 0.0, 0.0), 0, 0, 3, 4)
    canvas.write(tmp_path / "c.png", {"terravolve:inputs": "abc"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png"]
    assert np.array_equal(read_grey8(tmp_path / "c.png"), np.repeat([[0, 0, 0, 255, 255, 255]], 4, 0))
    assert read_text_attribute(tmp_path / "c.png", "terravolve:inputs") == "abc"
    assert read_text_attribute(tmp_path / "c.png", "other") is None
    assert read_text_attribute(tmp_path / "missing.png", "terravolve:inputs") is None
    (tmp_path / "junk.png").write_bytes(b"not an image")
    assert read_text_attribute(tmp_path / "junk.png", "terravolve:inputs") is None


def test_a_canvas_it_cannot_write_is_an_error_naming_the_file(tmp_path: Path) -> None:
    with pytest.raises(TerravolveError, match="c.nosuchformat: cannot write image"):
        Canvas(2, 2).write(tmp_path / "c.nosuchformat")
    assert list(tmp_path.iterdir()) == []


def test_only_imageio_imports_openimageio() -> None:
    package = Path(__file__).resolve().parents[2] / "pipeline" / "terravolve"
    importers = sorted(str(p.relative_to(package)) for p in package.rglob("*.py")
                       if re.search(r"^\s*(import|from)\s+OpenImageIO\b", p.read_text(encoding="utf-8"), re.M))
    assert importers == ["core/images.py"]


def test_a_jpeg_named_png_is_refused_on_one_line(tmp_path: Path) -> None:
    write_image(tmp_path / "a.jpg", smooth_rgb())
    renamed = tmp_path / "g0000-01.png"
    (tmp_path / "a.jpg").rename(renamed)
    for read in (read_grey8, image_size):
        with pytest.raises(ImageError, match=r"named \.png but is not a PNG \(a JPEG\)") as info:
            read(renamed)
        assert str(renamed) in str(info.value) and "\n" not in str(info.value)
    assert not is_whole_png(renamed)
    renamed.rename(renamed.with_suffix(".jpg"))
    assert read_grey8(renamed.with_suffix(".jpg")).shape == (36, 48)  # as a .jpg the same file reads


def test_a_huge_sparse_png_is_refused_from_its_size_before_it_is_read(tmp_path: Path) -> None:
    path = tmp_path / "g0000-01.png"
    write_png(path, smooth_rgb())
    with path.open("r+b") as handle:
        handle.truncate(2 * 1024 ** 3)  # 2 GiB, nearly all of it a hole: nothing is stored
    for read in (read_grey8, image_size):
        with pytest.raises(ImageError, match="above the limit of 512 MiB"):
            read(path)
    assert not is_whole_png(path)
    assert not Canvas(8, 8).picture(path, 0, 0, 8, 8)


def test_a_png_declaring_too_many_pixels_is_refused_from_its_header(tmp_path: Path) -> None:
    path = tmp_path / "big.png"
    write_png(path, smooth_rgb())
    data = bytearray(path.read_bytes())
    data[16:24] = (60000).to_bytes(4, "big") * 2  # IHDR's width and height (its CRC now wrong)
    path.write_bytes(bytes(data))
    with pytest.raises(ImageError, match="60000x60000 pixels is above the limit"):
        image_size(path)
    assert not is_whole_png(path)


def test_a_large_picture_is_read_reduced_band_by_band(tmp_path: Path) -> None:
    pixels = noise(3, (600, 800, 3))
    path = tmp_path / "large.png"
    write_png(path, pixels)
    reduced = read_reduced_rgb(path, (100, 60))
    assert reduced.shape == (75, 100, 3)  # a factor of 8: the largest keeping it at least 100 x 60
    expected = pixels.reshape(75, 8, 100, 8, 3).mean(axis=(1, 3)) / 255.0
    assert np.abs(reduced - expected).max() < 1e-5
