"""Height maps: a genome's terrain seen from straight above, as a 16-bit grey PNG with a sidecar.

POV-Ray renders it (templates/heightmap.pov.j2): an orthographic camera looking down on a
plane whose grey is the landscape's own Height function (imported from the landscape
template, so map and scene cannot drift), scaled into the terrain's height range, written
as a 16-bit grey PNG at gamma 1 without anti-aliasing (each pixel the height at its
centre). It is a RenderJob like every picture: sandboxed, cached, with progress.

The map covers the ground the picture's camera sees (from under the camera north to where
the terrain ends, as wide as the camera's view is there), grown across or along to the
map's shape so its pixels are square. The sidecar (``…-heightmap.json``, written by a
rename) says where that is, how many metres a pixel is, which heights grey 0 and 65535
stand for, the map's actual lowest and highest ground, the water level, and the import
settings of Unreal, Blender, Gaea and World Machine that give the map its true size.
Beside the PNG a world file (``.pgw``, six lines) places it for GDAL and QGIS in the
scene's own frame (metres, x east, z north, the camera at 0, 0: no geographic CRS, since
the landscape lies nowhere on Earth); on request a float32 GeoTIFF of the heights in
metres (``.tif``, written with tifffile, its transform in ModelPixelScale and
ModelTiepoint tags) and the PNG's greys as raw 16-bit little-endian (``.r16``, what Unreal,
World Machine and Gaea import).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core import atomic
from terravolve.core.errors import DamagedFileError, InputError
from terravolve.core.paths import KEY_SUFFIX, LOG_SUFFIX, SCENE_SUFFIX, Layout, output_path
from terravolve.export.picture import check_export_settings, export_genomes, export_settings, local_threads
from terravolve.model.genome import Genome
from terravolve.render.generation import cores, run_jobs
from terravolve.render.job import GREY16, RenderJob, RenderRecord, RenderSummary
from terravolve.render.scene import (
    CAMERA_ALTITUDE,
    CAMERA_ANGLE,
    TERRAIN_DEPTH,
    TERRAIN_HALF_WIDTH,
    format_number,
    profile_framing,
    render_template,
    scene_values,
    terrain_bounds,
)
from terravolve.render.settings import Quality, RenderSettings

HEIGHTMAP_TEMPLATE = "heightmap.pov.j2"
#: The largest grey level of a 16-bit map.
GREY_LEVELS = 65535
#: Bumped when the sidecar's fields change.
SIDECAR_VERSION = 2
#: Centimetres of height Unreal's landscape spans per unit of its Z scale (100 %: about 512 m).
UNREAL_CM_PER_Z_SCALE = GREY_LEVELS / 128
#: The formats ``extra`` may ask for beside the PNG, its sidecar and world file.
EXTRA_FORMATS = ("geotiff", "r16")


@dataclass(frozen=True)
class MapArea:
    """The part of the ground plan a height map covers, in metres (x east, z north)."""

    west: float
    east: float
    south: float
    north: float
    size: tuple[int, int]

    @property
    def metres_per_pixel(self) -> float:
        return (self.east - self.west) / self.size[0]

    def pixel_centre(self, column: float, row: float) -> tuple[float, float]:
        """The ground point (x, z) at the centre of a pixel (row 0 is the north edge)."""
        m = self.metres_per_pixel
        return self.west + (column + 0.5) * m, self.north - (row + 0.5) * m


def visible_ground(camera_angle: float = CAMERA_ANGLE) -> tuple[float, float, float]:
    """The ground the picture's camera sees: (half its width, its south edge, its north edge), metres.

    The camera stands at x = z = 0 and looks north with a horizontal view of ``camera_angle``
    degrees (the paper's CAMERA_ANGLE, or a profile's own framing: ``genome_view``); the
    terrain ends TERRAIN_DEPTH north of it, where the view is widest.
    """
    half = min(TERRAIN_HALF_WIDTH, TERRAIN_DEPTH * math.tan(math.radians(camera_angle / 2)))
    return half, 0.0, TERRAIN_DEPTH


def genome_view(genome: Genome) -> float:
    """The horizontal field of view (degrees) a genome's pictures are seen with: its profile's framing."""
    return profile_framing(genome.profile).camera_angle


def map_area(size: tuple[int, int], camera_angle: float = CAMERA_ANGLE) -> MapArea:
    """The area a ``size`` height map covers: the visible ground, grown to the map's shape (square pixels)."""
    half, south, north = visible_ground(camera_angle)
    width, depth = 2.0 * half, north - south
    if width / depth < size[0] / size[1]:
        width = depth * size[0] / size[1]
    else:
        depth = width * size[1] / size[0]
    centre_z = (south + north) / 2
    return MapArea(-width / 2, width / 2, centre_z - depth / 2, centre_z + depth / 2, size)


