"""Preview benchmark: does the draft picture predict the final one, and what does each cost?

For N seeded random genomes of each profile (16 by default) it renders a draft and a final
picture at 320x240, each genome in a fresh folder (no cache), one single-threaded POV-Ray
per core, and prints per profile:

* Spearman correlation of GCF draft vs final, and the median |GCF_draft / GCF_final - 1|;
* the mean absolute sRGB difference per pixel (0..255) draft vs final: median and worst;
* the share of pixels clipped to white (every channel >= 250): median and worst, per quality;
* the median seconds per frame (one POV-Ray on one core) per quality, and final / draft.

Targets (issue "pictures worth keeping"): Spearman >= 0.95; GCF deviation <= 5 %; mean
difference median <= 4, worst <= 10; clipped white median <= 1 %, worst <= 5 %; draft
<= 2.0 s a frame; final <= 2.5x draft.

Usage: python bench/preview.py [--count 16] [--seed 11] [--size 320x240] [--profile NAME ...]
       [--keep DIR]   (keep the pictures, in a new or empty DIR:
                       DIR/<profile>/<quality>/renders/gen-0000/<id>.png)
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from terravolve.core.images import read_grey8, read_rgb8
from terravolve.core.paths import Layout
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile
from terravolve.render.generation import cores, plan_jobs, run_jobs
from terravolve.score.pixels import gcf

WHITE = 250


def spearman(a: list[float], b: list[float]) -> float:
    """Spearman's rank correlation (average ranks for ties)."""
    def ranks(values: list[float]) -> np.ndarray:
        order = np.argsort(values, kind="stable")
        r = np.empty(len(values))
        r[order] = np.arange(len(values), dtype=float)
        for value in set(values):  # average the ranks of ties
            tied = [i for i, v in enumerate(values) if v == value]
            r[tied] = r[tied].mean()
        return r
    ra, rb = ranks(a), ranks(b)
    return float(np.corrcoef(ra, rb)[0, 1])


def render(genomes: list[Genome], quality: str, size: tuple[int, int], folder: Path
           ) -> tuple[dict[str, Path], dict[str, float]]:
    """Pictures and per-frame seconds of ``genomes`` at ``quality``, one POV-Ray per core."""
    jobs = plan_jobs(Layout(folder), genomes, size=size, quality=quality)
    summary = run_jobs(jobs, n_jobs=cores(), progress=False)
    if summary.failed:
        raise SystemExit(f"renders failed: {summary.failed}")
    return ({job.id: job.output for job in jobs}, {r.id: r.seconds for r in summary.records})


def clipped(pixels: np.ndarray) -> float:
    return float(np.mean(np.all(pixels >= WHITE, axis=2)))


def bench_profile(name: str, count: int, seed: int, size: tuple[int, int], keep: Path | None) -> None:
    genomes = random_genomes(load_profile(name), 0, count, seed=seed)
    with tempfile.TemporaryDirectory(prefix="terravolve-preview-") as tmp:
        base = keep / name if keep is not None else Path(tmp)
        pictures, seconds = {}, {}
        for quality in ("draft", "final"):
            pictures[quality], seconds[quality] = render(genomes, quality, size, base / quality)
        ids = [g.id for g in genomes]
        g_draft = [gcf(read_grey8(pictures["draft"][i])) for i in ids]
        g_final = [gcf(read_grey8(pictures["final"][i])) for i in ids]
        rgb = {q: {i: read_rgb8(pictures[q][i]).astype(np.int16) for i in ids} for q in pictures}
    diff = [float(np.abs(rgb["draft"][i] - rgb["final"][i]).mean()) for i in ids]
    white = {q: [clipped(rgb[q][i]) for i in ids] for q in rgb}
    deviation = [abs(d / f - 1) if f else float("inf") for d, f in zip(g_draft, g_final, strict=True)]
    frame = {q: statistics.median(seconds[q].values()) for q in seconds}
    print(f"{name}: {count} genomes (seed {seed}), {size[0]}x{size[1]}")
    print(f"  GCF draft vs final   Spearman {spearman(g_draft, g_final):.3f}   "
          f"median |draft/final - 1| {100 * statistics.median(deviation):.1f} %   "
          f"median ratio {statistics.median(d / f for d, f in zip(g_draft, g_final, strict=True)):.2f}")
    print(f"  mean |sRGB diff|     median {statistics.median(diff):.1f}   worst {max(diff):.1f}   (0..255)")
    for q in ("draft", "final"):
        print(f"  clipped white {q:<6} median {100 * statistics.median(white[q]):.2f} %   "
              f"worst {100 * max(white[q]):.2f} %")
    print(f"  seconds per frame    draft {frame['draft']:.2f}   final {frame['final']:.2f}   "
          f"final/draft {frame['final'] / frame['draft']:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=16)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--profile", nargs="+", default=["experiment1", "experiment2"])
    parser.add_argument("--keep", type=Path, default=None)
    args = parser.parse_args()
    if args.keep is not None and args.keep.exists() and any(args.keep.iterdir()):
        # pictures there would be found up to date, and not timed
        parser.error(f"--keep {args.keep}: not empty (every picture must be rendered anew)")
    width, height = (int(v) for v in args.size.split("x"))
    load = os.getloadavg()[0]
    print(f"{cores()} cores; load average {load:.2f} at start")
    start = time.monotonic()
    for name in args.profile:
        bench_profile(name, args.count, args.seed, (width, height), args.keep)
    print(f"{time.monotonic() - start:.0f} s in all; load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
