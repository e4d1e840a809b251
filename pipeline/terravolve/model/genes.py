"""The genes of a landscape (the paper's 20, and the extra terrain and camera genes a
profile may add), the 8-bit encoding of paper eq. 7-9, and the colours the colour genes
decode to."""

from __future__ import annotations

import colorsys
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

CODE_MIN = 0
CODE_MAX = 255
CODE_BITS = 8

#: Scalar genes in canonical order, with the unit a profile gives them in.
SCALAR_GENES: tuple[tuple[str, str], ...] = (
    ("sun_elevation", "deg"),
    ("sun_heading", "deg"),
    ("terrain_height", "m"),
    ("terrain_spikes", ""),
    ("cloud_altitude", "m"),
    ("cloud_mix", ""),
    ("cloud_density", ""),
    ("cloud_depth", "m"),
    ("water_waves", ""),
    ("water_roughness", ""),
    ("water_level", "m"),
)
COLOURS: tuple[str, ...] = ("sand", "rock", "grass")
CHANNELS: tuple[str, ...] = ("r", "g", "b")
COLOUR_GENES: tuple[str, ...] = tuple(f"{c}_{ch}" for c in COLOURS for ch in CHANNELS)
#: The spaces a material's three colour genes may be in, with their channels: the paper's
#: 8-bit sRGB (r, g, b in 0..255), or hue (degrees; any range, taken modulo 360, so a range
#: may wrap through red as [-20, 40]), saturation and lightness (0..1) of HSL over sRGB.
#: Each channel is still one bounded 8-bit gene (eq. 7-9); only what the three decoded
#: values mean differs: ``material_rgb`` turns them into the colour the scene uses.
COLOUR_SPACES: dict[str, tuple[str, ...]] = {"rgb": CHANNELS, "hsl": ("hue", "saturation", "lightness")}
RGB = "rgb"
HSL = "hsl"
#: The colour genes of the HSL space, material by material.
HSL_GENES: tuple[str, ...] = tuple(f"{c}_{ch}" for c in COLOURS for ch in COLOUR_SPACES[HSL])

#: The paper's 20 genes, in the order genome files and arrays use: every profile has them
#: (or, for a material whose colour is in HSL, its three HSL genes in place of R, G, B).
GENE_NAMES: tuple[str, ...] = tuple(n for n, _ in SCALAR_GENES) + COLOUR_GENES
SCALAR_NAMES: tuple[str, ...] = tuple(n for n, _ in SCALAR_GENES)
#: Genes beyond the paper's (its future work: "more fractal terrain parameters"), in canonical
#: order after the 20. A profile may add any of them; a genome that has one is written as
#: genome format version 2. Without one, the scene uses the value it always used
#: (templates/landscape.pov.j2 documents each).
EXTRA_GENES: tuple[tuple[str, str], ...] = (
    ("terrain_seed", ""),          # which part of the fractal field: a shift of the noise field
    ("terrain_octaves", ""),       # octaves of the ridged multifractal (rounded to a whole number)
    ("terrain_roughness", ""),     # 1 - H of the ridged multifractal: how strong the fine octaves are
    ("ridge_sharpness", ""),       # mountain profile: 0 domes, 1 the ridge value, 2 sharp peaks
    ("camera_heading", "deg"),     # compass direction the camera looks in, 0 = north
    ("camera_height", "m"),        # camera altitude
)
EXTRA_GENE_NAMES: tuple[str, ...] = tuple(n for n, _ in EXTRA_GENES)
#: Every gene a profile or genome may name, in canonical order: the scalars, each material's
#: channels (R, G, B, then hue, saturation, lightness: a genome has one of the two), the extras.
KNOWN_GENES: tuple[str, ...] = (
    SCALAR_NAMES
    + tuple(f"{c}_{ch}" for c in COLOURS for space in COLOUR_SPACES.values() for ch in space)
    + EXTRA_GENE_NAMES)
