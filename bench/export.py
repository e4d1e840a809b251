"""Export benchmark: one large picture by one POV-Ray on every core (+WT), or split into bands.

For one genome (--id of the run given with --run, by default the best of its last
generation, or the first random experiment1 genome of seed 1), it renders the same final scene

* threaded: one POV-Ray with +WT<cores> (what ``terravolve export`` did before it cut bands);
* bands:    the picture cut into N horizontal bands (+SR/+ER), one single-threaded
            POV-Ray per band, --workers at a time (default: the render stage's default,
            one per core plus two, as ``terravolve export`` runs them), the bands' rows
            then joined;

each --repeat times, alternating, and prints the best and the median wall seconds of
each, the children's CPU seconds (the bands parse the scene once per band), and the
load average before and after. POV-Ray runs unsandboxed here (the sandbox costs
10-20 ms a render: bench/sandbox.py).

Usage: python bench/export.py [--run DIR [--id ID]] [--size 480x270] [--repeat 3] [--bands 2,4,8] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.genome_xml import read_genome
from terravolve.model.profile import load_profile
from terravolve.render.generation import cores as count_cores
from terravolve.render.generation import default_jobs
from terravolve.render.job import RenderJob, povray_command, write_settings
from terravolve.render.scene import scene_text
from terravolve.score.scores import read_scores


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _load() -> str:
    return Path("/proc/loadavg").read_text().strip()


def _run(command: list[str], folder: Path, job: RenderJob) -> None:
    env = {"PATH": os.environ["PATH"], "HOME": str(job.settings_dir / "home"),
           "POVINI": str(job.settings_dir / "povray.ini")}
    result = subprocess.run(command, cwd=folder, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    if result.returncode != 0:
        raise SystemExit(f"POV-Ray failed: {result.stderr[-400:]}")


def threaded(job: RenderJob, folder: Path, threads: int) -> float:
    start = time.monotonic()
    command = povray_command(RenderJob(**{**job.__dict__, "threads": threads}), folder / "whole.hdr")
    _run(command, folder, job)
    return time.monotonic() - start


def banded(job: RenderJob, folder: Path, bands: int, workers: int) -> float:
    """The picture in ``bands`` bands of rows, ``workers`` POV-Rays at a time, then joined."""
    from terravolve.core.images import read_linear_rgb

    height = job.size[1]
    edges = np.linspace(0, height, bands + 1).round().astype(int)
    start = time.monotonic()

    def one(index: int) -> Path:
        out = folder / f"band-{index}.hdr"
        command = povray_command(job, out) + [f"+SR{edges[index] + 1}", f"+ER{edges[index + 1]}"]
        _run(command, folder, job)
        return out

    with ThreadPoolExecutor(workers) as pool:
        outputs = list(pool.map(one, range(bands)))
    rows = []
    for index, out in enumerate(outputs):
        pixels = read_linear_rgb(out)
        # POV-Ray writes only the band's rows (or, in some builds, the whole height)
        rows.append(pixels if len(pixels) == edges[index + 1] - edges[index]
                    else pixels[edges[index]:edges[index + 1]])
    joined = np.concatenate(rows)
    assert joined.shape[0] == height, joined.shape
    return time.monotonic() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, default=None, help="a run folder")
    parser.add_argument("--id", help="a genome of the run (default: the best of its last generation)")
    parser.add_argument("--size", default="480x270")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--bands", default="2,4,8")
    parser.add_argument("--workers", type=int, default=None, help="bands at a time (default: the render stage's)")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    if args.run is not None:
        run = Layout(args.run)
        table = read_scores(run, run.latest_generation())
        gid = args.id or (table.ranked_ids()[0] if table is not None else None)
        if gid is None:
            raise SystemExit(f"{args.run}: its last generation has no scores: give --id")
        genome = read_genome(run.genome_file(gid))
    else:
        genome = random_genomes(load_profile("experiment1"), 0, 1, 1)[0]
    cores = count_cores()
    workers = args.workers or default_jobs()
    bands = [int(b) for b in args.bands.split(",")]
    print(f"{genome.id} at {args.size} final, {cores} cores, {args.repeat} repeats; load before: {_load()}")
    times: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="terravolve-bench-export-") as name:
        folder = Path(name)
        write_settings(folder / "povray", folder, folder)
        scene = folder / "scene.pov"
        text = scene_text(genome, "final")
        scene.write_text(text, encoding="utf-8")
        job = RenderJob(id=genome.id, scene=scene, output=folder / "out.png", log=folder / "log",
                        key_file=folder / "key", settings_dir=folder / "povray", text=text,
                        size=size, quality="final")  # type: ignore[arg-type]
        for _ in range(args.repeat):
            modes: list[tuple[str, int]] = [(f"threaded +WT{cores}", 0)]
            modes += [(f"{n} bands, {workers} at a time", n) for n in bands]
            for label, count in modes:
                before = _children_cpu()
                seconds = banded(job, folder, count, workers) if count else threaded(job, folder, cores)
                times.setdefault(label, []).append(seconds)
                cpu.setdefault(label, []).append(_children_cpu() - before)
    base = min(times[f"threaded +WT{cores}"])
    for label, values in times.items():
        print(f"{label:28s} best {min(values):7.2f} s  median {statistics.median(values):7.2f} s  "
              f"CPU {min(cpu[label]):7.2f} s  best/threaded {min(values) / base:5.2f}")
    print(f"load after: {_load()}")


if __name__ == "__main__":
    main()
