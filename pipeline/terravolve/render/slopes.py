"""A genome's own slopes: how steep its terrain is in each slice, measured by POV-Ray.

The terrain's isosurfaces search every camera ray with a max_gradient per slice (the more,
the more function evaluations a ray costs). The envelope (scene.slope_bound x the slice's
margin) holds for every genome of a relief, so it is loose for most of them. This module
measures each genome's own terrain instead: a slope map (templates/slopes.pov.j2, the
landscape's own Height function, whatever its form) gives the steepest radial slope
(towards or away from the camera, the only direction a camera ray crosses a point of the
ground in) on a grid over the part of the ground plan any picture's camera sees, and each
slice's max_gradient is then held under ray_steepness + a margin x the slice's slope
(scene.terrain_slices) where that is lower than the envelope.

The measured slopes are the same for every size and quality; the margin is not: a
picture's rays meet only some of the ground's slopes, the steeper ones the finer they are
(more pixels, deeper anti-aliasing), so it grows with the rays across the view
(scene.slope_margin, worked out by POV-Ray from the picture's width) up to one that holds
the ground's steepest slope wherever it is. The ray's own climb or fall is the picture's
(the template's CameraSteepness, at most the slice's ray_steepness).

A slope map is a render job like every picture (sandboxed, 16-bit grey), its files in
``renders/gen-N/.work/slopes/``; the measured slopes are kept by a key of everything the
map is made of (the scene's values, the templates, POV-Ray's version) in
``renders/.slopes/<key>.json``, so a genome's picture, a twin, an elite and an export all
read them, and an up-to-date picture reads them and never measures again. Only a genome
whose picture does not exist yet is measured (a picture rendered before keeps the bound it
was rendered with: nothing a person ranked is rendered again). Genomes with extra genes
(explorer) are not measured: their camera moves and their octaves are finer than the map
resolves, so they keep the envelope.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import InputError, TerravolveError
from terravolve.core.paths import (
    KEY_SUFFIX,
    LOG_SUFFIX,
    PICTURE_SUFFIX,
    SCENE_SUFFIX,
    Layout,
    output_path,
    templates_dir,
)
from terravolve.model.genome import Genome
from terravolve.render.job import GREY16, RenderJob, povray_version, write_settings
from terravolve.render.scene import (
    CAMERA_ANGLE,
    SLICE_EDGES,
    SLICE_OVERLAP,
    TEMPLATE_NAME,
    TERRAIN_DEPTH,
    VIEW_REACH,
    VIEW_SPREAD,
    format_number,
    genome_list,
    render_template,
    scene_values,
    with_slopes,
    write_scene,
)
from terravolve.render.settings import Quality

SLOPES_TEMPLATE = "slopes.pov.j2"
#: Bumped when what a slope map measures, or how, changes.
SLOPES_FORMAT = 2
#: The map's pixels (each one sample): about 530 m apart over the ground the paper's 62 degree
#: view sees (|x| <= VIEW_SPREAD x z + VIEW_REACH); a narrower lens's map is as much narrower
#: (map_spread, map_size), its samples as far apart.
MAP_SIZE = (400, 266)
MAP_HALF_WIDTH = VIEW_SPREAD * TERRAIN_DEPTH + VIEW_REACH
#: Metres: the forward difference of each sample's slope.
SLOPE_STEP = 1.0
#: The slope grey 1 stands for; a map that reaches it measured nothing (the envelope holds).
SLOPE_FULL = 16.0
GREY_LEVELS = 65535


@dataclass(frozen=True)
class SlopeMap:
    """A genome's slope map to render: its job, and the key its measured slopes are kept by."""

    job: RenderJob
    key: str


def measured(genome: Genome) -> bool:
    """Whether the genome's bound comes from its own slopes (not for extra genes: see the module)."""
    return not genome.extra_genes


@cache
def _sources() -> bytes:
    """The templates a slope map is made of (read once per process)."""
    folder = templates_dir()
    return b"\0".join((folder / name).read_bytes() for name in (TEMPLATE_NAME, SLOPES_TEMPLATE))


def slopes_key(values: Mapping[str, object]) -> str:
    """The key of a terrain's slopes: its scene's values (``scene_values`` without slopes), the
    templates and POV-Ray's version. The same terrain in another genome has the same key."""
    digest = hashlib.sha256()
    for part in (f"slopes {SLOPES_FORMAT}".encode(), povray_version().encode(), _sources(),
                 json.dumps(values, sort_keys=True).encode()):
        digest.update(part)
        digest.update(b"\0")
    return digest.hexdigest()


def map_spread(values: Mapping[str, object]) -> float:
    """How wide the ground the map measures is (|x| <= spread x z + VIEW_REACH): VIEW_SPREAD for
    the paper's 62 degree view, as much narrower as the tangent of a narrower lens's half angle
    (the landscape's 45 degrees: 0.517; its pictures see |x| <= 0.44 z at most)."""
    half = math.radians(float(str(values["camera_angle"]))) / 2
    return min(VIEW_SPREAD, VIEW_SPREAD * math.tan(half) / math.tan(math.radians(CAMERA_ANGLE) / 2))


def map_size(values: Mapping[str, object]) -> tuple[int, int]:
    """The slope map's pixels for a genome's scene values: MAP_SIZE, fewer columns for a narrower view."""
    half_width = map_spread(values) * TERRAIN_DEPTH + VIEW_REACH
    return max(2, math.ceil(MAP_SIZE[0] * half_width / MAP_HALF_WIDTH)), MAP_SIZE[1]


