"""The record of how the autopilot ranked and bred a generation: ``renders/gen-N/autopilot.toml``.

``evolve`` writes it for every generation it breeds from: the measure that
ranked it, the autopilot's first and last generation, and the size, quality
and backend it rendered with. A run whose settings file names no quality
takes the latest one recorded here (run.settings.rendered_settings).
"""

from __future__ import annotations

import tomllib

import tomli_w

from terravolve.core import atomic
from terravolve.core.paths import Layout
from terravolve.render.settings import QUALITY_NAMES

HEADER = b"# Settings this generation was ranked and bred with.\n"


def write_generation_record(layout: Layout, generation: int, *, decided_by: str, start: int, target: int,
                            size: str, quality: str, backend: str) -> None:
    """Write (atomically, only when it changes) how the autopilot ranked and bred ``generation``."""
    record = {"decided_by": decided_by, "autopilot_start": start, "autopilot_target": target,
              "size": size, "quality": quality, "backend": backend}
    atomic.write_if_changed(layout.autopilot_record(generation), HEADER + tomli_w.dumps(record).encode())


def recorded_quality(layout: Layout, generation: int) -> str | None:
    """The quality the autopilot rendered ``generation`` in; None when no record (or no readable
    one, or none naming a known quality) says.

    Raises:
        InputError: the record is not a regular file (a FIFO, a folder): refused, not waited on.
    """
    try:
        found = tomllib.loads(atomic.read_text(layout.autopilot_record(generation)))
    except (OSError, ValueError, RecursionError):  # ValueError: not UTF-8, not TOML, a huge number
        return None
    return str(found["quality"]) if found.get("quality") in QUALITY_NAMES else None
