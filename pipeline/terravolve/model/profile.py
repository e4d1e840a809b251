"""Profiles: the [min, max] range or static value of every gene, from TOML files.

A profile file names every gene once, either per channel (``sand_r``) or, for
the three colours, as a whole (``sand = { static = [194, 178, 128] }``)::

    name = "experiment1"
    [genes]
    sun_elevation = { min = 0, max = 90 }
    sand = { min = 0, max = 255 }

A colour may instead name its space and give each of its three channels a range
``[min, max]`` or a fixed value; in ``hsl`` its genes are hue (degrees, taken modulo 360, so
``[-20, 40]`` wraps through red), saturation and lightness (0..1), each still one 8-bit
gene of eq. 7-9, and the scene takes the colour they decode to::

    grass = { space = "hsl", hue = [28, 115], saturation = [0.2, 0.5], lightness = [0.18, 0.42] }
    rock  = { space = "rgb", r = [60, 200], g = [50, 190], b = 80 }

The genes of such a colour are ``grass_hue``, ``grass_saturation``, ``grass_lightness``
(genes.COLOUR_SPACES), which may also be given one by one as ``grass_hue = { min = 35, max = 125 }``;
a material's colour is in one space, never part RGB and part HSL.

Every one of the paper's 20 genes is required (each colour in one space); the extra genes
(genes.EXTRA_GENES: terrain seed, octaves, roughness, ridge sharpness, camera heading and
height) are optional, and the ones a profile names are the extra genes its genomes have.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from terravolve.core import atomic
from terravolve.core.errors import ProfileError, shown
from terravolve.core.paths import PROFILE_SUFFIX, Layout, profile_file_in, profile_files_in, shipped_profiles_dir
from terravolve.model.genes import (
    CHANNELS,
    COLOUR_SPACES,
    COLOURS,
    KNOWN_GENES,
    SCALAR_NAMES,
    GeneSpec,
    base_gene_names,
    canonical_names,
    colour_genes,
    colour_range_problem,
    colour_space,
    is_colour,
    spec_problem,
)


@dataclass(frozen=True)
class Profile:
    """Named gene bounds, in canonical gene order: the paper's 20, then any extra genes."""

    name: str
    specs: tuple[GeneSpec, ...]
    description: str = ""
    elite: int | None = None
    source: Path | None = field(default=None, compare=False)

    @property
    def gene_names(self) -> tuple[str, ...]:
        """The profile's genes, in canonical order."""
        return tuple(s.name for s in self.specs)

    def spec(self, name: str) -> GeneSpec:
        return self.specs[self.gene_names.index(name)]


def _number(value: Any, what: str, path: Path) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProfileError(f"{what} must be a number, not {shown(value)}", path)
    return float(value)


def _checked(spec: GeneSpec, path: Path) -> GeneSpec:
    problem = spec_problem(spec) or colour_range_problem(spec)
    if problem:
        raise ProfileError(f"gene {spec.name!r}: {problem}", path)
    return spec


def _gene_spec(name: str, entry: Any, path: Path) -> GeneSpec:
    if not isinstance(entry, dict):
        raise ProfileError(f"gene {name!r} must be a table like {{ min = 0, max = 1 }}", path)
    keys = set(entry)
    if keys == {"static"}:
        value = _number(entry["static"], f"static value of {name!r}", path)
        if not math.isfinite(value):
            raise ProfileError(f"gene {name!r}: static value {value!r} is not a finite number", path)
        if is_colour(name) and not (0 <= value <= 255 and value == int(value)):
            raise ProfileError(f"static colour {name!r} must be an integer in 0..255, not {value:g}", path)
        return _checked(GeneSpec(name, value, value, static=True), path)
    if keys == {"min", "max"}:
        low = _number(entry["min"], f"min of {name!r}", path)
        high = _number(entry["max"], f"max of {name!r}", path)
        spec = _checked(GeneSpec(name, low, high), path)
        if is_colour(name) and not (0 <= low and high <= 255):
            raise ProfileError(f"colour {name!r} range must lie in 0..255", path)
        return spec
    raise ProfileError(f"gene {name!r} needs either min and max, or static (got {sorted(keys)})", path)


def _spaced_colour(key: str, entry: dict[str, Any], path: Path) -> dict[str, Any]:
    """``grass = { space = "hsl", hue = [28, 115], … }`` as its three genes' tables."""
    space = entry["space"]
    if space not in COLOUR_SPACES:
        raise ProfileError(f"colour {key!r}: space {shown(space)} is not one of {', '.join(COLOUR_SPACES)}", path)
    channels = COLOUR_SPACES[space]
    given = set(entry) - {"space"}
    if given != set(channels):
        extra, lacking = sorted(given - set(channels)), [c for c in channels if c not in given]
        detail = "; ".join(part for part in (
            f"unknown {', '.join(extra)}" if extra else "", f"missing {', '.join(lacking)}" if lacking else "") if part)
        raise ProfileError(f"colour {key!r} in {space} needs {', '.join(channels)} ({detail})", path)
    tables: dict[str, Any] = {}
    for channel, name in zip(channels, colour_genes(key, space), strict=True):
        value = entry[channel]
        if isinstance(value, list):
            if len(value) != 2:
                raise ProfileError(f"colour {key!r}: {channel} needs [min, max] or one value, "
                                   f"not {len(value)} numbers", path)
            tables[name] = {"min": value[0], "max": value[1]}
        else:
            tables[name] = {"static": value}
    return tables