UNITS: dict[str, str] = {**dict(SCALAR_GENES), **{n: "rgb" for n in COLOUR_GENES},
                         **{n: "deg" if n.endswith("_hue") else "" for n in HSL_GENES},
                         **dict(EXTRA_GENES)}


def canonical_names(names: Iterable[str]) -> tuple[str, ...]:
    """Known gene names in canonical order (the paper's 20 first, then the extra ones)."""
    wanted = set(names)
    return tuple(n for n in KNOWN_GENES if n in wanted)


def is_colour(name: str) -> bool:
    """True for the nine 8-bit colour channels (sand/rock/grass R, G, B)."""
    return name in COLOUR_GENES


def is_hsl(name: str) -> bool:
    """True for the nine HSL colour genes (sand/rock/grass hue, saturation, lightness)."""
    return name in HSL_GENES


def colour_genes(material: str, space: str) -> tuple[str, ...]:
    """A material's three gene names in a colour space: ``grass_hue``, ``grass_saturation``, …"""
    return tuple(f"{material}_{channel}" for channel in COLOUR_SPACES[space])


def colour_space(names: Iterable[str], material: str) -> str | None:
    """The space a material's genes are in among ``names``: "rgb", "hsl", or None (not one whole space)."""
    present = set(names)
    spaces = [space for space in COLOUR_SPACES if set(colour_genes(material, space)) <= present]
    mixed = any(n in present for space in COLOUR_SPACES if space not in spaces
                for n in colour_genes(material, space))
    return spaces[0] if len(spaces) == 1 and not mixed else None


def base_gene_names(names: Iterable[str]) -> tuple[str, ...] | None:
    """The 20 base genes (scalars, then each material's three) a set of names implies, or None.

    Each material's colour is in one space: its three RGB genes or its three HSL genes.
    """
    present = tuple(names)
    if not set(SCALAR_NAMES) <= set(present):
        return None
    base = list(SCALAR_NAMES)
    for material in COLOURS:
        space = colour_space(present, material)
        if space is None:
            return None
        base += colour_genes(material, space)
    return tuple(base)


def colour_range_problem(spec: GeneSpec) -> str | None:
    """What is wrong with a colour gene's bounds for its channel, or None.

    R, G, B lie in 0..255; saturation and lightness in 0..1; a hue range spans at most
    one turn (360 degrees) and lies within -360..720, so it may wrap either way.
    """
    name = spec.name
    if is_colour(name):
        low, high, what = 0.0, 255.0, "0..255"
    elif name.endswith(("_saturation", "_lightness")) and is_hsl(name):
        low, high, what = 0.0, 1.0, "0..1"
    elif name.endswith("_hue") and is_hsl(name):
        if spec.maximum - spec.minimum > 360.0:
            return f"hue range {spec.minimum:g}..{spec.maximum:g} spans more than 360 degrees"
        low, high, what = -360.0, 720.0, "-360..720 degrees"
    else:
        return None
    if not (low <= spec.minimum and spec.maximum <= high):
        if spec.static:
            return f"value {spec.minimum:g} lies outside {what}"
        return f"range {spec.minimum:g}..{spec.maximum:g} lies outside {what}"
    return None


@dataclass(frozen=True)
class GeneSpec:
    """One gene's bounds: evolved within [minimum, maximum], or static.

    A static gene has ``minimum == maximum`` (its fixed value) and code 0.
    """

    name: str
    minimum: float
    maximum: float
    static: bool = False

    @property
    def step(self) -> float:
        """The value one code step is worth (paper eq. 9, the *ratio*)."""
        if self.static:
            return 0.0
        return (self.maximum - self.minimum) / (CODE_MAX - CODE_MIN)

    @property
    def unit(self) -> str:
        return UNITS[self.name]


#: No gene needs a value this large (metres, degrees, 0..1 mixes, 8-bit colours): a profile or
#: genome beyond it is refused, so every value, step and scene number stays finite.
VALUE_LIMIT = 1e9


