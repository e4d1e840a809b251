"""Benchmark of the measures: ms per 1024×768 image, against a plain float64 GCF.

Run: ``.venv/bin/python bench/measures.py``. Prints figures, asserts nothing.
One thread (BLAS threads are pinned to 1 before numpy loads).
"""

from __future__ import annotations

import os

for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")

import bz2  # noqa: E402
import lzma  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import zlib  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from terravolve.imageio import grey8, read_rgb8, write_png
from terravolve.measures import MEASURES, gcf, gcf_weights, kolmogorov
from terravolve.scores import measure_picture

WIDTH, HEIGHT = 1024, 768


def plain_gcf(grey: npt.NDArray[np.uint8]) -> float:
    """DESIGN.md's GCF written the straightforward way: float64, pow, full-size arrays."""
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


def milliseconds(function: Callable[[], object], repeat: int = 7) -> float:
    """Best of ``repeat`` timings, in ms (the best is the least disturbed by other load)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best * 1000.0


def landscape_like(seed: int, height: int = HEIGHT, width: int = WIDTH) -> npt.NDArray[np.uint8]:
    """A smooth picture with some fine detail, closer to a render than pure noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[:height, :width]
    picture = 120 + 50 * np.sin(x / 37.0 + seed) + 40 * np.cos(y / 23.0) + rng.normal(0, 12, (height, width))
    return picture.clip(0, 255).astype(np.uint8)


def main() -> None:
    images = {"noise": np.random.default_rng(1).integers(0, 256, (HEIGHT, WIDTH), dtype=np.uint8),
              "landscape-like": landscape_like(2)}
    print(f"per {WIDTH}x{HEIGHT} image, one thread, best of 7:")
    for name, grey in images.items():
        fast, plain = milliseconds(lambda: gcf(grey)), milliseconds(lambda: plain_gcf(grey))
        assert abs(gcf(grey) - plain_gcf(grey)) < 1e-4
        print(f"  {name:15s} gcf {fast:6.2f} ms   plain float64 {plain:6.2f} ms   "
              f"speed-up {plain / fast:4.1f}x")
        print(f"  {name:15s} kolmogorov (zlib 9) {milliseconds(lambda: kolmogorov(grey)):6.2f} ms")
    print("every measure as `score` runs it: a 1024x768 PNG read with read_rgb8 before each call, "
          "CPU ms (process_time: other work on the machine counts less), best of 15:")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "picture.png"
        grey = images["landscape-like"]
        write_png(path, np.dstack([grey, grey // 2, 255 - grey]))
        for name, measure in MEASURES.items():
            best = float("inf")
            for _ in range(15):
                rgb = read_rgb8(path)
                grey8_image = grey8(rgb)
                start = time.process_time()
                measure.of(grey8_image, rgb)
                best = min(best, time.process_time() - start)
            print(f"  {name:14s} {best * 1000:6.1f} ms")
    print("compressors on the landscape-like image (ratio, ms):")
    data = images["landscape-like"].tobytes()
    for label, compress in [("zlib 6", lambda: zlib.compress(data, 6)),
                            ("zlib 9", lambda: zlib.compress(data, 9)),
                            ("bz2 9", lambda: bz2.compress(data, 9)),
                            ("lzma 6", lambda: lzma.compress(data, preset=6))]:
        print(f"  {label:7s} {len(compress()) / len(data):.4f}  {milliseconds(compress, 3):7.1f} ms")
    print("scoring pictures (read + gcf + kolmogorov), serial vs 2 joblib threads, best of 5:")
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
                serial = milliseconds(lambda: [measure_picture(p, n) for p, n in work], 5)
                threads = milliseconds(lambda: _threads(work), 5)
                print(f"  {count:3d} x {width}x{height} ({count * width * height / 1e6:5.2f} Mpx): "
                      f"serial {serial:7.1f} ms   threads {threads:7.1f} ms")


def _threads(work: list[tuple[Path, tuple[str, ...]]]) -> None:
    from joblib import Parallel, delayed

    Parallel(n_jobs=2, backend="threading")(delayed(measure_picture)(p, n) for p, n in work)


if __name__ == "__main__":
    main()
