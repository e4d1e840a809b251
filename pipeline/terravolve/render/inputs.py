"""What a picture's scene is made of, remembered beside its key: an unchanged genome is told up
to date without its scene being generated.

A picture's render key (render.job.render_key) is taken from its scene's text, so telling a
picture up to date meant generating its scene (scene_values, the template, the terrain's
slices): most of what an up-to-date ``render`` cost. The scene text is made of few things: the
genome's genes (their bounds and codes), the quality, the picture's size (in the key beside
the text), the scene templates, the package's code and Jinja2 (each by its files' versions),
Python's and POV-Ray's versions, and the terrain's kept slopes (render/slopes.py) that bound
its search. Once a picture is up to date, the digest of all but the slopes is written with the
picture's key, the slopes' key and the slopes themselves in ``renders/gen-N/.work/<id>.inputs``.
A later render counts the picture up to date without generating its scene when the digest is
the same, the slopes kept under that key are the same, the key file still holds that key, the
scene file beside it still hashes to that key (an edited scene is written again) and the
picture is a whole PNG; anything else (no record, a changed genome, template, package file or
slope) takes the ordinary way: the scene is generated and its key compared.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import terravolve
from terravolve.core import atomic
from terravolve.core.errors import InputError, TerravolveError
from terravolve.core.filestat import file_version
from terravolve.core.paths import Layout, templates_dir
from terravolve.core.png import is_whole_png
from terravolve.model.genome import Genome
from terravolve.render.job import RenderJob, povray_version, render_key
from terravolve.render.scene import scene_values
from terravolve.render.slopes import kept_slopes, measured, slopes_key

#: Bumped when what the digest is made of changes.
INPUTS_FORMAT = 1


@dataclass(frozen=True)
class SceneInputs:
    """What a genome's scene is made of: the digest of everything but the kept slopes, the key
    the slopes are kept by (None: the genome keeps the envelope's bound) and the slopes kept."""

    digest: str
    slopes_key: str | None
    slopes: tuple[float, ...] | None


def _versions(folder: Path, suffixes: tuple[str, ...]) -> list[str]:
    """Each file under ``folder`` ending in one of ``suffixes``, with its version (stat), in order."""
    lines = []
    for root, folders, files in os.walk(folder):
        folders[:] = sorted(name for name in folders if name != "__pycache__")
        for name in sorted(files):
            if name.endswith(suffixes):
                path = os.path.join(root, name)
                lines.append(f"{os.path.relpath(path, folder)} {tuple(file_version(path) or ())}")
    return lines


@cache
def code_identity() -> str:
    """The version of everything a scene's text is made by, besides the genome (once per process):
    Python, Terravolve's version and its modules, Jinja2's, and the scene templates, each file
    by its stat."""
    jinja = importlib.util.find_spec("jinja2")
    origin = jinja.origin if jinja is not None else None
    parts = [sys.version, terravolve.__version__, *_versions(Path(terravolve.__file__).parent, (".py",)),
             f"jinja2 {origin} {tuple(file_version(origin) or ()) if origin else ()}",
             *_versions(templates_dir(), (".pov.j2", ".inc"))]
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


def inputs_digest(genome: Genome, size: tuple[int, int], quality: str) -> str:
    """The digest of what a genome's picture is made of, but for its kept slopes (cheap: no scene)."""
    digest = hashlib.sha256()
    for part in (f"inputs {INPUTS_FORMAT}", code_identity(), povray_version(), f"{size[0]}x{size[1]}", quality,
                 repr(genome.specs), repr(genome.codes)):
        digest.update(part.encode("utf-8"))
        digest.update(b"\0")
    return digest.hexdigest()


def scene_inputs(layout: Layout, genome: Genome, size: tuple[int, int], quality: str) -> SceneInputs:
    """What a genome's scene is made of now, the slopes as write_bounded_scene bounds it by."""
    key = slopes_key(scene_values(genome, quality)) if measured(genome) else None
    return SceneInputs(inputs_digest(genome, size, quality), key, kept_slopes(layout, key) if key else None)


def remember(layout: Layout, job: RenderJob, inputs: SceneInputs) -> bool:
    """Write what ``job``'s scene was made of beside its key, when its key file holds the job's key
    (the picture rendered, copied or found up to date); whether it was written."""
    path = layout.inputs_file(job.id)
    try:
        stored = atomic.read_regular(job.key_file).decode("ascii").strip()
    except (OSError, InputError, UnicodeDecodeError):
        stored = None
    if stored != job.key:
        path.unlink(missing_ok=True)  # what it says no longer holds
        return False
    record = {"format": INPUTS_FORMAT, "inputs": inputs.digest, "key": stored, "slopes_key": inputs.slopes_key,
              "slopes": None if inputs.slopes is None else list(inputs.slopes)}
    try:
        atomic.write_text(path, json.dumps(record) + "\n")
    except TerravolveError:
        return False  # a read-only run: told the ordinary way next time
    return True


def _slopes(value: object) -> tuple[float, ...] | None:
    if value is None:
        return None
    if not isinstance(value, Sequence):
        raise TypeError("slopes are a list")
    return tuple(float(s) for s in value)


def unchanged(layout: Layout, genome: Genome, picture: Path, size: tuple[int, int], quality: str) -> bool:
    """Whether a genome's ``picture`` is up to date by its remembered inputs, its scene not generated.
    False means only: told the ordinary way (render.job.is_up_to_date on its planned job)."""
    try:
        record = json.loads(atomic.read_text(layout.inputs_file(genome.id)))
        if record["format"] != INPUTS_FORMAT or record["inputs"] != inputs_digest(genome, size, quality):
            return False
        key, slopes = record["slopes_key"], _slopes(record["slopes"])
        if (key is None) != (not measured(genome)):
            return False
        if key is not None and kept_slopes(layout, key) != slopes:
            return False
        stored = atomic.read_regular(layout.key_file(genome.id)).decode("ascii").strip()
        if stored != record["key"]:
            return False
        # the scene beside the picture is still the one it was rendered from (an edited one is
        # written again from the genome, the ordinary way)
        scene = atomic.read_regular(layout.scene_file(genome.id)).decode("utf-8")
    except (OSError, InputError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        return False
    return render_key(scene, size, quality) == stored and is_whole_png(picture)
