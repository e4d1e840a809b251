"""What a `render` costs when there is nothing to render: whole `terravolve render -q` processes
on a 16-picture generation that is up to date, in wall and CPU seconds (the process and its
children), median of the rounds.

Each checkout given with --tree runs with its own library (PYTHONPATH), all alternating round
by round on one rendered run, so a figure is compared with its baseline measured in the same
run: say a worktree at the commit before a change (``git worktree add /tmp/old HEAD~1``) and
this one. The machine's load is printed beside them.

Usage: python bench/up_to_date.py --tree old=/tmp/old --tree new=. [--rounds 5] [--size 64x48]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from checkouts import command, environment


def timed(tree: Path, root: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one `terravolve render -q` in ``root``, run with ``tree``'s library."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command(tree, "render", "--root", str(root), "-q"), env=environment(tree), check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--size", default="64x48")
    args = parser.parse_args()
    trees = {label: Path(path) for label, path in (t.split("=", 1) for t in args.tree)}
    with tempfile.TemporaryDirectory() as folder:
        roots = {label: Path(folder) / label for label in trees}
        for label, tree in trees.items():  # each checkout's own run: its templates are in the render keys
            for step in (["init", "--profile", "experiment1", "--population", "16", "--seed", "1"],
                         ["render", "--size", args.size, "-q"]):
                subprocess.run(command(tree, *step, "--root", str(roots[label])), env=environment(tree), check=True,
                               stdout=subprocess.DEVNULL)
        runs: dict[str, list[tuple[float, float]]] = {label: [] for label in trees}
        for _ in range(args.rounds):
            for label, tree in trees.items():
                runs[label].append(timed(tree, roots[label]))
    print(f"an up-to-date render of 16 pictures ({args.size}), median of {args.rounds} rounds:")
    for label, times in runs.items():
        print(f"  {label:>8}: {statistics.median(w for w, _ in times):6.2f} s wall, "
              f"{statistics.median(c for _, c in times):6.2f} CPU-s")
    print(f"load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
