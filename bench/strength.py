"""Strength benchmark: how far "more like this" children look from their parent, by strength,
against the usual bit-flip mutation (the baseline, in the same run).

For each of a few random landscape genomes (the parents), 8 children are made by each method:
``flip`` (ga.mutation at its default rate, one flipped bit per child on average: what breed
does after a crossover) and ``children_of`` at strengths 0.05, 0.1 and 0.3 (ga.steering). All
are rendered at 80x60 draft by `terravolve render` in one temporary run; the figure is each
child's distance from its parent's picture: the RMS difference of their grey pixels (0..255).
Printed per method: the median distance, its 10th and 90th percentiles, and the share of
children within 2 levels of their parent (a child that looks the same: a wasted picture).
A strength should give a distance that grows with it and a narrow spread; the bit flips' spread
is the lottery the strength replaces.

Usage: python bench/strength.py [--parents 3] [--children 8] [--seed 21]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from terravolve.core.images import read_grey8
from terravolve.core.paths import Layout
from terravolve.ga.mutation import mutate_genome
from terravolve.ga.steering import children_of
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.run.breeding import write_generation

STRENGTHS = (0.05, 0.1, 0.3)


def terravolve(*args: str | Path) -> None:
    subprocess.run([sys.executable, "-m", "terravolve", "-q", *map(str, args)], check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parents", type=int, default=3)
    parser.add_argument("--children", type=int, default=8)
    parser.add_argument("--seed", type=int, default=21)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="terravolve-strength-") as temporary:
        root = Path(temporary) / "run"
        terravolve("init", "--profile", "landscape", "--population", str(max(2, args.parents)), "--seed",
                   str(args.seed), "--root", root)
        layout = Layout(root)
        parents = [read_genome(path) for path in layout.genome_files(0)][:args.parents]
        methods: dict[str, list[tuple[Genome, Genome]]] = {}
        number = 1
        for name in ("flip", *(f"strength {s:g}" for s in STRENGTHS)):
            made: list[Genome] = []
            pairs: list[tuple[Genome, Genome]] = []
            rng = np.random.default_rng(args.seed + number)
            for parent in parents:
                if name == "flip":
                    kids = [mutate_genome(parent, rng, gid=f"g{number:04d}-{len(made) + i:02d}")
                            for i in range(args.children)]
                else:
                    kids = children_of(parent, number, args.children, rng, strength=float(name.split()[1]),
                                       first_index=len(made))
                made += kids
                pairs += [(parent, kid) for kid in kids]
            write_generation(layout, number, made)
            methods[name] = pairs
            number += 1
        for generation in range(number):
            terravolve("render", str(generation), "--root", root, "--size", "80x60", "--quality", "draft")
        print(f"{len(parents)} landscape parents (seed {args.seed}), {args.children} children each, "
              f"80x60 draft; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'method':<14} {'median':>7} {'p10':>6} {'p90':>6}  {'same (<2)':>9}")
        for name, pairs in methods.items():
            pictures = {g.id: layout.pictures_by_id(g.generation)[g.id] for pair in pairs for g in pair}
            distances = np.array([
                float(np.sqrt(np.mean((read_grey8(pictures[a.id]).astype(float)
                                       - read_grey8(pictures[b.id]).astype(float)) ** 2)))
                for a, b in pairs])
            low, median, high = np.percentile(distances, [10, 50, 90])
            print(f"{name:<14} {median:7.2f} {low:6.2f} {high:6.2f}  {np.mean(distances < 2):9.0%}")


if __name__ == "__main__":
    main()