def heightmap_text(genome: Genome, area: MapArea) -> str:
    """The height map scene of a genome over ``area``."""
    low, high = terrain_bounds(genome.values["terrain_height"])
    values = scene_values(genome, Quality.DRAFT)
    f = format_number
    values.update({
        "map_centre_x": f((area.west + area.east) / 2),
        "map_centre_z": f((area.south + area.north) / 2),
        "map_camera_altitude": f(high + 1000.0),
        "map_width": f(area.east - area.west),
        "map_depth": f(area.north - area.south),
        "map_low": f(low),
        "map_span": f(high - low),
    })
    return render_template(HEIGHTMAP_TEMPLATE, values)


@dataclass(frozen=True)
class HeightMap:
    """One exported height map, its sidecar, its world file and the extra formats asked for."""

    id: str
    path: Path
    sidecar: Path
    size: tuple[int, int]
    world_file: Path | None = None
    extras: tuple[Path, ...] = ()


def sidecar(genome: Genome, area: MapArea, picture: Path) -> dict[str, object]:
    """What a height map's pixels mean (the sidecar's contents, before its actual heights are known)."""
    low, high = terrain_bounds(genome.values["terrain_height"])
    span = high - low
    width, depth, metres = area.east - area.west, area.north - area.south, area.metres_per_pixel
    return {
        "version": SIDECAR_VERSION,
        "id": genome.id,
        "heightmap": picture.name,
        "size": list(area.size),
        "metres_per_pixel": metres,
        "area": {"west": area.west, "east": area.east, "south": area.south, "north": area.north},
        "height_range": {"low": low, "high": high},
        "grey": f"height = low + grey / {GREY_LEVELS} x (high - low), metres, at each pixel's centre",
        "water_level": float(genome.values["water_level"]),
        "axes": "metres: x east (columns, west to east), z north (rows, north at the top); "
                "the picture's camera stands at x = 0, z = 0",
        "crs": "none: the scene's own frame in metres (x east, z north), not a place on Earth; "
               "the .pgw world file (and the GeoTIFF) give GDAL and QGIS this frame",
        "camera": [0.0, CAMERA_ALTITUDE, 0.0],
        "import": {
            "unreal": {"xy_scale_cm": metres * 100, "z_scale_percent": span * 100 / UNREAL_CM_PER_Z_SCALE,
                       "location_z_cm": (low + span * 32768 / GREY_LEVELS) * 100,
                       "note": "Landscape > Import from file (the .png or .r16); Scale X and Y = xy_scale_cm, "
                               "Z = z_scale_percent, Location Z = location_z_cm"},
            "blender": {"plane_size_m": [width, depth], "displace_strength_m": span, "midlevel": 0.0,
                        "location_z_m": low,
                        "note": "a plane of plane_size_m, subdivided; Displace modifier with the .png as an "
                                "image texture (Non-Color, UV), Strength = displace_strength_m, Midlevel 0; "
                                "move the plane to location_z_m"},
            "gaea": {"terrain_size_m": [width, depth], "terrain_height_m": span, "base_m": low,
                     "note": "File node with the .png or .r16; Terrain Definition: Scale = terrain_size_m's "
                             "first value, Height = terrain_height_m"},
            "world_machine": {"extent_m": [width, depth], "elevation_range_m": [low, high],
                              "note": "File Input of the .r16 or .png; Extents = extent_m, elevation range "
                                      "elevation_range_m"},
        },
    }


def world_file(area: MapArea) -> str:
    """The six lines of an ESRI world file: pixel size, rotations, the top-left pixel's centre."""
    metres = area.metres_per_pixel
    x, z = area.pixel_centre(0, 0)
    return "".join(f"{value!r}\n" for value in (metres, 0.0, 0.0, -metres, x, z))


def geotiff_bytes(heights: npt.NDArray[np.float64], area: MapArea) -> bytes:
    """A float32 GeoTIFF of ``heights`` (rows north to south), placed by ModelPixelScale and ModelTiepoint.

    Its GeoKeys say: a projected, user-defined frame in metres (no EPSG code), pixels as areas.
    """
    import io

    import tifffile

    metres = area.metres_per_pixel
    geokeys = (1, 1, 0, 4,      # GeoKeyDirectory 1.1.0, four keys
               1024, 0, 1, 1,    # GTModelType: projected
               1025, 0, 1, 1,    # GTRasterType: pixel is area
               3072, 0, 1, 32767,  # ProjectedCSType: user-defined
               3076, 0, 1, 9001)   # ProjLinearUnits: metre
    tags = [(33550, "d", 3, (metres, metres, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, area.west, area.north, 0.0), True),
            (34735, "H", len(geokeys), geokeys, True)]
    out = io.BytesIO()
    tifffile.imwrite(out, heights.astype(np.float32), photometric="minisblack", extratags=tags,
                     software="terravolve")
    return out.getvalue()


