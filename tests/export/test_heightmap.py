"""Tests of height maps (terravolve.export.heightmap) and height probes (terravolve.export.probe):
the map's geometry, and a real 64x48 map that agrees with the terrain POV-Ray traces."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from terravolve.core.images import read_grey16
from terravolve.core.paths import Layout
from terravolve.export.heightmap import GREY_LEVELS, map_area, plan_heightmaps, read_heightmap, visible_ground
from terravolve.export.probe import parse_probe_log, probe_heights
from terravolve.model.genome_xml import read_genome
from terravolve.render.scene import ACCURACY, CAMERA_ANGLE, TERRAIN_DEPTH, profile_framing, terrain_bounds
from terravolve.render.settings import RenderSettings
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


@pytest.mark.parametrize("size", [(1920, 1080), (64, 48), (100, 400), (1, 1)])
def test_a_map_covers_the_visible_ground_with_square_pixels(size: tuple[int, int]) -> None:
    area = map_area(size)
    half, south, north = visible_ground()
    assert math.isclose(half, TERRAIN_DEPTH * math.tan(math.radians(CAMERA_ANGLE / 2)))
    assert area.west <= -half and area.east >= half and area.south <= south and area.north >= north
    assert math.isclose((area.east - area.west) / size[0], (area.north - area.south) / size[1])
    # one side is the visible ground's own: the map is no larger than it must be
    assert math.isclose(area.east - area.west, 2 * half) or math.isclose(area.north - area.south, north - south)
    assert area.pixel_centre(0, 0) == (area.west + area.metres_per_pixel / 2, area.north - area.metres_per_pixel / 2)


def test_a_map_covers_what_its_profile_s_camera_sees(tmp_path: Path) -> None:
    """The landscape's longer lens (its framing) sees a narrower wedge of ground than the
    paper's 62 degrees: its map covers that wedge, not the paper's."""
    areas: dict[str, Any] = {}
    for profile in ("landscape", "experiment1"):
        layout, _, _ = init_run(tmp_path / profile, profile, 2, 5)
        _, sidecars = plan_heightmaps(layout, ["g0000-01"], RenderSettings((400, 400), "draft"))
        areas[profile] = sidecars["g0000-01"]["area"]
    narrow = profile_framing("landscape").camera_angle
    assert narrow < CAMERA_ANGLE
    for profile, angle in (("landscape", narrow), ("experiment1", CAMERA_ANGLE)):
        area = map_area((400, 400), angle)
        assert areas[profile] == {"west": area.west, "east": area.east, "south": area.south, "north": area.north}
    assert areas["landscape"]["east"] < areas["experiment1"]["east"]


def test_a_probe_log_needs_every_height() -> None:
    text = "noise\nprobe 0 12.5\nprobe 2 none\nprobe 1 -3\n"
    heights = parse_probe_log(text, 3)
    assert heights is not None and heights[0] == 12.5 and heights[1] == -3 and np.isnan(heights[2])
    assert parse_probe_log(text, 4) is None


@pytest.mark.povray
def test_the_heightmap_is_16_bit_grey_named_by_id_and_size_with_its_sidecar(
        mapped: tuple[Layout, dict[str, Any]]) -> None:
    layout, answer = mapped
    path = layout.exports_dir / "g0000-02-64x48-heightmap.png"
    sidecar = layout.exports_dir / "g0000-02-64x48-heightmap.json"
    assert answer["heightmaps"] == {"g0000-02": str(path)} and answer["sidecars"] == {"g0000-02": str(sidecar)}
    assert "files" not in answer  # no picture was rendered
    grey = read_grey16(path)
    assert grey.shape == (48, 64) and grey.dtype == np.uint16
    info = json.loads(sidecar.read_text(encoding="utf-8"))
    area = map_area((64, 48))
    assert info["metres_per_pixel"] == area.metres_per_pixel
    assert info["area"] == {"west": area.west, "east": area.east, "south": area.south, "north": area.north}
    low, high = terrain_bounds(read_genome(layout.genome_file("g0000-02")).values["terrain_height"])
    assert info["height_range"] == {"low": low, "high": high}
    # the terrain is not flat, and never leaves the range the greys span
    assert 0 < grey.min() < grey.max() < GREY_LEVELS
    again = invoke("export", "g0000-02", "--heightmap", "--root", layout.root, "--size", "64x48", "--json")
    assert [p["status"] for p in json.loads(again.output)["pictures"]] == ["cached"]


@pytest.mark.povray
def test_the_heightmap_agrees_with_the_terrain_pov_ray_traces(mapped: tuple[Layout, dict[str, Any]]) -> None:
    """Grey values at pixel centres, turned into metres with the sidecar, against trace() straight
    down onto the terrain's isosurface at the same points.

    The tolerance: the isosurface is found to within its accuracy (ACCURACY metres along the
    ray, and the ray is vertical), plus half a grey level of rounding and the 4 decimals the
    probe prints. A map flipped, shifted by a pixel or scaled wrong is off by tens to hundreds
    of metres (neighbouring pixels here differ by that much; checked below).
    """
    layout, _ = mapped
    genome = read_genome(layout.genome_file("g0000-02"))
    heights, info = read_heightmap(layout.exports_dir / "g0000-02-64x48-heightmap.png",
                                   layout.exports_dir / "g0000-02-64x48-heightmap.json")
    area = map_area((64, 48))
    rng = np.random.default_rng(16)
    pixels = np.stack([rng.integers(0, 64, 24), rng.integers(0, 48, 24)], axis=1)
    points = np.array([area.pixel_centre(c, r) for c, r in pixels])
    traced = probe_heights(layout, genome, points, "trace", traced=True)
    mapped_heights = heights[pixels[:, 1], pixels[:, 0]]
    height_range = info["height_range"]
    assert isinstance(height_range, dict)
    low, high = height_range["low"], height_range["high"]
    tolerance = ACCURACY + 0.5 * (high - low) / GREY_LEVELS + 1e-3
    assert not np.isnan(traced).any()
    assert np.abs(mapped_heights - traced).max() <= tolerance
    # a map one pixel off would not pass: neighbours differ by far more than the tolerance
    shifted = heights[pixels[:, 1], np.clip(pixels[:, 0] + 1, 0, 63)]
    assert np.abs(shifted - traced).max() > 10 * tolerance


@pytest.mark.povray
def test_the_evaluated_height_agrees_with_the_traced_one(mapped: tuple[Layout, dict[str, Any]]) -> None:
    layout, _ = mapped
    genome = read_genome(layout.genome_file("g0000-02"))
    points = [(0.0, 0.0), (-20000.0, 35000.0), (40000.0, 90000.0)]
    evaluated = probe_heights(layout, genome, points, "direct")
    traced = probe_heights(layout, genome, points, "trace3", traced=True)
    assert np.abs(evaluated - traced).max() <= ACCURACY + 1e-3
    assert len(set(np.round(evaluated))) == 3


@pytest.mark.povray
def test_gdal_places_the_png_by_its_world_file_and_reads_the_geotiff_s_heights(
        mapped: tuple[Layout, dict[str, Any]]) -> None:
    """GDAL (through rasterio) finds the map's transform in the .pgw and the GeoTIFF: the scene's metres."""
    import rasterio
    from rasterio.transform import Affine

    layout, answer = mapped
    stem = layout.exports_dir / "g0000-02-64x48-heightmap"
    assert answer["world_files"] == {"g0000-02": f"{stem}.pgw"}
    assert answer["geotiffs"] == {"g0000-02": f"{stem}.tif"} and answer["raw16"] == {"g0000-02": f"{stem}.r16"}
    area = map_area((64, 48))
    metres = area.metres_per_pixel
    expected = Affine(metres, 0.0, area.west, 0.0, -metres, area.north)
    heights, sidecar = read_heightmap(stem.with_suffix(".png"), stem.with_suffix(".json"))
    info: dict[str, Any] = dict(sidecar)
    with rasterio.open(stem.with_suffix(".png")) as png:
        assert png.transform.almost_equals(expected, precision=1e-9), png.transform
        assert (png.width, png.height, png.dtypes[0]) == (64, 48, "uint16")
    with rasterio.open(stem.with_suffix(".tif")) as tif:
        assert tif.transform.almost_equals(expected, precision=1e-9), tif.transform
        assert tif.dtypes[0] == "float32" and tif.crs is not None
        wkt = tif.crs.to_wkt()  # a local frame in metres, east and north: nowhere on Earth
        assert wkt.startswith("LOCAL_CS") and 'UNIT["metre"' in wkt and "EAST" in wkt and "NORTH" in wkt, wkt
        band = tif.read(1)
    # a ground point's height, looked up in GDAL's frame, is the PNG's (to float32's precision)
    x, z = area.pixel_centre(10, 7)
    row, column = tif.index(x, z)
    assert (row, column) == (7, 10)
    assert np.allclose(band, heights, rtol=0, atol=0.01)
    assert np.array_equal(np.frombuffer(stem.with_suffix(".r16").read_bytes(), "<u2").reshape(48, 64),
                          read_grey16(stem.with_suffix(".png")))
    assert info["version"] == 2 and info["heights"]["min"] == pytest.approx(float(heights.min()))
    assert info["heights"]["max"] == pytest.approx(float(heights.max()))
    assert info["heights"]["min"] > info["height_range"]["low"] and info["heights"]["max"] < info["height_range"]["high"]
    genome = read_genome(layout.genome_file("g0000-02"))
    assert info["water_level"] == pytest.approx(genome.values["water_level"])
    span = info["height_range"]["high"] - info["height_range"]["low"]
    unreal = info["import"]["unreal"]
    assert unreal["xy_scale_cm"] == pytest.approx(metres * 100)
    # Unreal: a Z scale of 100 spans 512 m over the 16-bit range
    assert unreal["z_scale_percent"] / 100 * 512 == pytest.approx(span, rel=1e-4)
    assert info["import"]["blender"]["displace_strength_m"] == pytest.approx(span)
    assert info["import"]["gaea"]["terrain_height_m"] == pytest.approx(span)


def test_geotiff_without_heightmap_is_a_usage_error(small: Layout) -> None:
    result = invoke("export", "g0000-00", "--geotiff", "--root", small.root)
    assert result.exit_code == 2 and "--geotiff needs --heightmap" in result.output
