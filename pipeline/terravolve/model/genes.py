"""The genes of a landscape (the paper's 20, and the extra terrain and camera genes a
profile may add) and the 8-bit encoding of paper eq. 7-9."""

from __future__ import annotations

import math
from collections.abc import Iterable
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

#: The paper's 20 genes, in the order genome files and arrays use: every profile has them.
GENE_NAMES: tuple[str, ...] = tuple(n for n, _ in SCALAR_GENES) + COLOUR_GENES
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
#: Every gene a profile or genome may name, in canonical order.
KNOWN_GENES: tuple[str, ...] = GENE_NAMES + EXTRA_GENE_NAMES
UNITS: dict[str, str] = {**dict(SCALAR_GENES), **{n: "rgb" for n in COLOUR_GENES}, **dict(EXTRA_GENES)}


def canonical_names(names: Iterable[str]) -> tuple[str, ...]:
    """Known gene names in canonical order (the paper's 20 first, then the extra ones)."""
    wanted = set(names)
    return tuple(n for n in KNOWN_GENES if n in wanted)


def is_colour(name: str) -> bool:
    """True for the nine 8-bit colour channels (sand/rock/grass R, G, B)."""
    return name in COLOUR_GENES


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


def values_agree(value: float, code: int, spec: GeneSpec) -> bool:
    """Whether a written value is the decoding of its code (to 1% of a step)."""
    expected = decode_gene(code, spec)
    tolerance = 0.01 * spec.step if not spec.static else 0.0
    tolerance = max(tolerance, 1e-12 * max(1.0, abs(expected)))
    return abs(value - expected) <= tolerance
