"""Terrain gradient bench: how close each slice's steepest slope comes to its max_gradient.

For random genomes of both profiles it renders every scene with the terrain
bounds inflated (so POV-Ray's root search samples densely and reports each
slice's steepest slope), then prints, per slice, the margin the bound in
pipeline/terravolve/render/scene.py would need: (steepest slope - camera steepness) /
scene.slope_bound, and (steepest slope - camera steepness) over the slice's envelope with its
margins (scene.terrain_gradient: scene.slice_margins, the lowland's part at least
scene.LOWLAND_MARGIN). A share above 1 means a genome whose terrain is steeper than its max_gradient
allows (holes are possible).

With ``--slopes`` it measures each genome's own slope map first (render/slopes.py) and prints
instead, per slice, the margin the per-genome bound needs at this size: (steepest slope -
the slice's ray steepness) / the slope the map measured, against scene.SLOPE_MARGIN, and the
steepest slope over the genome's real max_gradient (the envelope's or its own, the lower).

Usage: python bench/gradients.py [--count 20] [--seed 7] [--size 320x240] [--final] [--slopes]
                                [--profiles experiment1,experiment2,explorer]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile
from terravolve.render import scene, slopes
from terravolve.render.generation import cores

REPORT = re.compile(r"Line: (\d+)\s+Shutdown Warning: The maximum gradient found was ([0-9]+\.[0-9]+)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=20, help="genomes per profile")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--final", action="store_true", help="anti-aliased as the final preset (else as the draft's)")
    parser.add_argument("--profiles", default="experiment1,experiment2", help="comma-separated profile names")
    parser.add_argument("--slopes", action="store_true", help="the margin the per-genome bound needs")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    real = scene.terrain_gradient
    edges = scene.SLICE_EDGES
    genomes = [(name, g) for i, name in enumerate(args.profiles.split(","))
               for g in random_genomes(load_profile(name), 0, args.count, seed=args.seed + i)]

    def slope_map(folder: Path, stem: str, genome: Genome) -> tuple[float, ...] | None:
        values = scene.scene_values(genome, "draft")
        (folder / f"{stem}-slopes.pov").write_text(slopes.slopes_text(values), encoding="utf-8")
        size = slopes.map_size(values)
        subprocess.run(["povray", "-D", "+WT1", f"+W{size[0]}", f"+H{size[1]}", "-A", "+FN16",
                        "File_Gamma=1.0", "Grayscale_Output=on", f"+I{stem}-slopes.pov", f"+O{stem}-slopes.png"],
                       cwd=folder, capture_output=True, check=True)
        return slopes.measure_map(folder / f"{stem}-slopes.png")

    def measure(folder: Path, name: str, genome: Genome) -> list[tuple[float, float, str]]:
        stem = f"{name}-{genome.id}"
        measured = slope_map(folder, stem, genome) if args.slopes and slopes.measured(genome) else None
        quality = "final" if args.final else "draft"
        bounded = scene.genome_slices(genome, measured, quality) if measured is not None else []
        margin = scene.slope_margin(width, scene.PRESETS[quality].aa_depth)
        scene.terrain_gradient = lambda *a, **k: 3.0 * real(*a, **k) + 1.0
        text = scene.scene_text(genome)
        (folder / f"{stem}.pov").write_text(text, encoding="utf-8")
        lines = [n for n, line in enumerate(text.splitlines(), 1) if line.lstrip().startswith("function { y - (")]
        preset = scene.PRESETS["final" if args.final else "draft"]
        options = ["-A"] if preset.antialias is None else [f"+A{preset.antialias}", f"+R{preset.aa_depth}", "+AM2", "-J"]
        log = subprocess.run(["povray", "-D", "+WT1", f"+W{width}", f"+H{height}", *options,
                              f"+I{stem}.pov", f"+O{stem}.png"],
                             cwd=folder, capture_output=True, text=True).stderr
        found = {int(line): float(slope) for line, slope in REPORT.findall(log)}
        v = genome.values
        steepness = scene.camera_steepness(width, height, scene.genome_camera(genome))
        detail = scene.terrain_shape(v).detail
        margins = scene.slice_margins(max(v["terrain_height"], 1.0), bool(genome.extra_genes))
        needed = []
        if args.slopes:
            for k, line in enumerate(lines):
                if measured is None or not bounded:
                    continue
                ray = min(steepness, float(bounded[k]["ray_steepness"]))
                bound = min(steepness + float(bounded[k]["terrain_gradient"]), ray + margin * measured[k])
                need = (found.get(line, 0.0) - ray) / max(measured[k], 1e-6)
                needed.append((need, found.get(line, 0.0) / bound, stem))
            return needed
        for k, line in enumerate(lines):
            near = max(edges[0], edges[k] - scene.SLICE_OVERLAP)
            far = min(edges[-1], edges[k + 1] + scene.SLICE_OVERLAP)
            relief, framing = max(v["terrain_height"], 1.0), scene.genome_framing(genome)
            bound = scene.slope_bound(relief, v["terrain_spikes"], z_near=near, z_far=far, detail=detail,
                                      framing=framing)
            gradient = real(relief, v["terrain_spikes"], near, far, margins[k], detail=detail, framing=framing)
            need = (found.get(line, 0.0) - steepness) / bound
            needed.append((need, (found.get(line, 0.0) - steepness) / gradient, stem))
        return needed

    with tempfile.TemporaryDirectory(prefix="terravolve-gradients-") as folder:
        with ThreadPoolExecutor(cores()) as pool:
            results = list(pool.map(lambda job: measure(Path(folder), *job), genomes))
    scene.terrain_gradient = real
    print(f"{len(genomes)} genomes of {args.profiles}, {width}x{height} {'final' if args.final else 'draft'}, "
          f"load average {Path('/proc/loadavg').read_text().split()[0]}")
    if args.slopes:
        margin = scene.slope_margin(width, scene.PRESETS["final" if args.final else "draft"].aa_depth)
        print(f"the per-genome bound: margin {margin:.3f} at this size over slope maps of (up to) {slopes.MAP_SIZE[0]}x"
              f"{slopes.MAP_SIZE[1]} (explorer genomes keep the envelope: left out)")
        results = [r for r in results if r]
        for k in range(len(edges) - 1):
            column = sorted((r[k] for r in results), reverse=True)
            share = max(column, key=lambda r: r[1])
            print(f"slice {k} ({edges[k] / 1000:g}-{edges[k + 1] / 1000:g} km): margin needed max {column[0][0]:.3f} "
                  f"({column[0][2]}), mean {sum(m for m, _, _ in column) / len(column):.3f}; steepest over the "
                  f"real max_gradient {share[1]:.3f} ({share[2]})")
        return
    for k in range(len(edges) - 1):
        column = sorted((r[k] for r in results), reverse=True)
        mean = sum(m for m, _, _ in column) / len(column)
        share = max(column, key=lambda r: r[1])
        print(f"slice {k} ({edges[k] / 1000:g}-{edges[k + 1] / 1000:g} km): margin needed max {column[0][0]:.3f} "
              f"({column[0][2]}), mean {mean:.3f}; of the envelope with its margins max {share[1]:.3f} ({share[2]})")


if __name__ == "__main__":
    main()
