"""Look benchmark: how a profile's random landscapes look, one figure per section.

Every section takes the same held-out random genomes of each profile (one genome per seed,
seeds 1000-1063 by default: never the seeds the profiles were looked at with) and prints
one figure per profile, the profile under test (landscape) first and the paper's
experiment1 as the baseline. A section is one function, ``SECTIONS`` lists them in the
order ``main`` prints them, and ``--section`` picks some.

colour
    The share of genomes whose every material colour (sand, rock, grass: the sRGB colour
    the genes decode to, genome.colour) lies in its natural range, and each material's own
    share. The natural ranges are stated below in HSV (hue in degrees, saturation and value
    in 0..1, of the 8-bit sRGB colour), from what these materials look like in nature, and
    independently of any profile's ranges (the landscape profile's are in HSL and differ in
    shape, so a corner of its box can fall outside them). Target (issue 26): at least 90 %
    for landscape.

    grass, vegetation seen from afar (spring meadow, conifer and broadleaf forest, olive
    scrub, dry straw, autumn bracken): hue 20..160, saturation 0.10..0.85, value 0.08..0.75.
    sand (white coral to yellow beach, ochre and red desert, grey and volcanic sand): any
    hue when saturation < 0.10 (greys), else hue 10..60 and saturation up to 0.75; value
    0.25..0.97.
    rock (granite, basalt, limestone, sandstone, ochre cliffs, slate): any hue when
    saturation < 0.12 (greys); hue 0..60 or 330..360 (reds, browns, ochres) with
    saturation up to 0.75; hue 180..260 (slate, blue-grey) with saturation up to 0.25;
    value 0.06..0.85.

sun
    The share of genomes whose sun stands between 3 and 45 degrees and not within 60 degrees
    of straight behind the camera (the camera looks north, sun_heading 0, in every
    profile's scene without a camera_heading gene; a sun at heading 180 lights the view
    from behind the camera and flattens it): the Terragen tutorial's "side or back light
    at 3-35 degrees", with room. No rendering; a property of the profile's ranges.

Usage: python bench/look.py [--profile landscape experiment1] [--seed 1000] [--count 64]
       [--section colour sun]
"""

from __future__ import annotations

import argparse
import colorsys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from terravolve.model.genes import COLOURS
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile

# ---- colour ---------------------------------------------------------------------------


@dataclass(frozen=True)
class HueBand:
    """Hues low..high (degrees, low > high wraps through 0) allowed up to a saturation."""

    low: float
    high: float
    max_saturation: float

    def holds(self, hue: float, saturation: float) -> bool:
        inside = self.low <= hue <= self.high if self.low <= self.high else (hue >= self.low or hue <= self.high)
        return inside and saturation <= self.max_saturation


@dataclass(frozen=True)
class NaturalRange:
    """A material's natural colours in HSV: greys of any hue below ``grey``, else a hue band."""

    grey: float                      # saturation below which any hue is natural (0: none)
    bands: tuple[HueBand, ...]
    min_saturation: float
    value: tuple[float, float]

    def problem(self, rgb: Sequence[float]) -> str | None:
        """Why an 8-bit sRGB colour is not natural for the material, or None."""
        hue, saturation, value = hsv(rgb)
        if not self.value[0] <= value <= self.value[1]:
            return f"value {value:.3f} outside {self.value[0]}..{self.value[1]}"
        if saturation < self.min_saturation:
            return f"saturation {saturation:.3f} below {self.min_saturation}"
        if saturation < self.grey or any(b.holds(hue, saturation) for b in self.bands):
            return None
        return f"hue {hue:.0f} at saturation {saturation:.2f}"


#: The natural ranges the colour section tests against (see the module's docstring).
NATURAL: dict[str, NaturalRange] = {
    "grass": NaturalRange(grey=0.0, bands=(HueBand(20, 160, 0.85),), min_saturation=0.10, value=(0.08, 0.75)),
    "sand": NaturalRange(grey=0.10, bands=(HueBand(10, 60, 0.75),), min_saturation=0.0, value=(0.25, 0.97)),
    "rock": NaturalRange(grey=0.12, bands=(HueBand(330, 60, 0.75), HueBand(180, 260, 0.25)),
                         min_saturation=0.0, value=(0.06, 0.85)),
}


