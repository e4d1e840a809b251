"""The ridged multifractal's largest values, sampled with POV-Ray: what scene.RIDGE_MAXIMA holds.

The mountains' height is f_ridged_mf over its largest value (so that the peaks reach the
relief and no higher, and the terrain's boxes hold them). For each ``--gains`` (default the
table's) it evaluates f_ridged_mf with the paper's terrain (scene.RIDGE_H,
scene.RIDGE_LACUNARITY, scene.OCTAVES, scene.RIDGE_OFFSET) on a ``--grid`` x ``--grid``
(300) grid of the ground plan (TERRAIN_HALF_WIDTH either side, TERRAIN_DEPTH north, in the
noise's units of TERRAIN_SCALE metres), at ``--fields`` (4) fields a terrain_seed step apart,
one POV-Ray parse a gain (f_ridged_mf caches its weights from its first call). Prints per gain
the largest and the median value sampled, scene.ridge_bound (the analytic bound), and the
table's entry: the largest plus 5 % (room for peaks between the samples), with the table in
scene.py and the largest of the current table for comparison.

Usage: python bench/ridge_maxima.py [--gains 0.5,1.0,1.5] [--grid 300] [--fields 4]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import tempfile
from pathlib import Path

from terravolve.render import scene

LINE = re.compile(r"^sample (\S+)$", re.MULTILINE)


def sdl(gain: float, grid: int, fields: int) -> str:
    """A scene that only parses: #debug one line a sample of f_ridged_mf."""
    f = scene.format_number
    width = 2.0 * scene.TERRAIN_HALF_WIDTH / scene.TERRAIN_SCALE
    depth = scene.TERRAIN_DEPTH / scene.TERRAIN_SCALE
    step_x, step_z = (v / scene.TERRAIN_SCALE for v in scene.SEED_STEP)
    return f"""#version 3.7;
#include "functions.inc"
#for (F, 0, {fields - 1})
#for (I, 0, {grid - 1})
#for (J, 0, {grid - 1})
  #local X = -{f(width / 2)} + {f(width)}*I/{grid - 1} + F*{f(step_x)};
  #local Z = {f(depth)}*J/{grid - 1} + F*{f(step_z)};
  #debug concat("sample ", str(f_ridged_mf(X, 0, Z, {f(scene.RIDGE_H)}, {f(scene.RIDGE_LACUNARITY)}, \
{scene.OCTAVES}, {f(scene.RIDGE_OFFSET)}, {f(gain)}, 2), 0, 5), "\\n")
#end
#end
#end
"""


def sample(gain: float, grid: int, fields: int) -> list[float]:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "ridge.pov"
        path.write_text(sdl(gain, grid, fields), encoding="utf-8")
        run = subprocess.run(["povray", "-D", "+W1", "+H1", "-F", f"+I{path.name}", "+WT1"],
                             cwd=folder, capture_output=True, text=True, check=True)
    return [float(v) for v in LINE.findall(run.stderr + run.stdout)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default=",".join(str(g) for g, _ in scene.RIDGE_MAXIMA))
    parser.add_argument("--grid", type=int, default=300)
    parser.add_argument("--fields", type=int, default=4)
    args = parser.parse_args()
    print(f"f_ridged_mf: H {scene.RIDGE_H}, lacunarity {scene.RIDGE_LACUNARITY}, {scene.OCTAVES} octaves, "
          f"offset {scene.RIDGE_OFFSET}; {args.fields} fields x {args.grid} x {args.grid} samples of the ground plan")
    print(f"{'gain':>5} {'largest':>8} {'median':>7} {'bound':>6} {'entry':>6} {'table':>6}")
    table = dict(scene.RIDGE_MAXIMA)
    entries = []
    for text in args.gains.split(","):
        gain = float(text)
        values = sample(gain, args.grid, args.fields)
        if not values:
            raise SystemExit(f"no samples read from POV-Ray for gain {gain}")
        largest = max(values)
        entry = round(largest * 1.05, 2)
        entries.append((gain, entry))
        print(f"{gain:5.2f} {largest:8.3f} {statistics.median(values):7.3f} "
              f"{scene.ridge_bound(gain, scene.RIDGE_H, scene.OCTAVES):6.3f} {entry:6.2f} "
              f"{table.get(gain, float('nan')):6.2f}")
    print("RIDGE_MAXIMA = (" + ", ".join(f"({g}, {m:.2f})" for g, m in entries) + ")")


if __name__ == "__main__":
    main()
