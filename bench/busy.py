"""How busy `terravolve next` keeps POV-Ray: a timeline of the command's POV-Ray processes.

Each round runs ``next`` on a copy of one run (the landscape profile, 16 genomes, seed 1,
generation 0 rendered at --size and ranked by a person, made by each checkout for itself, as
bench/first_picture.py does), the checkouts given with --tree alternating round by round.
Meanwhile /proc is read every 20 ms (--every) for the POV-Ray processes descended from the
command; from those samples:

* "full": the share of the command's wall time during which at least as many POV-Rays ran as
  the machine has cores (the cores-busy figure: what the command asks of the machine, which
  the machine's load moves less than wall time);
* "start": the seconds from the command's start to its first POV-Ray;
* "none": the seconds after that with no POV-Ray running (between passes, and at the end);
* "short": the seconds with some POV-Ray running, but fewer than the cores;
* "end": the seconds from the last POV-Ray's end to the command's end (scoring, exit).

Medians of the rounds, each round's figures after them, the load average at the rounds'
starts. Run it with ``nice`` on a shared machine.

Usage: nice python bench/busy.py --tree main=/tmp/main --tree new=. [--rounds 3] [--size 320x240]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from checkouts import command, environment
from first_picture import alternating


def povrays_below(root: int) -> list[int]:
    """The POV-Ray processes that descend from ``root`` now (one read of /proc)."""
    parents: dict[int, int] = {}
    povray: list[int] = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as handle:
                stat = handle.read()
        except OSError:
            continue
        end = stat.rfind(b")")
        comm = stat[stat.find(b"(") + 1:end]
        fields = stat[end + 2:].split()
        if fields[0] == b"Z":
            continue
        pid = int(name)
        parents[pid] = int(fields[1])
        if comm.startswith(b"povray"):
            povray.append(pid)
    below = []
    for pid in povray:
        up, seen = pid, 0
        while up in parents and seen < 64:
            up = parents[up]
            seen += 1
            if up == root:
                below.append(pid)
                break
    return below


def picture_size(pid: int) -> str:
    """A POV-Ray's +W and +H (its picture's size), from its command line; "?" once it is gone."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as handle:
            words = handle.read().decode(errors="replace").split("\0")
    except OSError:
        return "?"
    width = next((w[2:] for w in words if w.startswith("+W") and w[2:].isdigit()), "?")
    height = next((w[2:] for w in words if w.startswith("+H") and w[2:].isdigit()), "?")
    return f"{width}x{height}"


@dataclass(frozen=True)
class Round:
    wall: float
    full: float  # seconds with at least as many POV-Rays as cores
    start: float
    none: float
    short: float
    end: float


def one_next(tree: Path, run: Path, cores: int, every: float, trace: Path | None = None) -> Round:
    start = time.perf_counter()
    process = subprocess.Popen(command(tree, "next", "--root", str(run), "-q"),
                               env=environment(tree), stdout=subprocess.DEVNULL)
    samples: list[tuple[float, int]] = []
    seen: dict[int, list[object]] = {}  # pid → first seen, last seen, picture size
    while process.poll() is None:
        now = time.perf_counter() - start
        pids = povrays_below(process.pid)
        samples.append((now, len(pids)))
        for pid in pids:
            if pid not in seen:
                seen[pid] = [now, now, picture_size(pid)]
            seen[pid][1] = now
        time.sleep(every)
    wall = time.perf_counter() - start
    if process.returncode != 0:
        raise SystemExit(f"next failed with {tree}: exit {process.returncode}")
    samples.append((wall, 0))
    if trace is not None:  # one line per POV-Ray: first and last seen, its picture's size
        trace.write_text("".join(f"{a:.2f}\t{b:.2f}\t{size}\n" for a, b, size in seen.values())
                         + f"{wall:.2f}\t{wall:.2f}\tend\n")
    running = [t for t, n in samples if n > 0]
    if not running:
        raise SystemExit(f"no POV-Ray seen with {tree}")
    first, last = running[0], running[-1]
    full = none = short = 0.0
    for (t, n), (t_next, _) in zip(samples, samples[1:], strict=False):
        dt = t_next - t
        if n >= cores:
            full += dt
        elif n == 0 and first <= t < last:
            none += dt
        elif n > 0:
            short += dt
    return Round(wall, full, first, none, short, wall - last)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--every", type=float, default=0.02, help="seconds between looks at /proc")
    parser.add_argument("--trace", type=Path, default=None,
                        help="write each round's POV-Rays (first, last seen, size) to TRACE-LABEL-ROUND.tsv")
    args = parser.parse_args()
    trees = {label: Path(path) for label, path in (t.split("=", 1) for t in args.tree)}
    cores = len(os.sched_getaffinity(0))

    def one(label: str, tree: Path, run: Path, round_: int) -> Round:
        trace = None if args.trace is None else args.trace.with_name(f"{args.trace.name}-{label}-{round_}.tsv")
        return one_next(tree, run, cores, args.every, trace)

    results, loads = alternating(trees, args.size, args.rounds, one)
    print(f"`terravolve next`, 16 landscape pictures at {args.size}, {cores} cores, median of {args.rounds} rounds:")
    print(f"  {'':>8}  {'full':>5}  {'whole':>7}  {'start':>6}  {'none':>6}  {'short':>6}  {'end':>6}")
    for label, rounds in results.items():
        def med(values: list[float]) -> float:
            return statistics.median(values)
        print(f"  {label:>8}  {med([r.full / r.wall for r in rounds]):5.1%}  {med([r.wall for r in rounds]):6.1f}s"
              f"  {med([r.start for r in rounds]):5.1f}s  {med([r.none for r in rounds]):5.1f}s"
              f"  {med([r.short for r in rounds]):5.1f}s  {med([r.end for r in rounds]):5.1f}s")
        print(f"  {'':>8}  rounds (full/whole/start/none/short/end): " + "; ".join(
            f"{r.full / r.wall:.1%}/{r.wall:.1f}/{r.start:.1f}/{r.none:.1f}/{r.short:.1f}/{r.end:.1f}"
            for r in rounds))
    print(f"load average {min(loads):.2f}-{max(loads):.2f} at the rounds' starts, {cores} cores")


if __name__ == "__main__":
    main()
