"""Is the relief more than a strip on the horizon? How much of each picture the terrain above eye level takes.

Held-out genomes: for each of ``--profile`` (comma-separated; default landscape, then
experiment1 as the baseline) the first ``--count`` random genomes of ``--seed`` (default:
16 of seed 2000), each checkout (``--tree LABEL=PATH``) writing their scenes with its own
library, templates and profiles, as bench/scene_cost.py does.

The figure, from the render's own geometry: each scene is rendered without its sky, air
and clouds (the sky_sphere and the fog declared away, the cloud layers off) with an alpha
channel (+UA) at ``--size`` (160x120, no anti-aliasing), so a pixel is opaque exactly
where its camera ray meets the terrain or the water. Eye level is worked out from the
camera (its pitch and field of view, as the scene's values give them) for every pixel:
the rays that climb. Per picture:

* skyline: per column, the opaque pixels whose ray climbs (the terrain above the camera:
  the water and the lowland lie below it), as a share of the picture's height; the
  median over the columns. A strip on the horizon is a few per cent;
* relief area: the share of the whole picture that is terrain above eye level;
* sky: the share of the whole picture that is transparent (sky, air and clouds). A picture
  under ``--wall`` (15 %) of sky is a wall of terrain in front of the camera, not a view.

Prints per genome each checkout's skyline and area, then per profile and checkout the
median, the quartiles and the range of the skyline, the share of pictures whose skyline
stands at least ``--strip`` (10 %) of the picture's height above eye level, the
median area, the least sky and the pictures that are walls; the load average at the start and the end.

Usage: python bench/look_framing.py --tree main=/work/main --tree new=. [--profile landscape,experiment1]
       [--count 16] [--seed 2000] [--size 160x120] [--strip 0.10] [--wall 0.15] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import numpy.typing as npt

#: Run in a checkout's library (PYTHONPATH): write each genome's sky-less scene and its camera.
WRITE_MASKS = """
import json, os, sys
from pathlib import Path
import terravolve.core.paths as paths
own = {"terravolve.templates": "templates", "terravolve.profiles": "genomes/profiles"}
tree, shipped = Path(os.environ["TERRAVOLVE_BENCH_TREE"]), paths._shipped
paths._shipped = lambda package: tree / own[package] if package in own else shipped(package)
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.render import job, scene
profile, count, seed, folder = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), Path(sys.argv[4])
(folder / "render.ini").write_text(job.render_ini(), encoding="utf-8")
cameras = {}
for genome in random_genomes(load_profile(profile), 0, count, seed=seed):
    values = scene.scene_values(genome, "draft")
    values["clouds"] = False
    text = scene.render_template(scene.TEMPLATE_NAME, values)
    # no sky and no air: a ray that meets nothing leaves the pixel transparent
    for head, name in (("sky_sphere {", "NoSky"), ("\\nfog {", "NoFog")):
        if text.count(head) != 1:
            raise SystemExit(f"{genome.id}: expected one {head.strip()!r} in the scene")
        text = text.replace(head, head.replace(head.strip(), f"#declare {name} = {head.strip()}"))
    (folder / f"{genome.id}.pov").write_text(text, encoding="utf-8")
    cameras[genome.id] = [float(values["camera_pitch"]), float(values["camera_angle"])]
print(json.dumps(cameras))
"""


def write_masks(tree: str, folder: Path, profile: str, count: int, seed: int) -> dict[str, list[float]]:
    """Have the checkout at ``tree`` write its sky-less scenes into ``folder``: each genome's pitch and angle."""
    folder.mkdir(parents=True)
    env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve() / "pipeline"), TERRAVOLVE_BENCH_TREE=str(Path(tree).resolve()))
    out = subprocess.run([sys.executable, "-c", WRITE_MASKS, profile, str(count), str(seed), str(folder.resolve())],
                         env=env, cwd=folder, check=True, capture_output=True, text=True)
    cameras: dict[str, list[float]] = json.loads(out.stdout)
    return cameras


def render_alpha(folder: Path, genome_id: str, size: tuple[int, int]) -> npt.NDArray[np.float64]:
    """The opacity (0..1) of each pixel of a sky-less scene, rows top to bottom."""
    import OpenImageIO as oiio

    with (folder / f"{genome_id}.log").open("wb") as log:
        subprocess.run(["povray", "render.ini", "-D", "+WT1", f"+W{size[0]}", f"+H{size[1]}", "-A", "+UA", "+FN8",
                        f"+I{genome_id}.pov", f"+O{genome_id}.png"],
                       cwd=folder, stdout=log, stderr=subprocess.STDOUT, check=True)
    pixels = oiio.ImageBuf(str(folder / f"{genome_id}.png")).get_pixels(oiio.FLOAT)
    if pixels is None or pixels.ndim != 3 or pixels.shape[2] != 4:
        raise SystemExit(f"{folder / genome_id}.png: no alpha channel")
    return np.asarray(pixels[..., 3], dtype=np.float64)


