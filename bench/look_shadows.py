"""Does the terrain shade itself? POV-Ray's shadow-ray statistics for low suns, in several checkouts.

Held-out genomes: for each of ``--profile`` (comma-separated; default landscape, the
default profile, and experiment1) the first ``--count`` random genomes of ``--seed``
(default: 24 of seed 2000) whose sun stands lower than ``--sun-below`` degrees (35), each checkout writing their scenes with its own library and render options, as
bench/scene_cost.py does; rendered at ``--size`` (320x240), one single-threaded POV-Ray
at a time, the checkouts alternating.

The figure: POV-Ray's log ends with "Shadow Ray Tests: N  Succeeded: M", the rays cast
from every lit point towards the sun and how many of them met something on the way. Only
the terrain (its isosurface, or the height field standing in for it) casts shadows in
the scene (the clouds and the water are no_shadow or cannot be between a point and the
sun), so M / N is the share of the points the camera sees whose sun the terrain hides. A
picture counts as *the terrain shading itself* when that share is at least
``--threshold`` (1 %: at 320x240 a few hundred shaded samples, a shadow one can see).
Prints the figure's definition, per genome the sun's elevation/heading in degrees (each
checkout decodes the same codes by its own profile) and each checkout's share and CPU-seconds, then
per profile and checkout the share of pictures over the threshold (target: at least
90 %), the median share and the median CPU-seconds; the load average at the start and
the end.

The brightness of the same pictures (through this checkout's tone curve; pass
``--quality final`` for the finals): per genome and checkout the mean sRGB level (0..255,
every channel) of the picture and of its lower half (the ground, nearly always) and the
share of its pixels clipped white (every channel >= 250, bench/preview.py's figure); per
profile and checkout their medians, the darkest lower half and the worst clipped share.
Targets for landscape (issue 26, a picture one can read: experiment1's finals measured 110
and 79): picture median >= 95, lower half median >= 70 and none under ~45, clipped white
median <= 1 %. (Only the stand-in casts the sun's shadows since the shadow-only copy of the
terrain left the scene: it lay under the stand-in where ridges cast shadows and shaded
nothing more, measured with this bench and bench/scene_cost.py --compare. Pictures
under the threshold are those whose sun lights the slopes in view from behind the
camera or above their steepness: the terrain itself, made to cast shadows, shades
under 0.2 % of their shadow rays too.)

Usage: python bench/look_shadows.py --tree main=/work/main --tree new=. [--profile landscape,experiment1]
       [--count 24] [--seed 2000]
       [--sun-below 35] [--size 320x240] [--quality draft|final] [--threshold 0.01] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt

from preview import clipped
from scene_cost import picture, render, write_scenes

_SHADOWS = re.compile(r"Shadow Ray Tests:\s+(\d+)\s+Succeeded:\s+(\d+)")


def shadow_share(log: Path) -> float:
    """Succeeded over tested shadow rays in a POV-Ray log (0 when it cast none)."""
    found = _SHADOWS.findall(log.read_text(encoding="utf-8", errors="replace"))
    tests = sum(int(t) for t, _ in found)
    return sum(int(s) for _, s in found) / tests if tests else 0.0


def brightness(pixels: npt.NDArray[np.int16]) -> tuple[float, float, float]:
    """Mean sRGB level (0..255) of a picture and of its lower half, and its share of clipped white."""
    return float(pixels.mean()), float(pixels[pixels.shape[0] // 2:].mean()), clipped(pixels)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH[@QUALITY]")
    parser.add_argument("--profile", default="landscape,experiment1", help="comma-separated profile names")
    parser.add_argument("--count", type=int, default=24)
    parser.add_argument("--seed", type=int, default=2000)
    parser.add_argument("--sun-below", type=float, default=35.0)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--quality", default="draft")
    parser.add_argument("--threshold", type=float, default=0.01)
    parser.add_argument("--keep", type=Path, default=None)
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    size = (width, height)
    trees = dict(item.split("=", 1) for item in args.tree)
    print(f"The figure: a picture shows the terrain shading itself when at least {100 * args.threshold:g} % of "
          "its shadow rays (POV-Ray's \"Shadow Ray Tests\", cast from every lit point the camera sees "
          "towards the sun) met the terrain (\"Succeeded\"); target: at least 90 % of the pictures")
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    summary = []
    for profile in args.profile.split(","):
        args.profile = profile
        summary += shadows_of_profile(args, trees, size)
    for line in summary:
        print(line)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


def shadows_of_profile(args: argparse.Namespace, trees: dict[str, str], size: tuple[int, int]) -> list[str]:
    """Render one profile's held-out genomes in every checkout; the summary lines."""
    print(f"{args.profile} genomes of seed {args.seed} with the sun below {args.sun_below:g} degrees, "
          f"{size[0]}x{size[1]} {args.quality}")
    share: dict[str, dict[str, float]] = {label: {} for label in trees}
    cpu: dict[str, dict[str, float]] = {label: {} for label in trees}
    light: dict[str, dict[str, tuple[float, float, float]]] = {label: {} for label in trees}
    with tempfile.TemporaryDirectory(prefix="terravolve-shadows-") as tmp:
        base = (args.keep / args.profile) if args.keep is not None else Path(tmp)
        plans = {label: write_scenes(tree, base / label, args, sun_below=args.sun_below)
                 for label, tree in trees.items()}
        ids = next(iter(plans.values()))["ids"]
        if any(plan["ids"] != ids for plan in plans.values()):
            raise SystemExit("the trees made different genomes")
        for n, genome_id in enumerate(ids):
            for label in (list(trees) if n % 2 == 0 else list(reversed(trees))):
                cpu[label][genome_id] = render(base / label, genome_id, plans[label]["options"], size, False)
                share[label][genome_id] = shadow_share(base / label / f"{genome_id}.log")
                light[label][genome_id] = brightness(picture(base / label, genome_id))
            sun = " ".join(f"{label} sun {plan['suns'][n][0]:4.1f}/{plan['suns'][n][1]:6.1f}"
                           for label, plan in plans.items() if "suns" in plan)
            print(f"  {genome_id}  {sun}  " + "  ".join(
                f"{label} {100 * share[label][genome_id]:6.2f} % {cpu[label][genome_id]:5.2f} s "
                "sRGB {:3.0f}/{:3.0f} white {:4.1f} %".format(*light[label][genome_id][:2], 100 * light[label][genome_id][2])
                for label in trees), flush=True)
    lines = []
    for label in trees:
        shares = list(share[label].values())
        over = sum(s >= args.threshold for s in shares)
        lines.append(f"{args.profile} {label}: pictures with any shadow ray blocked {sum(s > 0 for s in shares)}, "
                     f">= 0.1 % {sum(s >= 0.001 for s in shares)}, >= 1 % {sum(s >= 0.01 for s in shares)} "
                     f"of {len(shares)}")
        lines.append(f"{args.profile} {label}: terrain shading itself (>= {100 * args.threshold:g} % of shadow rays "
                     f"blocked) in {over} of {len(shares)} pictures ({100 * over / len(shares):.0f} %); median share "
                     f"{100 * statistics.median(shares):.2f} %; median {statistics.median(cpu[label].values()):.3g} "
                     "CPU-s")
        means, lows, whites = zip(*light[label].values(), strict=True)
        lines.append(f"{args.profile} {label}: brightness ({args.quality}): mean sRGB median {statistics.median(means):.0f}, "
                     f"lower half median {statistics.median(lows):.0f} (darkest {min(lows):.0f}); clipped white "
                     f"median {100 * statistics.median(whites):.2f} %, worst {100 * max(whites):.2f} %")
    return lines


if __name__ == "__main__":
    main()
