"""Scene cost: POV-Ray's CPU-seconds (or callgrind's instruction count) for the same genomes in several checkouts.

Each ``--tree LABEL=PATH[@QUALITY]`` is a checkout of Terravolve (say a worktree
at an older commit, one at main and this one); its own library and templates write the scenes
of the same seeded random genomes, with its own render options for the quality
(``--quality``, or the tree's own: the same checkout twice, at draft and at final,
gives the final's cost over the draft's). ``--tree-profile LABEL=PROFILE`` has one tree
write another profile's genomes (a landscape draft against an experiment1 draft of an
older checkout, in one run): its median and total then compare with the first tree's, not genome
by genome, and ``--compare`` compares the pictures of the trees of one profile.
Then every genome is rendered once per tree and round, the trees alternating (their
order reversed every other time, so a load that drifts favours none), one
single-threaded POV-Ray at a time, no sandbox (it measures POV-Ray alone). A
frame's cost is what POV-Ray's log says it spent (CPU-seconds of parse,
bounding and trace), the least of ``--repeat`` rounds (on a shared machine other
work still slows a frame's CPU down: caches, a busy host, so the CPU-seconds of one
scene vary by a third from run to run under load), or with ``--callgrind``
valgrind's instruction count, which does not vary from run to run.

Prints per genome each tree's cost, then per tree the median and total and,
against the first tree, the median of the per-genome ratios and the ratio of
the totals (and the same of POV-Ray's "Function VM calls", the function evaluations, most of
them the terrain's search: a count the load does not move, the slope maps left out);
the load average at the start and the end. With ``--compare LABEL``
it also prints how much each tree's pictures differ from that tree's: the mean
absolute sRGB difference per pixel (0..255), median and worst over the genomes
(a Radiance HDR picture goes through this checkout's tone curve first).

Usage: python bench/scene_cost.py --tree old=/work/wt-old --tree new=. [--profile experiment1]
       [--count 8] [--seed 1] [--size 320x240] [--quality draft] [--repeat N] [--callgrind]
       [--compare LABEL] [--keep DIR] [--tree-profile LABEL=PROFILE]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from povray_log import cpu_seconds, vm_calls
from terravolve.core.images import read_linear_rgb, read_rgb8
from terravolve.render.tone import tone_map

#: Run inside each tree (its own package on PYTHONPATH): write the scenes and the ini,
#: print the genome ids and the quality's POV-Ray options.
WRITE_SCENES = """
import json, os, sys
from pathlib import Path
import terravolve.core.paths as paths
# the tree's own templates and profiles (an editable install maps them to its own checkout's)
own = {"terravolve.templates": "templates", "terravolve.profiles": "genomes/profiles"}
tree, shipped = Path(os.environ["TERRAVOLVE_BENCH_TREE"]), paths._shipped
paths._shipped = lambda package: tree / own[package] if package in own else shipped(package)
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.render import job, scene
profile, count, seed, quality, folder = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], Path(sys.argv[5])
preset = scene.PRESETS[quality]
options = ["-A"] if preset.antialias is None else [f"+A{preset.antialias}", f"+R{preset.aa_depth}", "+AM2", "-J"]
ids = []
genomes = random_genomes(load_profile(profile), 0, count if len(sys.argv) < 7 else 20 * count, seed=seed)
if len(sys.argv) >= 7:  # only genomes whose sun is below this elevation (degrees), the first count of them
    genomes = [g for g in genomes if g.values["sun_elevation"] < float(sys.argv[6])][:count]
extra = {}
(folder / "render.ini").write_text(job.render_ini(), encoding="utf-8")
for genome in genomes:
    measured = None
    if os.environ.get("TERRAVOLVE_BENCH_SLOPES"):  # the tree's own slope maps, as its render measures them
        import re, subprocess
        from terravolve.render import slopes
        if slopes.measured(genome):
            stem = f"{genome.id}-slopes"
            values = scene.scene_values(genome, quality)
            (folder / f"{stem}.pov").write_text(slopes.slopes_text(values), encoding="utf-8")
            # the map's size (a narrower lens's map is narrower, in trees that have map_size)
            size = slopes.map_size(values) if hasattr(slopes, "map_size") else slopes.MAP_SIZE
            with (folder / f"{stem}.log").open("wb") as log:
                subprocess.run(["povray", "render.ini", "-D", "+WT1", f"+W{size[0]}", f"+H{size[1]}",
                                "-A", "+FN16", "File_Gamma=1.0", "Grayscale_Output=on", f"+I{stem}.pov", f"+O{stem}.png"],
                               cwd=folder, stdout=log, stderr=subprocess.STDOUT, check=True)
            text = (folder / f"{stem}.log").read_text(encoding="utf-8", errors="replace")
            extra[genome.id] = sum(float(v) for v in re.findall(r"with\s+([0-9.]+)\s+CPU-seconds total", text))
            measured = slopes.measure_map(folder / f"{stem}.png")
    text = scene.scene_text(genome, quality) if measured is None else scene.scene_text(genome, quality, measured)
    (folder / f"{genome.id}.pov").write_text(text, encoding="utf-8")
    ids.append(genome.id)