def slopes_text(values: Mapping[str, object]) -> str:
    """The slope map's scene from a genome's scene values."""
    spread = map_spread(values)
    columns = map_size(values)[0]
    return render_template(SLOPES_TEMPLATE, {
        **values,
        "slope_step": format_number(SLOPE_STEP),
        "slope_full": format_number(SLOPE_FULL),
        "view_spread": format_number(spread),
        "view_reach": format_number(VIEW_REACH),
        "map_centre_x": "0",
        "map_centre_z": format_number(TERRAIN_DEPTH / 2),
        # the columns as far apart as MAP_SIZE's over the widest map
        "map_width": format_number(2 * MAP_HALF_WIDTH * columns / MAP_SIZE[0]),
        "map_depth": format_number(TERRAIN_DEPTH),
    })


def cached_slopes(layout: Layout, values: Mapping[str, object]) -> tuple[float, ...] | None:
    """The slopes measured for a terrain of these scene values, or None (never measured, or not whole)."""
    return kept_slopes(layout, slopes_key(values))


def kept_slopes(layout: Layout, key: str) -> tuple[float, ...] | None:
    """The slopes kept by a terrain's key (slopes_key), or None (never measured, or not whole)."""
    try:
        saved = json.loads(atomic.read_text(layout.slopes_file(key)))
        slopes = tuple(float(s) for s in saved["slopes"])
    except (OSError, InputError, ValueError, KeyError, TypeError):
        return None
    return slopes if len(slopes) == len(SLICE_EDGES) - 1 else None


def slope_map(layout: Layout, genome: Genome, values: Mapping[str, object], *, sandbox: bool = True,
              timeout: float | None = None) -> SlopeMap:
    """The slope map of a genome (its files in ``renders/gen-N/.work/slopes/``, POV-Ray's settings beside them)."""
    folder = layout.slopes_work_file(genome.id, "").parent.resolve()
    settings_dir = folder / "povray"
    write_settings(settings_dir, folder, folder)
    job = RenderJob(
        id=genome.id,
        scene=output_path(layout.slopes_work_file(genome.id, SCENE_SUFFIX)),
        output=output_path(layout.slopes_work_file(genome.id, PICTURE_SUFFIX)),
        log=output_path(layout.slopes_work_file(genome.id, LOG_SUFFIX)),
        key_file=output_path(layout.slopes_work_file(genome.id, KEY_SUFFIX)),
        settings_dir=settings_dir, text=slopes_text(values), size=map_size(values), quality=Quality.DRAFT,
        timeout=timeout, retries=0, sandbox=sandbox, output_kind=GREY16)
    return SlopeMap(job, slopes_key(values))


def slice_rows(height: int = MAP_SIZE[1]) -> list[tuple[int, int]]:
    """Each terrain slice's rows of a map ``height`` pixels high (row 0 north), first and last,
    one row past the slice's box (its overlap included) at either end."""
    step = TERRAIN_DEPTH / height
    rows = []
    for edge, next_edge in zip(SLICE_EDGES, SLICE_EDGES[1:], strict=False):
        near, far = max(0.0, edge - SLICE_OVERLAP), min(TERRAIN_DEPTH, next_edge + SLICE_OVERLAP)
        # row r's sample stands at z = TERRAIN_DEPTH - (r + 0.5) x step
        first = max(0, int((TERRAIN_DEPTH - far) / step - 0.5) - 1)
        last = min(height - 1, int((TERRAIN_DEPTH - near) / step - 0.5) + 1)
        rows.append((first, last))
    return rows


def measure_map(path: Path) -> tuple[float, ...] | None:
    """The steepest slope of each slice in a slope map, or None when some slope reached SLOPE_FULL."""
    from terravolve.core.images import read_grey16

    pixels = read_grey16(path)
    slopes = []
    for first, last in slice_rows(pixels.shape[0]):
        top = int(pixels[first:last + 1].max())
        if top >= GREY_LEVELS:
            return None
        slopes.append(top * SLOPE_FULL / GREY_LEVELS)
    return tuple(slopes)


def keep_slopes(layout: Layout, slope_map: SlopeMap) -> tuple[float, ...] | None:
    """Measure a rendered slope map and keep its slopes by its key; they, or None (nothing measured).
    The map's picture is removed once read: the kept slopes are what stays of it."""
    try:
        slopes = measure_map(slope_map.job.output)
    except TerravolveError:
        return None
    finally:
        slope_map.job.output.unlink(missing_ok=True)
    if slopes is None:
        return None
    atomic.write_text(layout.slopes_file(slope_map.key),
                      json.dumps({"format": SLOPES_FORMAT, "slopes": list(slopes)}) + "\n")
    return slopes


def bound_slopes(layout: Layout, genome: Genome, values: Mapping[str, object]) -> Sequence[float] | None:
    """The slopes a genome's scene is bounded by: its kept ones, or None (the envelope alone)."""
    return cached_slopes(layout, values) if measured(genome) else None


def write_bounded_scene(layout: Layout, genome: Genome, quality: str) -> tuple[Path, str]:
    """Write a genome's scene as its render writes it: bounded by its kept slopes, where it has
    them (write_scene); its path and text."""
    values = scene_values(genome, quality)
    return write_scene(layout, genome, quality, with_slopes(genome, values, bound_slopes(layout, genome, values), quality))


def write_bounded_scenes(layout: Layout, generation: int | Iterable[Genome], quality: str) -> list[Path]:
    """Write the scenes of a generation (a number) or of given genomes as their renders write them."""
    return [write_bounded_scene(layout, genome, quality)[0] for genome in genome_list(layout, generation)]
