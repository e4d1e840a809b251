"""Time one 16-genome generation at 160x120 draft: loky vs a local Dask cluster vs 2 shards.

Each way renders a fresh copy of the same generation on this machine (so
nothing is cached); the Dask figure includes starting and stopping its local
cluster, the shard figure two concurrent ``terravolve render --shard K/2 --jobs 1``
processes, as two Slurm array tasks would run. Prints seconds per way.

    .venv/bin/python bench/cluster.py [--repeat 2] [--jobs N]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.render.generation import default_jobs, render_generation
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings
from terravolve.run.settings import init_run

SIZE = (160, 120)
POPULATION = 16
SEED = 21
TERRAVOLVE = str(Path(sys.executable).parent / "terravolve")


def fresh_run(folder: Path, name: str) -> Layout:
    layout, _, _ = init_run(folder / name, "experiment1", POPULATION, SEED)
    return layout


def time_backend(folder: Path, name: str, backend: str, jobs: int) -> float:
    layout = fresh_run(folder, name)
    start = time.perf_counter()
    summary = render_generation(layout, 0, settings=RenderSettings(SIZE, jobs=jobs, backend=backend), progress=False)
    seconds = time.perf_counter() - start
    assert summary.count(RenderStatus.RENDERED) == POPULATION, summary.failed
    return seconds


def time_shards(folder: Path, name: str, shards: int) -> float:
    layout = fresh_run(folder, name)
    start = time.perf_counter()
    tasks = [subprocess.Popen([TERRAVOLVE, "render", "0", "--root", str(layout.root), "--shard",
                               f"{k}/{shards}", "--jobs", "1", "--size", f"{SIZE[0]}x{SIZE[1]}", "-q"])
             for k in range(1, shards + 1)]
    codes = [task.wait() for task in tasks]
    seconds = time.perf_counter() - start
    assert codes == [0] * shards and len(layout.all_pictures(0)) == POPULATION
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=default_jobs())
    args = parser.parse_args()
    print(f"{POPULATION} genomes, {SIZE[0]}x{SIZE[1]} draft, jobs={args.jobs} (shards: 2 x 1 job)")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for attempt in range(args.repeat):
            loky = time_backend(folder, f"loky-{attempt}", "loky", args.jobs)
            dask = time_backend(folder, f"dask-{attempt}", "dask", args.jobs)
            shards = time_shards(folder, f"shards-{attempt}", 2)
            dask2 = time_backend(folder, f"dask2-{attempt}", "dask", 2)
            loky2 = time_backend(folder, f"loky2-{attempt}", "loky", 2)
            print(f"run {attempt + 1}: loky {loky:6.2f} s  dask (local cluster) {dask:6.2f} s  "
                  f"2 shards {shards:6.2f} s  |  with 2 workers: loky {loky2:6.2f} s  dask {dask2:6.2f} s")


if __name__ == "__main__":
    main()
