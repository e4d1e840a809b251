"""Benchmark of the measures as `terravolve score` runs them: CPU ms per 1024×768 picture.

Run: ``.venv/bin/python bench/measures.py [--repeat N]``. Prints figures, asserts nothing.

Every repeat of every measure is a fresh process (``--one``) that reads the picture with
the project's reader (read_rgb8, then grey8, as scores.measure_picture does) and times one
call of the measure with process_time: no heap warmed by earlier calls, the page faults
of its temporaries included, as a real ``score`` pays them. The processes get the
environment `terravolve` gets (BLAS threads not pinned), and process_time counts every
thread, so a measure that woke OpenBLAS's second thread would pay for it here; the time
of the other threads is printed too. Figures are the best and the median of the repeats,
with the minor page faults of the call; the baseline is the plain float64 GCF (below),
measured the same way in the same run. The load average is printed before and after,
since other work on the machine slows even CPU time (caches, memory bandwidth).
"""

from __future__ import annotations

import argparse
import functools
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core.images import grey8, read_rgb8, write_png
from terravolve.score.measures import MEASURES
from terravolve.score.pixels import gcf, gcf_weights, kolmogorov
from terravolve.score.scores import measure_picture

WIDTH, HEIGHT = 1024, 768
DOCS = Path(__file__).resolve().parents[1] / "docs"


def plain_gcf(grey: npt.NDArray[np.uint8]) -> float:
    """The paper's GCF written the straightforward way: float64, pow, full-size arrays."""
    linear = (grey / 255.0) ** 2.2
    total = 0.0
    for weight in gcf_weights():
        height, width = linear.shape
        if height * width == 0:
            break
        perceptual = 100.0 * np.sqrt(linear)
        sums = np.zeros_like(perceptual)
        counts = np.zeros_like(perceptual)
        across = np.abs(perceptual[:, 1:] - perceptual[:, :-1])
        sums[:, 1:] += across
        sums[:, :-1] += across
        counts[:, 1:] += 1
        counts[:, :-1] += 1
        down = np.abs(perceptual[1:, :] - perceptual[:-1, :])
        sums[1:, :] += down
        sums[:-1, :] += down
        counts[1:, :] += 1
        counts[:-1, :] += 1
        local = np.divide(sums, counts, out=np.zeros_like(sums), where=counts > 0)
        total += weight * local.mean()
        h, w = height // 2, width // 2
        linear = linear[:2 * h, :2 * w].reshape(h, 2, w, 2).mean(axis=(1, 3))
    return float(total)


def zlib_9(grey: npt.NDArray[np.uint8]) -> float:
    """Version 1 of kolmogorov: zlib level-9 size of the grey bytes over their number."""
    return len(zlib.compress(grey.tobytes(), 9)) / grey.size


#: What ``--one`` can time besides the registered measures (the baselines).
BASELINES: dict[str, Callable[[npt.NDArray[np.uint8]], float]] = {"plain-gcf": plain_gcf, "zlib-9": zlib_9}


def one(name: str, path: Path) -> None:
    """Read ``path`` as `score` does, time one call of measure ``name``.

    Prints the CPU ms of the process, the page faults, and the CPU ms of threads other than this one.
    """
    rgb = read_rgb8(path)
    grey = grey8(rgb)
    names = list(MEASURES) if name == "all" else [name]
    before, start, own = resource.getrusage(resource.RUSAGE_SELF), time.process_time(), time.thread_time()
    for each in names:
        BASELINES[each](grey) if each in BASELINES else MEASURES[each].of(grey, rgb)
    elapsed, own = time.process_time() - start, time.thread_time() - own
    after = resource.getrusage(resource.RUSAGE_SELF)
    print(f"{elapsed * 1000:.3f} {after.ru_minflt - before.ru_minflt} {max(0.0, elapsed - own) * 1000:.3f}")


def fresh(name: str, path: Path, repeat: int) -> tuple[list[float], list[int], list[float]]:
    """CPU ms, page faults and other threads' CPU ms of ``repeat`` fresh processes each timing one call."""
    times, faults, others = [], [], []
    for _ in range(repeat):
        output = subprocess.run([sys.executable, __file__, "--one", name, str(path)], check=True,
                                capture_output=True, text=True, env=os.environ).stdout.split()
        times.append(float(output[0]))
        faults.append(int(output[1]))
        others.append(float(output[2]))
    return times, faults, others


def landscape_like(seed: int, height: int = HEIGHT, width: int = WIDTH) -> npt.NDArray[np.uint8]:
    """A smooth picture with some fine detail, closer to a render than pure noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[:height, :width]
    picture = 120 + 50 * np.sin(x / 37.0 + seed) + 40 * np.cos(y / 23.0) + rng.normal(0, 12, (height, width))
    return np.asarray(picture.clip(0, 255), dtype=np.uint8)


def rendered_cells() -> list[npt.NDArray[np.uint8]]:
    """The grey images of the 32 renders (320x240) of the contact sheets in docs/."""
    cells = []
    for sheet in ("draft", "final"):
        grey = grey8(read_rgb8(DOCS / f"contact-sheet-{sheet}.png"))
        cells += [np.ascontiguousarray(grey[r * 244:r * 244 + 240, c * 324:c * 324 + 320])
                  for r in range(4) for c in range(4)]
    return cells


def spearman(a: list[float], b: list[float]) -> float:
    """Spearman's rank correlation (no ties expected)."""
    first, second = (np.argsort(np.argsort(x)).astype(np.float64) for x in (a, b))
    return float(np.corrcoef(first, second)[0, 1])


