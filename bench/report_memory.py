"""What `terravolve report` holds in memory for a generation of large pictures: the peak resident
set (ru_maxrss) of whole `terravolve report` processes, drawn afresh each round, on one run of
pictures of about 49 megapixels (7000x7000), best and median of the rounds.

Each checkout given with --tree runs with its own library (PYTHONPATH), alternating round by
round on the same run, so a figure is compared with its baseline measured in the same run (a
worktree at the commit before a change, ``git worktree add /tmp/old HEAD~1``, and this one).
The machine's load is printed beside them.

Usage: python bench/report_memory.py --tree old=/tmp/old --tree new=. [--rounds 3] [--side 7000]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

#: Runs the command in its arguments and prints the peak resident set of its process, in KiB.
PEAK = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")


def peak_kib(tree: Path, root: Path) -> int:
    """The peak resident set of one `terravolve report` in ``root`` with ``tree``'s library, in KiB."""
    shutil.rmtree(root / "renders" / "report", ignore_errors=True)
    env = {**os.environ, "PYTHONPATH": str(tree.resolve() / "pipeline")}
    out = subprocess.run([sys.executable, "-c", PEAK, sys.executable, "-m", "terravolve", "report", "--root",
                          str(root)], env=env, check=True, capture_output=True, text=True).stdout
    return int(out.split()[-1])


def paint(root: Path, side: int, env: dict[str, str]) -> None:
    """Generation 0 of four genomes, each painted as a side x side picture (smooth, so the PNGs stay small)."""
    code = (
        "import sys, numpy as np\n"
        "from terravolve.core.paths import Layout\n"
        "from terravolve.core.images import write_png\n"
        "from pathlib import Path\nlayout, side = Layout(Path(sys.argv[1])), int(sys.argv[2])\n"
        "y, x = np.mgrid[:side, :side]\n"
        "for i, gid in enumerate(layout.genome_ids(0)):\n"
        "    pixels = np.dstack([(x * 255) // side, (y * 255) // side, np.full_like(x, 60 * i)]).astype(np.uint8)\n"
        "    layout.render_dir(0).mkdir(parents=True, exist_ok=True)\n"
        "    write_png(layout.picture_file(gid), pixels)\n")
    subprocess.run([sys.executable, "-c", code, str(root), str(side)], env=env, check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="LABEL=PATH")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--side", type=int, default=7000)
    args = parser.parse_args()
    trees = {label: Path(path) for label, path in (t.split("=", 1) for t in args.tree)}
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder) / "run"
        env = {**os.environ, "PYTHONPATH": str(next(iter(trees.values())).resolve() / "pipeline")}
        subprocess.run([sys.executable, "-m", "terravolve", "init", "--root", str(root), "--profile",
                        "experiment1", "--population", "4", "--seed", "1"], env=env, check=True,
                       stdout=subprocess.DEVNULL)
        paint(root, args.side, env)
        peaks: dict[str, list[int]] = {label: [] for label in trees}
        for _ in range(args.rounds):
            for label, tree in trees.items():
                peaks[label].append(peak_kib(tree, root))
    load = os.getloadavg()
    print(f"`terravolve report` of 4 pictures of {args.side}x{args.side} "
          f"({args.side * args.side / 1e6:.0f} megapixels), peak resident set over {args.rounds} rounds "
          f"(load {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}):")
    for label, kib in peaks.items():
        print(f"  {label:>8}: best {min(kib) / 1024:.0f} MiB, median {statistics.median(kib) / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
