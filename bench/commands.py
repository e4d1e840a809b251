"""What the quick commands cost, as the command line runs them: whole `terravolve` processes, in
wall and CPU seconds (the process and its children), median of the rounds.

The commands: ``--version``; ``render`` of a 16-picture generation that is up to date; ``rank``,
``history``, ``show`` (a genome file) and ``keep`` (list the favourites). The run: experiment1,
16 genomes, generation 0 rendered at 64x48 and ranked by a person (three ids), generation 1 bred,
rendered and scored by ``next``; two favourites.

Each checkout given with --tree runs with its own library (PYTHONPATH), all alternating round
by round on one run, so a figure is compared with its baseline measured in the same run: say a
worktree of main (``git worktree add /tmp/main main``) and this one. One round is run first and
not counted (it writes what every later command finds: Python's bytecode, which an installed
Terravolve has from its install, and each checkout's own caches). The machine's load is printed
beside the figures.

Usage: python bench/commands.py --tree main=/tmp/main --tree new=. [--rounds 5]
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


def timed(tree: Path, args: list[str], cwd: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one ``terravolve ARGS`` run with ``tree``'s library."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command(tree, *args), env=environment(tree), cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def make_run(tree: Path, root: Path) -> None:
    def run(*args: str) -> None:
        subprocess.run(command(tree, *args, "--root", str(root)), env=environment(tree), check=True,
                       stdout=subprocess.DEVNULL)

    run("init", "--profile", "experiment1", "--population", "16", "--seed", "1")
    run("render", "--size", "64x48", "-q")
    run("score", "-q")
    run("rank", "0", "g0000-03", "g0000-07", "g0000-01")
    run("next", "-q")
    run("keep", "g0000-03", "g0001-02")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    trees = {label: Path(path) for label, path in (t.split("=", 1) for t in args.tree)}
    with tempfile.TemporaryDirectory() as folder:
        roots = {label: Path(folder) / label for label in trees}
        for label, tree in trees.items():  # each checkout's own run: its templates are in the render keys
            make_run(tree, roots[label])

        def commands(root: Path) -> dict[str, list[str]]:
            return {
                "--version": ["--version"],
                "render (up to date)": ["render", "-q"],
                "rank": ["rank"],
                "history": ["history"],
                "show": ["show", str(root / "genomes" / "gen-0001" / "g0001-04.xml")],
                "keep": ["keep"],
            }

        names = list(commands(Path(folder)))
        times: dict[tuple[str, str], list[tuple[float, float]]] = {}
        loads = []
        for round_ in range(args.rounds + 1):
            for name in names:
                for label, tree in trees.items():
                    figure = timed(tree, commands(roots[label])[name], roots[label])
                    if round_ > 0:
                        times.setdefault((name, label), []).append(figure)
            loads.append(os.getloadavg()[0])
    print(f"whole `terravolve` processes, median of {args.rounds} rounds (wall s, CPU-s):")
    print(f"  {'command':<20}" + "".join(f"{label:>22}" for label in trees))
    for name in names:
        cells = []
        for label in trees:
            runs = times[(name, label)]
            cells.append(f"{statistics.median(w for w, _ in runs):8.3f} s {statistics.median(c for _, c in runs):6.3f} CPU")
        print(f"  {name:<20}" + "".join(f"{cell:>22}" for cell in cells))
    print(f"load average {min(loads):.2f}-{max(loads):.2f} over the rounds, {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
