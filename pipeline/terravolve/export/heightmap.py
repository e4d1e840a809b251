"""Height maps: a genome's terrain seen from straight above, as a 16-bit grey PNG with a sidecar.

POV-Ray renders it (templates/heightmap.pov.j2): an orthographic camera looking down on a
plane whose grey is the landscape's own Height function (imported from the landscape
template, so map and scene cannot drift), scaled into the terrain's height range, written
as a 16-bit grey PNG at gamma 1 without anti-aliasing (each pixel the height at its
centre). It is a RenderJob like every picture: sandboxed, cached, with progress.

The map covers the ground the picture's camera sees (from under the camera north to where
the terrain ends, as wide as the camera's view is there), grown across or along to the
map's shape so its pixels are square. The sidecar (``…-heightmap.json``, written by a
rename) says where that is, how many metres a pixel is, and which heights grey 0 and
65535 stand for.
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
    render_template,
    scene_values,
    terrain_bounds,
)
from terravolve.render.settings import Quality, RenderSettings

HEIGHTMAP_TEMPLATE = "heightmap.pov.j2"
#: The largest grey level of a 16-bit map.
GREY_LEVELS = 65535
#: Bumped when the sidecar's fields change.
SIDECAR_VERSION = 1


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


def visible_ground() -> tuple[float, float, float]:
    """The ground the picture's camera sees: (half its width, its south edge, its north edge), metres.

    The camera stands at x = z = 0 and looks north with a horizontal view of
    CAMERA_ANGLE; the terrain ends TERRAIN_DEPTH north of it, where the view is widest.
    """
    half = min(TERRAIN_HALF_WIDTH, TERRAIN_DEPTH * math.tan(math.radians(CAMERA_ANGLE / 2)))
    return half, 0.0, TERRAIN_DEPTH


def map_area(size: tuple[int, int]) -> MapArea:
    """The area a ``size`` height map covers: the visible ground, grown to the map's shape (square pixels)."""
    half, south, north = visible_ground()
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
    """One exported height map and its sidecar."""

    id: str
    path: Path
    sidecar: Path
    size: tuple[int, int]


def sidecar(genome: Genome, area: MapArea, picture: Path) -> dict[str, object]:
    """What a height map's pixels mean (the sidecar's contents)."""
    low, high = terrain_bounds(genome.values["terrain_height"])
    return {
        "version": SIDECAR_VERSION,
        "id": genome.id,
        "heightmap": picture.name,
        "size": list(area.size),
        "metres_per_pixel": area.metres_per_pixel,
        "area": {"west": area.west, "east": area.east, "south": area.south, "north": area.north},
        "height_range": {"low": low, "high": high},
        "grey": f"height = low + grey / {GREY_LEVELS} x (high - low), metres, at each pixel's centre",
        "axes": "metres: x east (columns, west to east), z north (rows, north at the top); "
                "the picture's camera stands at x = 0, z = 0",
        "camera": [0.0, CAMERA_ALTITUDE, 0.0],
    }


def plan_heightmaps(layout: Layout, ids: Iterable[str], settings: RenderSettings
                    ) -> tuple[list[RenderJob], dict[str, dict[str, object]]]:
    """One GREY16 job per genome id at ``settings``' size, and each one's sidecar (by id).

    Raises:
        GenomeError: an id names no genome of the run (exit 3).
        SettingsError: an empty size (exit 3).
    """
    check_export_settings(settings)
    size = settings.size
    area = map_area(size)
    settings_dir = export_settings(layout)
    genomes = export_genomes(layout, ids)
    threads = local_threads(settings, len(genomes))  # one map renders on every core
    jobs, sidecars = [], {}
    for genome in genomes:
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
                      on_record: Callable[[RenderRecord], None] | None = None
                      ) -> tuple[RenderSummary, list[HeightMap]]:
    """Render the height maps of ``ids`` into ``exports/``, each with its sidecar.

    A sidecar is written (by a rename) once its map is whole; failures are recorded,
    not raised (``raise_for_failures()`` makes them exit 4).
    """
    jobs, sidecars = plan_heightmaps(layout, ids, settings)
    threads = jobs[0].threads if jobs else 1
    workers = settings.jobs if threads == 1 else max(1, (settings.jobs or cores()) // threads)
    summary = run_jobs(jobs, n_jobs=workers, backend=settings.backend, progress=progress, on_record=on_record, options=settings.options,
                       label="height map")
    failed = set(summary.failed)
    maps = []
    for job in jobs:
        if job.id in failed:
            continue
        path = layout.heightmap_sidecar(job.id, job.size)
        atomic.write_if_changed(path, (json.dumps(sidecars[job.id], indent=2) + "\n").encode("utf-8"))
        maps.append(HeightMap(job.id, job.output, path, job.size))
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

