"""Only redraw what changed: report images carry a digest of their inputs."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from terravolve.core.filestat import file_version
from terravolve.core.images import is_whole_png, read_text_attribute
from terravolve.core.paths import Layout
from terravolve.report.gather import Generation

#: Bumped whenever the drawing changes, so existing plots and sheets are redrawn.
DRAWING_VERSION = "2"
#: PNG text chunk holding the digest of an image's inputs.
INPUTS_KEY = "terravolve:inputs"



def digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_stamp(path: Path | None) -> list[Any] | None:
    if path is None or (version := file_version(path)) is None:
        return None
    return [path.name, version.size, version.mtime_ns]


def stored_key(path: Path) -> str | None:
    """The inputs digest an image written here carries, or None (no file, no key).

    A damaged old output has no key either, so it is simply redrawn: the key sits in
    a text chunk near the start, so a PNG cut short (a full disk) still carries it,
    and only a PNG that runs to its IEND chunk counts.
    """
    if path.suffix.lower() == ".png" and not is_whole_png(path):
        return None
    return read_text_attribute(path, INPUTS_KEY)


def newest_input(layout: Layout, generations: Sequence[Generation]) -> int:
    inputs: list[Path] = []
    for g in generations:
        inputs += [*g.pictures.values(), layout.scores_file(g.number),
                   layout.bred_ranking_file(g.number), layout.person_ranking_file(g.number),
                   layout.render_manifest(g.number), layout.generation_dir(g.number),
                   layout.render_dir(g.number)]
    inputs += [layout.keep_file, layout.exports_dir]  # the favourites and exports the gallery lists
    versions = [version for path in inputs if (version := file_version(path)) is not None]
    return max([0, *(version.mtime_ns for version in versions)])
