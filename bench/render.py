"""Render benchmark: seconds per draft frame, and parallel throughput against one POV-Ray at a time.

For a fixed set of 16 experiment1 genomes (seed 1) at 320x240 draft, it
renders three ways, each from a cold cache in a fresh folder:

* serial:   one POV-Ray at a time, one thread (+WT1): seconds per frame;
* parallel: the default mode, single-threaded POV-Rays, one per core plus two (loky);
* threaded: one POV-Ray at a time with +WT<cores>.

and prints the median frame time and the throughput ratio parallel/threaded;
then 48x36 frames, where a frame is mostly fixed cost (parsing, and POV-Ray's
front end idling: see bench/frames.py), one at a time and in parallel, each
two ways: the render stage's route (pictures this small render in batches, one
POV-Ray per batch: terravolve.render.batch) and, as the baseline measured in
the same run, one POV-Ray per picture. A frame's seconds are the set's wall
seconds over its frames; its CPU-seconds are what POV-Ray's log says.

With --sizes W1xH1,W2xH2,... only the two routes are compared, at each size
(how terravolve.render.batch's threshold was chosen).

Usage: python bench/render.py [--count 16] [--size 320x240] [--repeat N] [--skip-serial]
                              [--sizes 48x36,80x60,160x120,320x240 [--jobs 1,4]]

With --repeat N each mode runs N times and the fastest run counts (other
work on the machine only ever slows a run down); parallel and threaded
alternate, round by round, and the median of the rounds' ratios is printed too.

With --tree LABEL=PATH (twice or more) only parallel and threaded are timed,
for each checkout of Terravolve with its own library, scene and default number
of workers (say a worktree at the commit before a change, and this one), all
alternating round by round: the ratio depends on the machine (how well POV-Ray's
threads share its cores), so a ratio is compared with another measured in the
same run, never with one from another day.

Usage: python bench/render.py --tree old=/work/wt-old --tree main=. [--count 16] [--size 320x240] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from povray_log import cpu_seconds
from terravolve.core.paths import Layout
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile
from terravolve.render.batch import BATCH_MAX_PIXELS
from terravolve.render.generation import cores as count_cores
from terravolve.render.generation import default_jobs, plan_jobs, run_jobs
from terravolve.render.job import RenderRecord

TINY = (48, 36)

#: Run inside a checkout (its own package first on PYTHONPATH, this folder after it):
#: one set of renders with that checkout's own library, printed as JSON.
TREE_RUN = """
import json, sys, tempfile, time
from pathlib import Path
from terravolve.model.genome import Genome, random_genomes
from terravolve.core.paths import Layout
from terravolve.model.profile import load_profile
from terravolve.render.generation import default_jobs, plan_jobs, run_jobs
from povray_log import cpu_seconds
count, width, height, parallel = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "parallel"
genomes = random_genomes(load_profile("experiment1"), 0, count, seed=1)
n_jobs, threads = (default_jobs(), 1) if parallel else (1, len(__import__("os").sched_getaffinity(0)))
cpu = []
with tempfile.TemporaryDirectory(prefix="terravolve-bench-") as folder:
    jobs = plan_jobs(Layout(Path(folder)), genomes, (width, height), "draft", threads=threads)
    start = time.monotonic()
    summary = run_jobs(jobs, n_jobs=n_jobs, progress=False, on_record=lambda r: cpu.append(cpu_seconds(r.log)))
    wall = time.monotonic() - start