def hsv(rgb: Sequence[float]) -> tuple[float, float, float]:
    """Hue (degrees), saturation and value (0..1) of an 8-bit-scale sRGB colour."""
    h, s, v = colorsys.rgb_to_hsv(*(min(255.0, max(0.0, c)) / 255.0 for c in rgb))
    return 360.0 * h, s, v


def colour_problems(genome: Genome) -> dict[str, str]:
    """Each material of a genome whose colour is not natural, with why."""
    problems = {}
    for material in COLOURS:
        problem = NATURAL[material].problem(genome.colour(material))
        if problem is not None:
            problems[material] = problem
    return problems


def colour_section(profile: str, genomes: list[Genome]) -> list[str]:
    """The share of genomes with every material colour natural, and per material."""
    problems = [colour_problems(g) for g in genomes]
    natural = sum(1 for p in problems if not p)
    per_material = "  ".join(
        f"{m} {100 * sum(1 for p in problems if m not in p) / len(genomes):5.1f} %" for m in COLOURS)
    lines = [f"{profile:<12} every colour natural: {natural:2d}/{len(genomes)} = "
             f"{100 * natural / len(genomes):5.1f} %   ({per_material})"]
    for genome, found in zip(genomes, problems, strict=True):
        if found and len(lines) <= 3:  # a few examples of what fails
            shown = "; ".join(f"{m} #{_hex(genome.colour(m))}: {why}" for m, why in found.items())
            lines.append(f"{'':12}   e.g. {genome.id} (seed {genome.origin.seed}): {shown}")
    return lines


def _hex(rgb: Sequence[float]) -> str:
    return "".join(f"{round(min(255.0, max(0.0, c))):02x}" for c in rgb)


# ---- sun ------------------------------------------------------------------------------

SUN_ELEVATION = (3.0, 45.0)
BEHIND_CAMERA = 60.0   # degrees either side of heading 180


def sun_section(profile: str, genomes: list[Genome]) -> list[str]:
    """The share of genomes with a low-to-mid sun that is not behind the camera."""
    def good(genome: Genome) -> bool:
        values = genome.values
        heading = (values["sun_heading"] - values.get("camera_heading", 0.0)) % 360.0
        low, high = SUN_ELEVATION
        return low <= values["sun_elevation"] <= high and abs(heading - 180.0) > BEHIND_CAMERA
    share = sum(1 for g in genomes if good(g))
    return [f"{profile:<12} sun {SUN_ELEVATION[0]:g}..{SUN_ELEVATION[1]:g} deg, not within "
            f"{BEHIND_CAMERA:g} deg of behind the camera: {share:2d}/{len(genomes)} = "
            f"{100 * share / len(genomes):5.1f} %"]


# ---- main -----------------------------------------------------------------------------

Section = Callable[[str, list[Genome]], list[str]]
#: The sections, in the order main prints them: a title and its figure per profile.
SECTIONS: dict[str, tuple[str, Section]] = {
    "colour": ("Colour: every material colour in its natural range (HSV test; target >= 90 % for landscape)",
               colour_section),
    "sun": ("Sun: low to mid, not behind the camera", sun_section),
}


def held_out_genomes(profile: str, seed: int, count: int) -> list[Genome]:
    """One random genome of ``profile`` per seed, seeds ``seed`` .. ``seed + count - 1``."""
    loaded = load_profile(profile)
    return [random_genomes(loaded, 0, 1, s)[0] for s in range(seed, seed + count)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--profile", nargs="+", default=["landscape", "experiment1"],
                        help="profiles, the one under test first, the baseline after")
    parser.add_argument("--seed", type=int, default=1000, help="the first held-out seed")
    parser.add_argument("--count", type=int, default=64, help="genomes per profile, one per seed")
    parser.add_argument("--section", nargs="+", choices=list(SECTIONS), default=list(SECTIONS))
    args = parser.parse_args()
    genomes = {p: held_out_genomes(p, args.seed, args.count) for p in args.profile}
    print(f"{args.count} random genomes per profile, one per seed, seeds {args.seed}..{args.seed + args.count - 1}")
    for name in args.section:
        title, section = SECTIONS[name]
        print(f"\n{title}")
        for profile, found in genomes.items():
            for line in section(profile, found):
                print(line)


if __name__ == "__main__":
    main()