def spec_problem(spec: GeneSpec) -> str | None:
    """What is wrong with a gene's bounds (not finite, too large, empty), or None."""
    for what, value in (("value" if spec.static else "min", spec.minimum), ("max", spec.maximum)):
        if not math.isfinite(value):
            return f"{what} {value!r} is not a finite number"
        if abs(value) > VALUE_LIMIT:
            return f"{what} {value:g} lies beyond ±{VALUE_LIMIT:g}"
    if not spec.static and not spec.minimum < spec.maximum:
        return f"min {spec.minimum:g} >= max {spec.maximum:g}"
    return None


def decode_gene(code: int, spec: GeneSpec) -> float:
    """The value of an 8-bit code (paper eq. 8)."""
    if spec.static:
        return spec.minimum
    return spec.minimum + code * spec.step


def encode_gene(value: float, spec: GeneSpec) -> int:
    """The nearest 8-bit code of a value (paper eq. 7), clamped to 0..255."""
    if spec.static:
        return 0
    code = math.floor((value - spec.minimum) / spec.step + 0.5)
    return min(CODE_MAX, max(CODE_MIN, code))


def format_value(value: float) -> str:
    """The text form of a value in files: exact (shortest round-trip), stable."""
    if not math.isfinite(value):
        return repr(value)
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def display_value(value: float) -> str:
    """A value for a person to read: four significant digits (``21.18``, not ``21.176470588235297``),
    whole numbers from 1000 on (``13440``, not ``1.344e+04``)."""
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.4g}"


def step_value(value: float, spec: GeneSpec) -> str:
    """A gene's value for a person to read, to its step: as many decimals as one code step needs
    (``21.2`` for a step of 0.35, ``0.502`` for 1/255, ``5234`` for a step of 39); a static
    gene's, or one of no step, as display_value shows it."""
    step = spec.step
    if spec.static or not math.isfinite(step) or step <= 0:
        return display_value(value)
    decimals = max(0, math.ceil(-math.log10(step) - 1e-9))
    shown = f"{value:.{decimals}f}"
    return shown[1:] if shown.startswith("-") and float(shown) == 0 else shown  # no "-0.0"


def values_agree(value: float, code: int, spec: GeneSpec) -> bool:
    """Whether a written value is the decoding of its code (to 1% of a step)."""
    expected = decode_gene(code, spec)
    tolerance = 0.01 * spec.step if not spec.static else 0.0
    tolerance = max(tolerance, 1e-12 * max(1.0, abs(expected)))
    return abs(value - expected) <= tolerance


def hsl_to_rgb(hue: float, saturation: float, lightness: float) -> tuple[float, float, float]:
    """sRGB in 0..255 (not rounded) of a hue in degrees (taken modulo 360), saturation and
    lightness in 0..1 (clamped): the HSL of CSS Color 4."""
    r, g, b = colorsys.hls_to_rgb((hue % 360.0) / 360.0, min(1.0, max(0.0, lightness)),
                                  min(1.0, max(0.0, saturation)))
    return (255.0 * r, 255.0 * g, 255.0 * b)


def material_rgb(values: Mapping[str, float], material: str) -> tuple[float, float, float]:
    """A material's colour as 8-bit-scale sRGB (0..255, not rounded) from decoded gene values.

    A pure function of the values (so of the codes and bounds): RGB genes are the channels
    themselves, HSL genes go through ``hsl_to_rgb``.
    """
    space = colour_space(values, material)
    if space == HSL:
        hue, saturation, lightness = (values[n] for n in colour_genes(material, HSL))
        return hsl_to_rgb(hue, saturation, lightness)
    if space != RGB:
        raise KeyError(f"{material}: no whole set of colour genes (R, G, B or hue, saturation, lightness)")
    r, g, b = (min(255.0, max(0.0, values[n])) for n in colour_genes(material, RGB))
    return (r, g, b)