suns = [[g.values["sun_elevation"], g.values["sun_heading"]] for g in genomes]
print(json.dumps({"ids": ids, "options": options, "extra": extra, "suns": suns}))
"""

_INSTRUCTIONS = re.compile(r"^summary:\s+(\d+)", re.MULTILINE)


def write_scenes(tree: str, folder: Path, args: argparse.Namespace, sun_below: float | None = None,
                 profile: str | None = None, slopes: bool = False) -> dict[str, Any]:
    """Have the checkout ``PATH[@QUALITY]`` write its scenes into ``folder``: the ids and POV-Ray options.

    With ``sun_below``, the first ``args.count`` genomes of the seed whose sun is lower than that.
    """
    path, _, quality = tree.partition("@")
    folder.mkdir(parents=True)
    env = dict(os.environ, PYTHONPATH=str(Path(path).resolve() / "pipeline"), TERRAVOLVE_BENCH_TREE=str(Path(path).resolve()))
    if slopes:
        env["TERRAVOLVE_BENCH_SLOPES"] = "1"
    extra = [] if sun_below is None else [str(sun_below)]
    # in the new, empty folder: a profile's name is looked up in the working folder's genomes/profiles
    # first (run from a checkout, every tree got that checkout's profiles)
    out = subprocess.run([sys.executable, "-c", WRITE_SCENES, profile or args.profile, str(args.count), str(args.seed),
                          quality or args.quality, str(folder.resolve()), *extra],
                         env=env, cwd=folder, check=True, capture_output=True, text=True)
    result: dict[str, Any] = json.loads(out.stdout)
    return result


def render(folder: Path, genome_id: str, options: list[str], size: tuple[int, int], callgrind: bool) -> float:
    """One frame's POV-Ray CPU-seconds, or its instruction count under callgrind."""
    log = folder / f"{genome_id}.log"
    command = ["povray", "render.ini", "-D", "+WT1", f"+W{size[0]}", f"+H{size[1]}",
               f"+I{genome_id}.pov", f"+O{genome_id}.out", *options]
    profile = folder / f"{genome_id}.callgrind"
    if callgrind:
        command = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile.name}", *command]
    with log.open("wb") as stream:
        subprocess.run(command, cwd=folder, stdout=stream, stderr=subprocess.STDOUT, check=True)
    if callgrind:
        match = _INSTRUCTIONS.search(profile.read_text(encoding="utf-8", errors="replace"))
        if match is None:
            raise SystemExit(f"no instruction count in {profile}")
        return float(match[1])
    return cpu_seconds(log)


def picture(folder: Path, genome_id: str) -> npt.NDArray[np.int16]:
    """A frame's 8-bit sRGB pixels: POV-Ray's PNG, or its Radiance HDR through the tone curve."""
    output = next(folder.glob(f"{genome_id}.out*"))
    with output.open("rb") as stream:
        radiance = stream.read(2) == b"#?"
    pixels = tone_map(read_linear_rgb(output)) if radiance else read_rgb8(output)
    return pixels.astype(np.int16)