def milliseconds(function: Callable[[], object], repeat: int = 7) -> float:
    """Best of ``repeat`` wall timings, in ms."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best * 1000.0


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages."""
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main(repeat: int) -> None:
    print(f"load average {load_average()}")
    with tempfile.TemporaryDirectory() as folder:
        render = Path(folder) / "render.png"
        final = read_rgb8(DOCS / "final-1280x960.png")  # a real render, cut to 1024x768
        write_png(render, final[96:96 + HEIGHT, 128:128 + WIDTH])
        synthetic = Path(folder) / "landscape-like.png"
        grey = landscape_like(2)
        write_png(synthetic, np.dstack([grey, grey // 2, 255 - grey]))
        grey = grey8(read_rgb8(render))
        assert abs(gcf(grey) - plain_gcf(grey)) < 1e-4
        print(f"per {WIDTH}x{HEIGHT} picture, as `score` measures it: a fresh process per call, the picture "
              f"read with read_rgb8 and grey8 first; CPU ms (process_time), best / median of {repeat}, "
              "the call's minor page faults and other threads' CPU ms (medians)")
        for path in (render, synthetic):
            print(f"  {path.stem}:")
            results = {}
            for name in [*MEASURES, "all", *BASELINES]:
                times, faults, others = fresh(name, path, repeat)
                results[name] = min(times)
                label = {"all": "every measure", "plain-gcf": "plain float64 GCF", "zlib-9": "zlib 9 (v1)"}.get(name, name)
                print(f"    {label:18s} {min(times):7.2f} / {statistics.median(times):7.2f} ms   "
                      f"{statistics.median(faults):6.0f} faults   {statistics.median(others):5.2f} ms other threads")
            print(f"    gcf speed-up over the plain float64 GCF: {results['plain-gcf'] / results['gcf']:.1f}x")
    print(f"load average {load_average()}")

    cells = rendered_cells()
    print("kolmogorov (zstd 1) against version 1 (zlib 9): Spearman over the 32 renders of docs/ "
          f"{spearman([zlib_9(c) for c in cells], [kolmogorov(c) for c in cells]):.3f}")
    data = grey.tobytes()
    import zstandard

    print("compressors on the 1024x768 render's grey bytes (ratio, best CPU ms of 5):")
    compressors: list[tuple[str, Callable[[], bytes]]] = [
        ("zlib 1", lambda: zlib.compress(data, 1)), ("zlib 9", lambda: zlib.compress(data, 9)),
        ("zstd 1", lambda: zstandard.ZstdCompressor(level=1).compress(data)),
        ("zstd 3", lambda: zstandard.ZstdCompressor(level=3).compress(data))]
    for label, compress in compressors:
        best = float("inf")
        for _ in range(5):
            start = time.process_time()
            size = len(compress())
            best = min(best, time.process_time() - start)
        print(f"  {label:7s} {size / len(data):.4f}  {best * 1000:7.1f} ms")

    print("scoring pictures (read + gcf + kolmogorov), serial vs 2 joblib threads, best wall ms of 5:")
    with tempfile.TemporaryDirectory() as folder:
        for (height, width), counts in [((240, 320), (2, 4, 8, 16, 32)), ((768, 1024), (1, 2, 4, 8))]:
            paths = []
            for i in range(max(counts)):
                path = Path(folder) / f"{width}-{i}.png"
                grey = landscape_like(i, height, width)
                write_png(path, np.dstack([grey, grey // 2, 255 - grey]))
                paths.append(path)
            names: tuple[str, ...] = ("gcf", "kolmogorov")
            for count in counts:
                work = [(p, names) for p in paths[:count]]
                serial = milliseconds(functools.partial(_serial, work), 5)
                threads = milliseconds(functools.partial(_threads, work), 5)
                print(f"  {count:3d} x {width}x{height} ({count * width * height / 1e6:5.2f} Mpx): "
                      f"serial {serial:7.1f} ms   threads {threads:7.1f} ms")
    print(f"load average {load_average()}")


def _serial(work: list[tuple[Path, tuple[str, ...]]]) -> None:
    for path, names in work:
        measure_picture(path, names)


def _threads(work: list[tuple[Path, tuple[str, ...]]]) -> None:
    from joblib import Parallel, delayed

    Parallel(n_jobs=2, backend="threading")(delayed(measure_picture)(p, n) for p, n in work)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9, help="fresh processes per measure and picture")
    parser.add_argument("--one", nargs=2, metavar=("MEASURE", "PICTURE"), help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.one:
        one(arguments.one[0], Path(arguments.one[1]))
    else:
        main(arguments.repeat)