def _expand_colours(genes: dict[str, Any], path: Path) -> dict[str, Any]:
    """Split ``sand = {...}`` entries into sand_r, sand_g, sand_b (or sand_hue, … for a space)."""
    flat: dict[str, Any] = {}
    for key, entry in genes.items():
        if key not in COLOURS:
            flat[key] = entry
            continue
        if isinstance(entry, dict) and "space" in entry:
            for name, table in _spaced_colour(key, entry, path).items():
                if name in genes:
                    raise ProfileError(f"gene {name!r} is given twice (as {key!r} and {name!r})", path)
                flat[name] = table
            continue
        for i, channel in enumerate(CHANNELS):
            name = f"{key}_{channel}"
            if name in genes:
                raise ProfileError(f"gene {name!r} is given twice (as {key!r} and {name!r})", path)
            part = entry
            if isinstance(entry, dict) and isinstance(entry.get("static"), list):
                if len(entry["static"]) != 3:
                    raise ProfileError(f"static colour {key!r} needs three channels [R, G, B]", path)
                part = {"static": entry["static"][i]}
            flat[name] = part
    return flat


def _expected_base(genes: dict[str, Any]) -> list[str]:
    """The 20 base genes a profile should have, each colour in the space it names genes of (else RGB)."""
    expected = list(SCALAR_NAMES)
    for material in COLOURS:
        named = [space for space in COLOUR_SPACES if any(n in genes for n in colour_genes(material, space))]
        expected += colour_genes(material, colour_space(genes, material) or (named[0] if named else "rgb"))
    return expected


def parse_profile(text: str, path: Path, default_name: str) -> Profile:
    """Build a profile from TOML text; ``path`` names the file in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"not valid TOML: {exc}", path) from None
    except (RecursionError, ValueError) as exc:  # nested too deep, a number of thousands of digits
        raise ProfileError(f"cannot be read as a profile ({type(exc).__name__}: nested too deep or a "
                           "number too long)", path) from None
    unknown_top = set(data) - {"name", "description", "genes", "elite"}
    if unknown_top:
        raise ProfileError(f"unknown setting(s): {', '.join(sorted(unknown_top))}", path)
    genes = data.get("genes")
    if not isinstance(genes, dict):
        raise ProfileError("missing [genes] table", path)
    genes = _expand_colours(genes, path)
    unknown = [g for g in genes if g not in KNOWN_GENES]
    if unknown:
        raise ProfileError(f"unknown gene(s): {', '.join(unknown)}", path)
    for material in COLOURS:
        spaces = [space for space in COLOUR_SPACES if any(n in genes for n in colour_genes(material, space))]
        if len(spaces) > 1:
            raise ProfileError(f"colour {material!r} mixes {' and '.join(spaces)} genes: "
                               f"give its three genes in one space", path)
    if base_gene_names(genes) is None:
        missing = [g for g in _expected_base(genes) if g not in genes]
        raise ProfileError(f"missing gene(s): {', '.join(missing)}", path)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise ProfileError("name must be a non-empty string", path)
    elite = data.get("elite")
    if elite is not None and (isinstance(elite, bool) or not isinstance(elite, int) or elite < 0):
        raise ProfileError(f"elite must be a whole number >= 0, not {shown(elite)}", path)
    specs = tuple(_gene_spec(g, genes[g], path) for g in canonical_names(genes))
    return Profile(name, specs, str(data.get("description", "")), elite, path)


def resolve_profile_path(name_or_path: str, root: Path) -> Path:
    """A profile file from a name (run folder first, then shipped) or a path."""
    candidate = Path(name_or_path)
    if candidate.suffix == PROFILE_SUFFIX or "/" in name_or_path:
        return candidate
    for folder in (Layout(root).profiles_dir, shipped_profiles_dir()):
        path = profile_file_in(folder, name_or_path)
        if path.is_file():
            return path
    known = [p.stem for p in profile_files_in(shipped_profiles_dir())]
    raise ProfileError(f"no profile named {name_or_path!r} (known: {', '.join(known)})", candidate)


def load_profile(name_or_path: str | Path, root: Path = Path(".")) -> Profile:
    """Read and check a profile given by name or by path."""
    path = resolve_profile_path(str(name_or_path), root)
    try:
        text = atomic.read_text(path)
    except OSError as exc:
        raise ProfileError(f"cannot read profile: {exc.strerror}", path) from None
    except UnicodeDecodeError as exc:
        raise ProfileError(f"not UTF-8 text (byte {exc.start}: {exc.reason})", path) from None
    return parse_profile(text, path, path.stem)