def compare(base: Path, trees: list[str], reference: str, ids: list[str]) -> None:
    """Mean |sRGB difference| of each tree's pictures against the reference tree's."""
    for label in trees:
        if label == reference:
            continue
        diffs = {i: float(np.abs(picture(base / label, i) - picture(base / reference, i)).mean()) for i in ids}
        worst = max(diffs, key=diffs.__getitem__)
        print(f"{label:>8}: mean |sRGB diff| against {reference}: median {statistics.median(diffs.values()):.2f}, "
              f"worst {diffs[worst]:.2f} ({worst})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH[@QUALITY]")
    parser.add_argument("--profile", default="experiment1")
    parser.add_argument("--count", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--quality", default="draft")
    parser.add_argument("--repeat", type=int, default=1, help="rounds; each frame's least CPU-seconds counts")
    parser.add_argument("--callgrind", action="store_true", help="count instructions with valgrind instead")
    parser.add_argument("--compare", metavar="LABEL", help="compare every tree's pictures with this tree's")
    parser.add_argument("--keep", type=Path, default=None, help="keep the scenes, logs and pictures here")
    parser.add_argument("--tree-profile", action="append", default=[], metavar="LABEL=PROFILE",
                        help="this tree writes this profile's genomes instead of --profile's")
    parser.add_argument("--slopes", action="append", default=[], metavar="LABEL",
                        help="this tree measures each genome's slope map first (render/slopes.py) and bounds "
                             "its scene by it; the map's CPU-seconds count in each frame's cost")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    size = (width, height)
    trees = dict(item.split("=", 1) for item in args.tree)
    profiles = {label: args.profile for label in trees} | dict(item.split("=", 1) for item in args.tree_profile)
    unit = "instructions" if args.callgrind else "CPU-s"
    print(f"{args.count} {'/'.join(dict.fromkeys(profiles.values()))} genomes (seed {args.seed}), {size[0]}x{size[1]} {args.quality}, {unit}; "
          f"load average {os.getloadavg()[0]:.2f} at the start")
    with tempfile.TemporaryDirectory(prefix="terravolve-cost-") as tmp:
        base = args.keep if args.keep is not None else Path(tmp)
        plans = {label: write_scenes(tree, base / label, args, profile=profiles[label], slopes=label in args.slopes)
                 for label, tree in trees.items()}
        for label in args.slopes:
            maps = plans[label]["extra"].values()
            if maps:
                print(f"{label:>8}: slope maps, CPU-s each: median {statistics.median(maps):.3f}, "
                      f"max {max(maps):.3f} ({len(maps)} maps; counted in its frames)")
        ids = next(iter(plans.values()))["ids"]
        if any(plan["ids"] != ids for plan in plans.values()):
            raise SystemExit("the trees made different genomes")
        cost: dict[str, dict[str, float]] = {label: {} for label in trees}
        calls: dict[str, dict[str, int]] = {label: {} for label in trees}
        rounds = 1 if args.callgrind else max(1, args.repeat)
        for n, genome_id in enumerate(ids):
            for r in range(rounds):
                order = list(trees) if (n + r) % 2 == 0 else list(reversed(trees))
                for label in order:
                    value = render(base / label, genome_id, plans[label]["options"], size, args.callgrind)
                    if not args.callgrind:
                        value += plans[label].get("extra", {}).get(genome_id, 0.0)
                    cost[label][genome_id] = min(value, cost[label].get(genome_id, value))
                    counted = None if args.callgrind else vm_calls(base / label / f"{genome_id}.log")
                    if counted is not None:
                        calls[label][genome_id] = counted
            print(f"  {genome_id}  " + "  ".join(f"{label} {cost[label][genome_id]:.4g}" for label in trees),
                  flush=True)
        if args.compare:
            compare(base, [label for label in trees if profiles[label] == profiles[args.compare]], args.compare, ids)
    first = next(iter(trees))
    for label in trees:
        values = [cost[label][i] for i in ids]
        line = f"{label:>8}: median {statistics.median(values):.4g}, total {sum(values):.4g}"
        if label != first and profiles[label] != profiles[first]:
            line += (f"; /{first}: ratio of the medians {statistics.median(values) / statistics.median(cost[first].values()):.3f}, "
                     f"total ratio {sum(values) / sum(cost[first].values()):.3f}")
        elif label != first:
            ratios = [cost[label][i] / cost[first][i] for i in ids]
            line += (f"; /{first}: median ratio {statistics.median(ratios):.3f}, "
                     f"total ratio {sum(values) / sum(cost[first].values()):.3f}")
            if all(i in calls[label] and i in calls[first] for i in ids):
                vm = [calls[label][i] / calls[first][i] for i in ids]
                line += (f"; function calls /{first}: median ratio {statistics.median(vm):.3f}, total ratio "
                         f"{sum(calls[label][i] for i in ids) / sum(calls[first][i] for i in ids):.3f}")
        print(line)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