failed = [r.id for r in summary.records if not r.ok]
print(json.dumps({"wall": wall, "cpu": sum(cpu), "workers": n_jobs, "failed": failed}))
"""


def tree_run(tree: str, count: int, size: tuple[int, int], mode: str) -> dict[str, Any]:
    """One set of renders (``mode``: parallel or threaded) by the checkout at ``tree``."""
    here = Path(__file__).resolve().parent
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(tree).resolve() / "pipeline"), str(here)]))
    done = subprocess.run([sys.executable, "-c", TREE_RUN, str(count), str(size[0]), str(size[1]), mode],
                          env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{tree}: {done.stderr.strip().splitlines()[-1] if done.stderr.strip() else done.returncode}")
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    if result["failed"]:
        raise SystemExit(f"{tree}: renders failed: {result['failed']}")
    return result


def compare_trees(trees: dict[str, str], count: int, size: tuple[int, int], repeat: int) -> None:
    """Parallel and threaded for each checkout, all alternating; per checkout the best of
    each, the cores busy, and the ratio (best against best, and the median of the rounds')."""
    runs: dict[tuple[str, str], list[dict[str, Any]]] = {(label, mode): [] for label in trees
                                              for mode in ("parallel", "threaded")}
    order = list(runs)
    for index in range(max(1, repeat)):
        for key in order if index % 2 == 0 else list(reversed(order)):
            runs[key].append(tree_run(trees[key[0]], count, size, key[1]))
            print(f"  round {index + 1}: {key[0]} {key[1]} {runs[key][-1]['wall']:.1f} s", flush=True)
    for label in trees:
        parallel, threaded = runs[(label, "parallel")], runs[(label, "threaded")]
        best = min(parallel, key=lambda run: run["wall"])
        ratios = [t["wall"] / p["wall"] for p, t in zip(parallel, threaded, strict=True)]
        print(f"{label}: parallel ({best['workers']} x +WT1) {best['wall']:.1f} s "
              f"({best['cpu'] / best['wall']:.2f} cores busy), threaded {min(t['wall'] for t in threaded):.1f} s; "
              f"ratio {min(t['wall'] for t in threaded) / best['wall']:.2f} (best against best; "
              f"median of the rounds' {statistics.median(ratios):.2f})")


def timed_run(genomes: list[Genome], size: tuple[int, int], n_jobs: int, threads: int,
              batch_pixels: int = BATCH_MAX_PIXELS) -> tuple[float, list[float], list[float]]:
    """Wall seconds for the whole set, each frame's seconds, and each frame's POV-Ray CPU-seconds."""
    cpu: list[float] = []

    def on_record(record: RenderRecord) -> None:
        cpu.append(cpu_seconds(record.log))

    with tempfile.TemporaryDirectory(prefix="terravolve-bench-") as folder:
        jobs = plan_jobs(Layout(Path(folder)), genomes, size=size, quality="draft", threads=threads)
        start = time.monotonic()
        summary = run_jobs(jobs, n_jobs=n_jobs, progress=False, on_record=on_record, batch_pixels=batch_pixels)
        wall = time.monotonic() - start
    if summary.failed:
        raise SystemExit(f"renders failed: {summary.failed}")
    return wall, [r.seconds for r in summary.records], cpu


def best_run(repeat: int, genomes: list[Genome], size: tuple[int, int], n_jobs: int, threads: int,
             batch_pixels: int = BATCH_MAX_PIXELS) -> tuple[float, list[float], list[float]]:
    return min((timed_run(genomes, size, n_jobs, threads, batch_pixels) for _ in range(max(1, repeat))),
               key=lambda run: run[0])


def compare_routes(repeat: int, genomes: list[Genome], size: tuple[int, int], n_jobs: int) -> None:
    """One line: a frame's wall and CPU seconds in batches and with one POV-Ray per picture,
    whichever the render stage takes at this size (the first line of the pair is its route)."""
    count = len(genomes)
    pixels = size[0] * size[1]
    # the two alternate, so that a change in the machine's load falls on both
    runs = [(timed_run(genomes, size, n_jobs, 1, batch_pixels=pixels), timed_run(genomes, size, n_jobs, 1, 0))
            for _ in range(max(1, repeat))]
    wall, _, cpu = min((batched for batched, _ in runs), key=lambda run: run[0])
    alone, _, alone_cpu = min((separate for _, separate in runs), key=lambda run: run[0])
    route = "batches" if pixels <= BATCH_MAX_PIXELS else "one per picture"
    print(f"{size[0]}x{size[1]}, {n_jobs} at a time (render stage: {route}): batches {wall / count:.2f} s "
          f"per frame (CPU {statistics.median(cpu):.2f} s); one POV-Ray per picture {alone / count:.2f} s "
          f"per frame (CPU {statistics.median(alone_cpu):.2f} s); batches {alone / wall:.2f}x faster")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--repeat", type=int, default=1, help="runs per mode; the fastest counts")
    parser.add_argument("--skip-serial", action="store_true", help="skip the one-core frame timing")
    parser.add_argument("--sizes", help="only compare batched and per-picture renders at these sizes")
    parser.add_argument("--jobs", help="with --sizes: POV-Rays at once, e.g. 1,4 "
                                       "(default: 1 and the render stage's default)")
    parser.add_argument("--tree", action="append", metavar="LABEL=PATH",
                        help="only parallel against threaded, for each of these checkouts, alternating")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    size = (width, height)
    genomes = random_genomes(load_profile("experiment1"), 0, args.count, seed=1)
    cores = count_cores()
    workers = default_jobs()
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    if args.tree:
        print(f"{args.count} experiment1 genomes (seed 1), {width}x{height} draft, {cores} cores, "
              f"{args.repeat} rounds")
        compare_trees(dict(item.split("=", 1) for item in args.tree), args.count, size, args.repeat)
        print(f"load average {os.getloadavg()[0]:.2f} at the end")
        return
    if args.sizes:
        print(f"{args.count} experiment1 genomes (seed 1), draft, {cores} cores, best of {args.repeat}; "
              f"pictures of at most {BATCH_MAX_PIXELS} pixels render in batches")
        for text in args.sizes.split(","):
            w, h = (int(v) for v in text.split("x"))
            for n_jobs in ([int(v) for v in args.jobs.split(",")] if args.jobs else (1, workers)):
                compare_routes(args.repeat, genomes, (w, h), n_jobs)
        print(f"load average {os.getloadavg()[0]:.2f} at the end")
        return
    print(f"{args.count} experiment1 genomes (seed 1), {width}x{height} draft, {cores} cores")

    if not args.skip_serial:
        wall, frames, cpu = best_run(args.repeat, genomes, size, n_jobs=1, threads=1)
        print(f"serial   (+WT1, one at a time):   {wall:6.1f} s, median frame {statistics.median(frames):.2f} s, "
              f"min {min(frames):.2f} s, max {max(frames):.2f} s; "
              f"POV-Ray CPU per frame: median {statistics.median(cpu):.2f} s")
    # parallel and threaded alternate (their order swapped every round), so that a drift in
    # the machine's speed falls on both; each round's ratio is also kept
    rounds = []
    for index in range(max(1, args.repeat)):
        modes = [(workers, 1), (1, cores)] if index % 2 == 0 else [(1, cores), (workers, 1)]
        runs = {mode: timed_run(genomes, size, n_jobs=mode[0], threads=mode[1]) for mode in modes}
        rounds.append((runs[(workers, 1)], runs[(1, cores)]))
    parallel, frames, cpu = min((p for p, _ in rounds), key=lambda run: run[0])
    threaded = min(t[0] for _, t in rounds)
    print(f"parallel ({workers} x +WT1, default):     {parallel:6.1f} s, {args.count / parallel:.2f} frames/s, "
          f"median frame {statistics.median(frames):.2f} s; "
          f"POV-Ray CPU in all {sum(cpu):.1f} s ({sum(cpu) / parallel:.2f} cores busy)")
    print(f"threaded (1 x +WT{cores}, one at a time): {threaded:6.1f} s, {args.count / threaded:.2f} frames/s")
    print(f"throughput ratio parallel / threaded: {threaded / parallel:.2f} (best against best; "
          f"median of the rounds' ratios {statistics.median(t[0] / p[0] for p, t in rounds):.2f})")
    if not args.skip_serial:
        # a 48x36 frame: what the render stage does (batches), beside one POV-Ray per picture
        compare_routes(args.repeat, genomes, TINY, 1)
        compare_routes(args.repeat, genomes, TINY, workers)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
