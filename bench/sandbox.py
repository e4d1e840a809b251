"""Sandbox benchmark: what bubblewrap adds to a render.

Renders a fixed set of experiment1 genomes (seed 1) one at a time, each from a
cold cache in a fresh folder, with POV-Ray in the sandbox and without it
(``--no-sandbox``), alternating the two; the fastest of ``--repeat`` runs of each
counts (other work on the machine only ever slows a run down). Prints the wall
seconds of each, the difference per picture, and the time bubblewrap takes to
start a trivial program in the same sandbox: on a loaded machine the wall
seconds wander by more than the sandbox costs, and the start-up is the steadier
figure. (CPU seconds would not tell: the rusage of a process in bubblewrap's pid
namespace does not reach this one.)

Usage: python bench/sandbox.py [--count 16] [--size 48x36] [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile
from terravolve.render import sandbox
from terravolve.render.generation import plan_jobs, run_jobs


def timed_run(genomes: list[Genome], size: tuple[int, int], confined: bool) -> float:
    """Wall seconds to render every genome, one POV-Ray at a time."""
    with tempfile.TemporaryDirectory(prefix="terravolve-bench-") as folder:
        jobs = plan_jobs(Layout(Path(folder)), genomes, size=size, quality="draft", sandbox=confined)
        start = time.monotonic()
        summary = run_jobs(jobs, n_jobs=1, progress=False)
        wall = time.monotonic() - start
    if summary.failed:
        raise SystemExit(f"renders failed: {summary.failed}")
    return wall


def bwrap_start(repeat: int = 20) -> float:
    """Best seconds for bubblewrap to run ``true`` in the render sandbox."""
    with tempfile.TemporaryDirectory(prefix="terravolve-bench-") as folder:
        command = sandbox.bwrap_command(["true"], [Path(folder)], Path(folder))
        best = float("inf")
        for _ in range(repeat):
            start = time.monotonic()
            subprocess.run(command, check=True)
            best = min(best, time.monotonic() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--size", default="48x36")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    width, _, height = args.size.partition("x")
    size = (int(width), int(height))
    sandbox.require_sandbox()
    genomes = random_genomes(load_profile("experiment1"), 0, args.count, seed=1)
    best = {True: float("inf"), False: float("inf")}
    for _ in range(args.repeat):
        for confined in (True, False):
            best[confined] = min(best[confined], timed_run(genomes, size, confined))
    extra = best[True] - best[False]
    print(f"{args.count} draft pictures at {args.size}, one at a time, best of {args.repeat}:")
    print(f"  sandboxed   {best[True]:7.2f} s")
    print(f"  unconfined  {best[False]:7.2f} s")
    print(f"  sandbox     {extra:+7.2f} s in all, {1000 * extra / args.count:+.0f} ms per picture "
          f"({100 * extra / best[False]:+.1f} %)")
    print(f"bwrap running `true` in the sandbox: {1000 * bwrap_start():.1f} ms (best of 20)")


if __name__ == "__main__":
    main()