def plan_heightmaps(layout: Layout, ids: Iterable[str], settings: RenderSettings
                    ) -> tuple[list[RenderJob], dict[str, dict[str, object]]]:
    """One GREY16 job per genome id at ``settings``' size, and each one's sidecar (by id).

    Raises:
        GenomeError: an id names no genome of the run (exit 3).
        SettingsError: an empty size (exit 3).
    """
    check_export_settings(settings)
    size = settings.size
    settings_dir = export_settings(layout)
    genomes = export_genomes(layout, ids)
    threads = local_threads(settings, len(genomes))  # one map renders on every core
    jobs, sidecars = [], {}
    for genome in genomes:
        area = map_area(size, genome_view(genome))
        output = output_path(layout.heightmap_file(genome.id, size))
        jobs.append(RenderJob(
            id=genome.id, scene=output_path(layout.heightmap_work_file(genome.id, size, SCENE_SUFFIX)),
            output=output, log=output_path(layout.heightmap_work_file(genome.id, size, LOG_SUFFIX)),
            key_file=output_path(layout.heightmap_work_file(genome.id, size, KEY_SUFFIX)),
            settings_dir=settings_dir, text=heightmap_text(genome, area), size=size, quality=Quality.DRAFT,
            timeout=settings.timeout, threads=threads, retries=settings.retries, sandbox=settings.sandbox,
            output_kind=GREY16))
        sidecars[genome.id] = sidecar(genome, area, output)
    return jobs, sidecars


def export_heightmaps(layout: Layout, ids: Iterable[str], settings: RenderSettings, *, progress: bool = True,
                      on_record: Callable[[RenderRecord], None] | None = None, extra: Iterable[str] = ()
                      ) -> tuple[RenderSummary, list[HeightMap]]:
    """Render the height maps of ``ids`` into ``exports/``, each with its sidecar and world file,
    and the ``extra`` formats asked for (``geotiff``, ``r16``).

    Every file is written (by a rename) once its map is whole; failures are recorded, not
    raised (``raise_for_failures()`` makes them exit 4).
    """
    from terravolve.core.images import read_grey16

    formats = tuple(extra)
    unknown = sorted(set(formats) - set(EXTRA_FORMATS))
    if unknown:
        raise InputError(f"unknown height map format(s) {', '.join(unknown)} (known: {', '.join(EXTRA_FORMATS)})")
    jobs, sidecars = plan_heightmaps(layout, ids, settings)
    threads = jobs[0].threads if jobs else 1
    workers = settings.jobs if threads == 1 else max(1, (settings.jobs or cores()) // threads)
    summary = run_jobs(jobs, n_jobs=workers, backend=settings.backend, progress=progress, on_record=on_record, options=settings.options,
                       label="height map", unit="map")
    failed = set(summary.failed)
    maps = []
    for job in jobs:
        if job.id in failed:
            continue
        info = sidecars[job.id]
        grey = read_grey16(job.output)
        bounds = info["height_range"]
        assert isinstance(bounds, dict)
        low, high = float(bounds["low"]), float(bounds["high"])
        heights = low + grey.astype(np.float64) / GREY_LEVELS * (high - low)
        info["heights"] = {"min": float(heights.min()), "max": float(heights.max()),
                           "note": "the map's actual lowest and highest ground, metres"}
        bounds_of = info["area"]
        assert isinstance(bounds_of, dict)
        west, east, south, north = (float(bounds_of[edge]) for edge in ("west", "east", "south", "north"))
        area = MapArea(west, east, south, north, job.size)
        world = layout.heightmap_world_file(job.id, job.size)
        atomic.write_if_changed(world, world_file(area).encode("ascii"))
        made = []
        if "geotiff" in formats:
            tif = layout.heightmap_geotiff(job.id, job.size)
            atomic.write_if_changed(tif, geotiff_bytes(heights, area))
            made.append(tif)
        if "r16" in formats:
            raw = layout.heightmap_raw(job.id, job.size)
            atomic.write_if_changed(raw, grey.astype("<u2").tobytes())
            made.append(raw)
        path = layout.heightmap_sidecar(job.id, job.size)
        atomic.write_if_changed(path, (json.dumps(info, indent=2) + "\n").encode("utf-8"))
        maps.append(HeightMap(job.id, job.output, path, job.size, world, tuple(made)))
    return summary, maps


def read_heightmap(path: Path, sidecar_path: Path) -> tuple[npt.NDArray[np.float64], dict[str, object]]:
    """A height map's heights in metres (rows north to south) and its sidecar.

    Raises:
        DamagedFileError: the sidecar is no JSON of a height map (exit 3).
        ImageError: the map is no whole 16-bit PNG.
    """
    from terravolve.core.images import read_grey16

    try:
        info = json.loads(atomic.read_regular(sidecar_path).decode("utf-8"))
        low, high = float(info["height_range"]["low"]), float(info["height_range"]["high"])
    except (OSError, InputError, UnicodeDecodeError, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise DamagedFileError(f"not a height map's sidecar ({exc})", sidecar_path) from None
    grey = read_grey16(path)
    return low + grey.astype(np.float64) / GREY_LEVELS * (high - low), info

