"""How soon a person sees a new generation: `terravolve next` as the command line runs it, timed
from its start to the first picture file in the new generation's folder (a preview,
``<id>.preview.png``, or a picture), to the first picture itself, and to its end (the whole
generation rendered and scored); and how busy the cores were meanwhile.

The run: the landscape profile, 16 genomes (seed 1), generation 0 rendered at --size and ranked
by a person (three ids), by each checkout for itself. Each round copies it and runs ``next`` once per checkout given with
--tree (its own library on PYTHONPATH), the checkouts alternating round by round, so each figure
has its baseline measured in the same run: say a worktree of main and this one. Both breed the
same generation 1 (breeding is seeded by the run).

"busy" is the machine's: the share of all cores' time not idle during the command (from
/proc/stat, so other work on the machine counts too); "own" is the command's: the CPU seconds
of its whole process tree (itself, its workers, their POV-Rays: each process's last reading,
polled with psutil) over its wall seconds times the cores. Medians of the rounds; the load is
printed beside them.

Usage: python bench/first_picture.py --tree main=/tmp/main --tree new=. [--rounds 3] [--size 320x240]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from checkouts import command, environment


def cpu_times() -> tuple[int, int]:
    """All cores' (busy, total) jiffies since boot, from /proc/stat."""
    fields = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle and iowait
    total = sum(fields[:8])
    return total - idle, total


@dataclass(frozen=True)
class Round:
    first_file: float
    first_picture: float
    wall: float
    busy: float
    own: float


def one_next(tree: Path, run: Path) -> Round:
    folder = run / "renders" / "gen-0001"
    import psutil

    busy0, total0 = cpu_times()
    start = time.perf_counter()
    process = subprocess.Popen(command(tree, "next", "--root", str(run), "-q"),
                               env=environment(tree), stdout=subprocess.DEVNULL)
    first_file = first_picture = None
    used: dict[int, float] = {}  # CPU seconds of every process of the tree, as last read
    root = psutil.Process(process.pid)
    while process.poll() is None:
        try:
            for member in [root, *root.children(recursive=True)]:
                try:
                    times = member.cpu_times()
                    used[member.pid] = times.user + times.system
                except psutil.Error:
                    pass
        except psutil.Error:
            pass
        if folder.is_dir():
            names = [p.name for p in folder.glob("g*.png")]
            now = time.perf_counter() - start
            if names and first_file is None:
                first_file = now
            if first_picture is None and any(not n.endswith(".preview.png") for n in names):
                first_picture = now
        time.sleep(0.02)
    wall = time.perf_counter() - start
    busy1, total1 = cpu_times()
    if process.returncode != 0:
        raise SystemExit(f"next failed with {tree}: exit {process.returncode}")
    cpu = sum(used.values())
    cores = os.cpu_count() or 1
    return Round(first_file or wall, first_picture or wall, wall, (busy1 - busy0) / max(1, total1 - total0),
                 cpu / (wall * cores))


def prepare_bases(trees: dict[str, Path], folder: Path, size: str) -> dict[str, Path]:
    """Each checkout's run in ``folder``: landscape, 16 genomes (seed 1), generation 0 rendered at
    ``size`` and ranked by a person. Each checkout renders and ranks generation 0 itself: a
    picture of another checkout's scene is not one of its own, and `next` refuses to re-render a
    ranked generation."""
    bases = {label: folder / f"base-{label}" for label in trees}
    for label, tree in trees.items():
        for step in (("init", "--profile", "landscape", "--population", "16", "--seed", "1"),
                     ("render", "--size", size, "-q"),
                     ("rank", "0", "g0000-03", "g0000-07", "g0000-01")):
            subprocess.run(command(tree, *step, "--root", str(bases[label])),
                           env=environment(tree), check=True, stdout=subprocess.DEVNULL)
    return bases


T = TypeVar("T")


def alternating(trees: dict[str, Path], size: str, rounds: int,
                one: Callable[[str, Path, Path, int], T]) -> tuple[dict[str, list[T]], list[float]]:
    """``one(label, tree, run, round)`` for each round and checkout, the checkouts alternating, each
    on a fresh copy of its own run (prepare_bases); the results by label and the load average at
    each one's start."""
    results: dict[str, list[T]] = {label: [] for label in trees}
    loads = []
    with tempfile.TemporaryDirectory() as folder:
        bases = prepare_bases(trees, Path(folder), size)
        for round_ in range(rounds):
            for label, tree in trees.items():
                copy = Path(folder) / f"{label}-{round_}"
                shutil.copytree(bases[label], copy, symlinks=True)
                loads.append(os.getloadavg()[0])
                results[label].append(one(label, tree, copy, round_))
                shutil.rmtree(copy)
    return results, loads


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--size", default="320x240")
    args = parser.parse_args()
    trees = {label: Path(path) for label, path in (t.split("=", 1) for t in args.tree)}
    results, loads = alternating(trees, args.size, args.rounds, lambda label, tree, run, round_: one_next(tree, run))
    print(f"`terravolve next` of a 16-picture landscape generation at {args.size}, median of {args.rounds} rounds:")
    print(f"  {'':>8}  {'first file':>10}  {'first picture':>13}  {'whole':>8}  {'busy':>5}  {'own':>5}")
    for label, rounds in results.items():
        def med(values: list[float]) -> float:
            return statistics.median(values)
        print(f"  {label:>8}  {med([r.first_file for r in rounds]):9.2f}s  {med([r.first_picture for r in rounds]):12.2f}s"
              f"  {med([r.wall for r in rounds]):7.2f}s  {med([r.busy for r in rounds]):5.0%}  "
              f"{med([r.own for r in rounds]):5.0%}")
        print(f"  {'':>8}  rounds: " + ", ".join(f"{r.first_file:.1f}/{r.first_picture:.1f}/{r.wall:.1f}s"
                                                  for r in rounds))
    print(f"load average {min(loads):.2f}-{max(loads):.2f} at the rounds' starts, {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