def climbing(size: tuple[int, int], pitch: float, angle: float) -> npt.NDArray[np.bool_]:
    """Which pixels' camera rays climb (above eye level), for a camera pitched down by ``pitch``
    radians with a horizontal field of view ``angle`` degrees (right = width/height x up)."""
    width, height = size
    half_w = np.tan(np.radians(angle / 2))
    half_h = half_w * height / width
    v = (1.0 - 2.0 * (np.arange(height) + 0.5) / height) * half_h  # up the picture, camera space
    # the ray (u, v, 1) turned down by the pitch climbs when v cos p - sin p > 0, whatever u is
    rows = v * np.cos(pitch) - np.sin(pitch) > 0.0
    return np.repeat(rows[:, None], width, axis=1)


def framing(alpha: npt.NDArray[np.float64], above: npt.NDArray[np.bool_]) -> tuple[float, float, float]:
    """(skyline, relief area, sky): the median column's share of the height, and the picture's
    share, of the pixels that are opaque and above eye level; the picture's share of sky."""
    relief = (alpha > 0.5) & above
    height = alpha.shape[0]
    skyline = float(np.median(relief.sum(axis=0))) / height
    return skyline, float(relief.mean()), float((alpha <= 0.5).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--profile", default="landscape,experiment1", help="comma-separated profile names")
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--seed", type=int, default=2000)
    parser.add_argument("--size", default="160x120")
    parser.add_argument("--strip", type=float, default=0.10)
    parser.add_argument("--wall", type=float, default=0.15)
    parser.add_argument("--keep", type=Path, default=None)
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    if len(size) != 2:
        raise SystemExit(f"--size {args.size}: not WIDTHxHEIGHT")
    trees = dict(item.split("=", 1) for item in args.tree)
    print("The figure: skyline = the median column's share of the picture's height that is terrain above eye "
          f"level (from the render's geometry: sky, air and clouds off, +UA); a strip on the horizon is under "
          f"{100 * args.strip:g} %; area = the picture's share of terrain above eye level; sky = the picture's "
          f"share of sky (a wall of terrain under {100 * args.wall:g} %)")
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    summary = []
    with tempfile.TemporaryDirectory(prefix="terravolve-framing-") as tmp:
        base = args.keep if args.keep is not None else Path(tmp)
        for profile in args.profile.split(","):
            print(f"{profile} genomes of seed {args.seed}, {size[0]}x{size[1]}")
            cameras = {label: write_masks(tree, base / profile / label, profile, args.count, args.seed)
                       for label, tree in trees.items()}
            ids = list(next(iter(cameras.values())))
            found: dict[str, dict[str, tuple[float, float, float]]] = {label: {} for label in trees}
            for genome_id in ids:
                for label in trees:
                    pitch, angle = cameras[label][genome_id]
                    alpha = render_alpha(base / profile / label, genome_id, (size[0], size[1]))
                    found[label][genome_id] = framing(alpha, climbing((size[0], size[1]), pitch, angle))
                print(f"  {genome_id}  " + "  ".join(
                    f"{label} skyline {100 * found[label][genome_id][0]:5.1f} % area {100 * found[label][genome_id][1]:5.1f} % "
                    f"sky {100 * found[label][genome_id][2]:5.1f} %"
                    for label in trees), flush=True)
            for label in trees:
                skylines = sorted(s for s, _, _ in found[label].values())
                skies = [sky for _, _, sky in found[label].values()]
                walls = [gid for gid, (_, _, sky) in found[label].items() if sky < args.wall]
                quartiles = statistics.quantiles(skylines, n=4) if len(skylines) > 1 else skylines * 3
                over = sum(s >= args.strip for s in skylines)
                summary.append(
                    f"{profile} {label}: skyline median {100 * statistics.median(skylines):.1f} % of the height "
                    f"(quartiles {100 * quartiles[0]:.1f}-{100 * quartiles[2]:.1f} %, range {100 * skylines[0]:.1f}-"
                    f"{100 * skylines[-1]:.1f} %); at least {100 * args.strip:g} % in {over} of {len(skylines)}; "
                    f"relief area median {100 * statistics.median(a for _, a, _ in found[label].values()):.1f} %; "
                    f"sky median {100 * statistics.median(skies):.1f} %, least {100 * min(skies):.1f} %; walls "
                    f"(sky under {100 * args.wall:g} %) {len(walls)} of {len(skies)}{': ' if walls else ''}"
                    f"{' '.join(walls)}")
    for line in summary:
        print(line)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
