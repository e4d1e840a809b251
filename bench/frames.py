"""Fixed cost per frame: one POV-Ray per picture against one POV-Ray rendering a generation as an animation.

POV-Ray 3.7's front end idles between its stages (polling its back end with
short sleeps), so a tiny frame costs much more wall time than CPU time. This
bench renders the same draft scenes of N experiment1 genomes (seed 1) two ways,
one core, no sandbox (it measures POV-Ray alone):

* separate:  one POV-Ray process per picture, one after the other (what `render` does);
* animation: one POV-Ray process for all of them, a scene whose frame number
  (+KFI1 +KFF<N>) selects the genome (``#switch (frame_number)``), every genome's
  scene text inlined in it;
* included:  the same, each ``#case`` including the genome's own scene file (what
  the render stage's batches do: terravolve.render.batch);

and, with --parallel, the same split over the cores: separate processes, cores+1
at a time, against one animation per core and against cores+1 included batches
(the render stage's split). Prints wall seconds per frame and
CPU seconds per frame, the best of --repeat runs of each.

Usage: python bench/frames.py [--count 16] [--size 48x36] [--repeat 3] [--parallel]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.render.batch import batch_scene_text
from terravolve.render.generation import cores as count_cores
from terravolve.render.generation import plan_jobs

HEADER = '#version 3.7;\n#include "functions.inc"\n'


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def povray(scene: Path, output: Path, size: tuple[int, int], frames: int | None = None) -> None:
    command = ["povray", "-D", "+WT1", f"+W{size[0]}", f"+H{size[1]}", f"+I{scene}", f"+O{output}",
               "-GA", "Output_File_Type=H", "-A"]
    if frames is not None:
        command += ["+KFI1", f"+KFF{frames}"]
    subprocess.run(command, check=True, cwd=scene.parent, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def animation_scene(texts: list[str]) -> str:
    """One scene holding every genome's scene, the frame number choosing one."""
    parts = [HEADER, "#switch (frame_number)\n"]
    for frame, text in enumerate(texts, start=1):
        body = text.replace("#version 3.7;", "").replace('#include "functions.inc"', "")
        parts.append(f"#case ({frame})\n{body}\n#break\n")
    parts.append("#end\n")
    return "".join(parts)


def separate(folder: Path, scenes: list[Path], size: tuple[int, int], workers: int) -> None:
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda s: povray(s, s.with_suffix(".hdr"), size), scenes))


def animations(folder: Path, texts: list[str], size: tuple[int, int], workers: int) -> None:
    shares = [texts[k::workers] for k in range(workers)]
    files = []
    for k, share in enumerate(shares):
        scene = folder / f"animation-{k}.pov"
        scene.write_text(animation_scene(share), encoding="utf-8")
        files.append((scene, len(share)))
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda item: povray(item[0], item[0].with_suffix(".hdr"), size, item[1]), files))


def included(folder: Path, scenes: list[Path], size: tuple[int, int], workers: int) -> None:
    shares = [scenes[k::workers] for k in range(workers)]
    files = []
    for k, share in enumerate(shares):
        scene = folder / f"included-{k}.pov"
        scene.write_text(batch_scene_text([s.name for s in share]), encoding="utf-8")
        files.append((scene, len(share)))
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda item: povray(item[0], item[0].with_suffix(".hdr"), size, item[1]), files))


def best(repeat: int, run: object, *args: object) -> tuple[float, float]:
    """The fastest wall time of ``repeat`` runs, with that run's CPU time."""
    results = []
    for _ in range(repeat):
        cpu, start = _cpu(), time.monotonic()
        run(*args)  # type: ignore[operator]
        results.append((time.monotonic() - start, _cpu() - cpu))
    return min(results)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--size", default="48x36")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--parallel", action="store_true", help="also over every core")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    assert len(size) == 2
    genomes = random_genomes(load_profile("experiment1"), 0, args.count, seed=1)
    with tempfile.TemporaryDirectory(prefix="terravolve-frames-") as name:
        folder = Path(name)
        jobs = plan_jobs(Layout(folder), genomes, size=size, quality="draft", sandbox=False)
        scenes = []
        for job in jobs:
            scene = folder / f"{job.id}.pov"
            scene.write_text(job.text, encoding="utf-8")
            scenes.append(scene)
        texts = [job.text for job in jobs]
        n = args.count
        print(f"{n} experiment1 draft scenes (seed 1), {size[0]}x{size[1]}, best of {args.repeat}")
        wall, cpu = best(args.repeat, separate, folder, scenes, size, 1)
        print(f"separate,  one core:  {wall / n:.2f} s per frame (CPU {cpu / n:.2f} s)")
        wall_a, cpu_a = best(args.repeat, animations, folder, texts, size, 1)
        print(f"animation, one core:  {wall_a / n:.2f} s per frame (CPU {cpu_a / n:.2f} s); "
              f"{wall / wall_a:.2f}x faster")
        wall_i, cpu_i = best(args.repeat, included, folder, scenes, size, 1)
        print(f"included,  one core:  {wall_i / n:.2f} s per frame (CPU {cpu_i / n:.2f} s); "
              f"{wall / wall_i:.2f}x faster")
        if args.parallel:
            cores = count_cores()
            wall, _ = best(args.repeat, separate, folder, scenes, size, cores + 1)
            wall_a, _ = best(args.repeat, animations, folder, texts, size, cores)
            wall_i, _ = best(args.repeat, included, folder, scenes, size, cores + 1)
            print(f"separate,  {cores + 1} at a time: {wall:.2f} s; one animation per core: {wall_a:.2f} s "
                  f"({wall / wall_a:.2f}x); {cores + 1} included batches at a time: {wall_i:.2f} s "
                  f"({wall / wall_i:.2f}x)")


if __name__ == "__main__":
    main()
