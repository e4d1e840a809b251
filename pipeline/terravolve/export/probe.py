"""Height probes: the terrain's height at given points, measured by POV-Ray itself.

The numbers come from the landscape's own Height function (templates/probe.pov.j2
imports it from the landscape template), evaluated by POV-Ray in its sandbox and
printed by ``#debug`` into the render's log: nothing in Python re-implements POV-Ray's
noise. Untraced, the function is evaluated at each point (a fly-over's path keeps clear
of it); traced, a ray straight down meets the terrain as the landscape renders it (the
isosurface), which is what the height map is checked against.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core import atomic
from terravolve.core.errors import InputError, RenderError
from terravolve.core.paths import KEY_SUFFIX, LOG_SUFFIX, PICTURE_SUFFIX, SCENE_SUFFIX, Layout, output_path
from terravolve.export.picture import export_settings
from terravolve.model.genome import Genome
from terravolve.render.job import RenderJob, render_one
from terravolve.render.scene import WORLD_SCALE, format_number, render_template, scene_values, terrain_bounds
from terravolve.render.settings import Quality

PROBE_TEMPLATE = "probe.pov.j2"
PROBE_LINE = re.compile(r"^probe (?P<index>[0-9]+) (?P<height>none|-?[0-9]+(?:\.[0-9]*)?)\s*$", re.MULTILINE)


def probe_text(genome: Genome, points: npt.ArrayLike, traced: bool = False) -> str:
    """The probe scene of a genome at ``points`` (metres, rows of x east, z north)."""
    xz = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(xz) == 0:
        raise ValueError("a height probe needs at least one point")
    values = scene_values(genome, Quality.DRAFT)
    low, high = terrain_bounds(genome.values["terrain_height"])
    margin = 1000.0  # metres: the box holds every point with room around it
    box_min = (xz[:, 0].min() - margin, low - 1.0, xz[:, 1].min() - margin)
    box_max = (xz[:, 0].max() + margin, high + 1.0, xz[:, 1].max() + margin)
    values.update({
        "traced": traced,
        "probe_count": str(len(xz)),
        "probe_x": ", ".join(format_number(x) for x in xz[:, 0]),
        "probe_z": ", ".join(format_number(z) for z in xz[:, 1]),
        "probe_top": format_number(high + 10.0),
        "probe_box_min": ", ".join(format_number(WORLD_SCALE * v) for v in box_min),
        "probe_box_max": ", ".join(format_number(WORLD_SCALE * v) for v in box_max),
    })
    return render_template(PROBE_TEMPLATE, values)


def parse_probe_log(text: str, count: int) -> npt.NDArray[np.float64] | None:
    """The heights a probe printed (NaN where a ray found no ground); None unless all ``count`` are there."""
    heights = np.full(count, np.nan)
    seen = set()
    for match in PROBE_LINE.finditer(text):
        index = int(match["index"])
        if index < count:
            seen.add(index)
            if match["height"] != "none":
                heights[index] = float(match["height"])
    return heights if len(seen) == count else None


def probe_heights(layout: Layout, genome: Genome, points: npt.ArrayLike, name: str, *, traced: bool = False,
                  sandbox: bool = True, timeout: float | None = None) -> npt.NDArray[np.float64]:
    """The terrain's height (metres) at ``points`` (rows of x, z in metres), by POV-Ray.

    The probe is a render of one pixel (sandboxed, cached like every render) whose log
    holds the heights; its files are ``exports/.work/<id>-probe-<name>.*``.

    Raises:
        RenderError: POV-Ray failed, or its log does not hold every height (exit 4).
    """
    xz = np.asarray(points, dtype=float).reshape(-1, 2)
    job = RenderJob(
        id=genome.id,
        scene=output_path(layout.probe_work_file(genome.id, name, SCENE_SUFFIX)),
        output=output_path(layout.probe_work_file(genome.id, name, PICTURE_SUFFIX)),
        log=output_path(layout.probe_work_file(genome.id, name, LOG_SUFFIX)),
        key_file=output_path(layout.probe_work_file(genome.id, name, KEY_SUFFIX)),
        settings_dir=export_settings(layout), text=probe_text(genome, xz, traced), size=(1, 1),
        quality=Quality.DRAFT, timeout=timeout, sandbox=sandbox)
    for _ in range(2):
        record = render_one(job)
        if not record.ok:
            raise RenderError(f"height probe failed: {record.message}", job.scene)
        heights = parse_probe_log(_read_log(job.log), len(xz))
        if heights is not None:
            return heights
        job.key_file.unlink(missing_ok=True)  # a cached probe whose log is gone: probe again
    raise RenderError(f"POV-Ray's log does not hold the {len(xz)} heights probed", job.log)


def _read_log(log: Path) -> str:
    try:
        return atomic.read_regular(log).decode("utf-8", errors="replace")
    except (OSError, InputError):
        return ""
