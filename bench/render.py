"""Render benchmark: seconds per draft frame, and parallel throughput against one POV-Ray at a time.

For a fixed set of 16 experiment1 genomes (seed 1) at 320x240 draft, it
renders three ways, each from a cold cache in a fresh folder:

* serial:   one POV-Ray at a time, one thread (+WT1): seconds per frame;
* parallel: the default mode, single-threaded POV-Rays, one per core plus one (loky);
* threaded: one POV-Ray at a time with +WT<cores>.

and prints the median frame time and the throughput ratio parallel/threaded;
then the serial mode again at 48x36, where a frame is mostly fixed cost
(parsing, and POV-Ray's front end idling: see bench/frames.py).

Usage: python bench/render.py [--count 16] [--size 320x240] [--repeat N] [--skip-serial]

With --repeat N each mode runs N times and the fastest run counts (other
work on the machine only ever slows a run down).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from terravolve.genome import random_genomes
from terravolve.paths import Layout
from terravolve.profile import load_profile
from terravolve.render.generation import cores as count_cores, default_jobs, plan_jobs, run_jobs
from terravolve.render.job import RenderRecord

from povray_log import cpu_seconds


TINY = (48, 36)


def timed_run(genomes: list, size: tuple[int, int], n_jobs: int, threads: int
              ) -> tuple[float, list[float], list[float]]:
    """Wall seconds for the whole set, each frame's seconds, and each frame's POV-Ray CPU-seconds."""
    cpu: list[float] = []

    def on_record(record: RenderRecord) -> None:
        cpu.append(cpu_seconds(record.log))

    with tempfile.TemporaryDirectory(prefix="terravolve-bench-") as folder:
        jobs = plan_jobs(Layout(Path(folder)), genomes, size, "draft", threads=threads)
        start = time.monotonic()
        summary = run_jobs(jobs, n_jobs=n_jobs, progress=False, on_record=on_record)
        wall = time.monotonic() - start
    if summary.failed:
        raise SystemExit(f"renders failed: {summary.failed}")
    return wall, [r.seconds for r in summary.records], cpu


def best_run(repeat: int, genomes: list, size: tuple[int, int], n_jobs: int, threads: int
             ) -> tuple[float, list[float], list[float]]:
    return min((timed_run(genomes, size, n_jobs, threads) for _ in range(max(1, repeat))),
               key=lambda run: run[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--repeat", type=int, default=1, help="runs per mode; the fastest counts")
    parser.add_argument("--skip-serial", action="store_true", help="skip the one-core frame timing")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    size = (width, height)
    genomes = random_genomes(load_profile("experiment1"), 0, args.count, seed=1)
    cores = count_cores()
    workers = default_jobs()
    print(f"{args.count} experiment1 genomes (seed 1), {width}x{height} draft, {cores} cores")

    if not args.skip_serial:
        wall, frames, cpu = best_run(args.repeat, genomes, size, n_jobs=1, threads=1)
        print(f"serial   (+WT1, one at a time):   {wall:6.1f} s, median frame {statistics.median(frames):.2f} s, "
              f"min {min(frames):.2f} s, max {max(frames):.2f} s; "
              f"POV-Ray CPU per frame: median {statistics.median(cpu):.2f} s")
    parallel, frames, cpu = best_run(args.repeat, genomes, size, n_jobs=workers, threads=1)
    print(f"parallel ({workers} x +WT1, default):     {parallel:6.1f} s, {args.count / parallel:.2f} frames/s, "
          f"median frame {statistics.median(frames):.2f} s; "
          f"POV-Ray CPU in all {sum(cpu):.1f} s ({sum(cpu) / parallel:.2f} cores busy)")
    threaded, _, _ = best_run(args.repeat, genomes, size, n_jobs=1, threads=cores)
    print(f"threaded (1 x +WT{cores}, one at a time): {threaded:6.1f} s, {args.count / threaded:.2f} frames/s")
    print(f"throughput ratio parallel / threaded: {threaded / parallel:.2f}")
    if not args.skip_serial:
        _, frames, cpu = best_run(args.repeat, genomes, TINY, n_jobs=1, threads=1)
        print(f"tiny     ({TINY[0]}x{TINY[1]}, one at a time):   median frame {statistics.median(frames):.2f} s, "
              f"POV-Ray CPU per frame: median {statistics.median(cpu):.2f} s")
        tiny, _, cpu = best_run(args.repeat, genomes, TINY, n_jobs=workers, threads=1)
        print(f"tiny     ({TINY[0]}x{TINY[1]}, {workers} at a time):   {tiny:6.1f} s, "
              f"{cores * tiny / args.count:.2f} core-seconds per frame (the front end's idle waits "
              f"of one POV-Ray overlap another's work)")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
