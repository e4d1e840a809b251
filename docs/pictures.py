"""Make the pictures in docs/ from the current scene, so that what the README shows is what the code renders.

Each part prints the seconds it took and the load average, for the README's figures:

* ``sheets``: bench/preview.py's experiment1 pictures (16 genomes, seed 11, 320x240, draft and
  final, with its figures) as two 4x4 contact sheets, and the 15th genome at 1280x960 final
  (contact-sheet-draft.png, contact-sheet-final.png, final-1280x960.png);
* ``experiment``: the run's fitness plot and its last generation's contact sheet, named by the
  run's profile (fitness-experiment1.png, experiment1-generation10.png; with
  ``--run runs/experiment2``, fitness-experiment2.png, experiment2-generation10.png);
* ``export``: the best picture of the run's last generation at 1920x1080 final
  (export-<id>-1920x1080-final.png);
* ``heightmap``: its height map, contrast-stretched to 8 bits with the camera's view in orange
  (heightmap-<id>-1920x1080.png);
* ``flyover``: four frames of its fly-over, 0, 10, 20 and 30 km, 480x270 final
  (flyover-<id>-480x270-<n>.png);
* ``studio``: the studio on the run's last generation in Chromium, through Playwright, with the
  best two kept as favourites (studio.png), and the large view of its best (studio-large.png);
* ``gallery``: the run's gallery page in Chromium (gallery.png);
* ``lineage``: the studio's family tree of generation 4's best (by the run's scores), in
  Chromium (studio-lineage.png);
* ``explorer``: 16 random explorer genomes (seed 11) as 320x240 drafts, the report's contact
  sheet (explorer-generation0.png);
* ``landscape``: 16 random landscape genomes (seed 11) as 320x240 draft and final contact sheets
  (landscape-sheet-draft.png, landscape-sheet-final.png), and its three best by GCF at 1920x1080
  final (landscape-<id>-1920x1080-final.png).

The run is an experiment1 run (``make experiment1``: runs/experiment1); its exports and its
keepers (``studio`` keeps the best two) are written into it, as a user's would be. Pictures of
an id (export, height map, fly-over) replace those of the earlier id in docs/; the README names
the files, so say there which genome they show.

Usage: python docs/pictures.py [--run runs/experiment1] [--work DIR] [PART ...]   (default: every part)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from terravolve.core.images import read_grey16, read_rgb8, write_png
from terravolve.core.paths import Layout
from terravolve.export.heightmap import genome_view, visible_ground
from terravolve.model.genome import random_genomes
from terravolve.model.genome_xml import read_genome
from terravolve.model.profile import load_profile
from terravolve.render.generation import cores, plan_jobs, run_jobs
from terravolve.run.settings import read_settings
from terravolve.score.scores import read_scores

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
CELL = (320, 240)
GAP = 4
ORANGE = np.array([255, 150, 20], dtype=np.uint8)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars"]


def terravolve(*args: str | Path) -> str:
    """Run the terravolve command (this interpreter's) and return its output; stop on failure."""
    done = subprocess.run([sys.executable, "-m", "terravolve", "-q", *map(str, args)],
                          capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"terravolve {' '.join(map(str, args))}: {done.stderr.strip() or done.returncode}")
    return done.stdout


def contact_sheet(pictures: list[Path], path: Path, columns: int = 4) -> None:
    """Pictures of CELL size in a grid on black, GAP pixels apart (and after the last)."""
    if not pictures:
        raise SystemExit(f"no pictures for {path.name}")
    rows = math.ceil(len(pictures) / columns)
    pitch = (CELL[0] + GAP, CELL[1] + GAP)
    sheet = np.zeros((rows * pitch[1], columns * pitch[0], 3), dtype=np.uint8)
    for n, picture in enumerate(pictures):
        pixels = read_rgb8(picture)
        if pixels.shape[:2] != (CELL[1], CELL[0]):
            raise SystemExit(f"{picture}: not {CELL[0]}x{CELL[1]}")
        y, x = (n // columns) * pitch[1], (n % columns) * pitch[0]
        sheet[y:y + CELL[1], x:x + CELL[0]] = pixels
    write_png(path, sheet)


def sheets(run: Layout, work: Path) -> None:
    keep = work / "preview"
    if keep.exists():
        shutil.rmtree(keep)
    subprocess.run([sys.executable, str(ROOT / "bench" / "preview.py"), "--profile", "experiment1",
                    "--count", "16", "--seed", "11", "--keep", str(keep)],
                   env=dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "pipeline"), str(ROOT / "bench")])),
                   check=True)
    for quality in ("draft", "final"):
        pictures = sorted(Layout(keep / "experiment1" / quality).render_dir(0).glob("g0000-*.png"))
        contact_sheet(pictures, work / f"sheet-{quality}.png")
        put(work / f"sheet-{quality}.png", f"contact-sheet-{quality}.png")
    genome = random_genomes(load_profile("experiment1"), 0, 16, seed=11)[14]
    jobs = plan_jobs(Layout(work / "large"), [genome], size=(1280, 960), quality="final")
    summary = run_jobs(jobs, n_jobs=cores(), progress=False)
    if summary.failed:
        raise SystemExit(f"the 1280x960 final of {genome.id} failed: see {jobs[0].log}")
    put(jobs[0].output, "final-1280x960.png")


def experiment(run: Layout, work: Path) -> None:
    last = run.latest_generation()
    profile = read_settings(run).profile
    terravolve("report", "--root", run.root)
    put(run.fitness_plot, f"fitness-{profile}.png")
    put(run.contact_sheet(last), f"{profile}-generation{last}.png")


def best(run: Layout) -> str:
    """The best genome of the run's last generation, by its scores."""
    table = read_scores(run, run.latest_generation())
    if table is None:
        raise SystemExit(f"{run.root}: its last generation has no scores (run `terravolve score`)")
    return table.ranked_ids()[0]


def put(source: Path, name: str) -> None:
    """Copy ``source`` to docs/``name``, unless that holds the same pixels already (its bytes
    may differ only in metadata: a change of no picture is no change of docs/)."""
    target = DOCS / name
    if target.is_file():
        old, new = read_rgb8(target), read_rgb8(source)
        if old.shape == new.shape and np.array_equal(old, new):
            return
    shutil.copyfile(source, target)


def replace_doc(pattern: str, source: Path, name: str) -> None:
    """Put ``source`` in docs/ as ``name``, removing the earlier pictures matching ``pattern``
    (another genome's)."""
    for old in DOCS.glob(pattern):
        if old.name != name:
            old.unlink()
    put(source, name)


def export(run: Layout, work: Path) -> None:
    gid = best(run)
    terravolve("export", gid, "--root", run.root)
    replace_doc("export-*-1920x1080-final.png", run.export_file(gid, (1920, 1080), "final"),
                f"export-{gid}-1920x1080-final.png")


def draw_line(pixels: npt.NDArray[np.uint8], a: tuple[float, float], b: tuple[float, float],
              width: int = 2) -> None:
    """A straight line from pixel a to pixel b (x, y), ``width`` pixels wide, clipped to the picture."""
    steps = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
    for t in np.linspace(0.0, 1.0, steps * 2):
        x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        x0, y0 = int(round(x)) - width // 2, int(round(y)) - width // 2
        if 0 <= y0 < pixels.shape[0] and 0 <= x0 < pixels.shape[1]:
            pixels[y0:y0 + width, x0:x0 + width] = ORANGE


def heightmap(run: Layout, work: Path) -> None:
    gid = best(run)
    terravolve("export", gid, "--heightmap", "--root", run.root)
    path = run.heightmap_file(gid, (1920, 1080))
    grey = read_grey16(path).astype(np.float64)
    low, high = np.percentile(grey, [0.5, 99.5])
    stretched = np.clip((grey - low) / max(high - low, 1.0) * 255.0, 0, 255).astype(np.uint8)
    pixels = np.repeat(stretched[:, :, None], 3, axis=2)
    area = json.loads(run.heightmap_sidecar(gid, (1920, 1080)).read_text(encoding="utf-8"))["area"]
    west, north = area["west"], area["north"]
    metres = (area["east"] - west) / pixels.shape[1]
    half, _, depth = visible_ground(genome_view(read_genome(run.genome_file(gid))))

    def at(x: float, z: float) -> tuple[float, float]:
        return (x - west) / metres, (north - z) / metres

    draw_line(pixels, at(0.0, 0.0), at(-half, depth))
    draw_line(pixels, at(0.0, 0.0), at(half, depth))
    write_png(work / "heightmap.png", pixels)
    replace_doc("heightmap-*-1920x1080.png", work / "heightmap.png", f"heightmap-{gid}-1920x1080.png")


def flyover(run: Layout, work: Path) -> None:
    gid = best(run)
    terravolve("export", gid, "--flyover", "40", "--fps", "0.1", "--size", "480x270", "--root", run.root)
    for index in range(4):
        replace_doc(f"flyover-*-480x270-{index}.png", run.flyover_frame(gid, (480, 270), "final", 40, 0.1, index),
                    f"flyover-{gid}-480x270-{index}.png")


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    raise SystemExit("no chromium on the PATH (Debian: apt-get install chromium)")


def gallery(run: Layout, work: Path) -> None:
    terravolve("report", "--root", run.root)
    shot = work / "gallery.png"
    subprocess.run([chromium(), *CHROMIUM_ARGS, f"--user-data-dir={work / 'chromium'}", "--window-size=1280,2000",
                    "--virtual-time-budget=10000", f"--screenshot={shot}", run.gallery_page.resolve().as_uri()],
                   capture_output=True, check=True, timeout=120)
    put(shot, "gallery.png")


def poll(page: object, function: str, timeout: float = 60.0) -> None:
    """Wait until ``function`` (JavaScript) is true in the page, asking it with evaluate()."""
    deadline = time.monotonic() + timeout
    while not page.evaluate(function):  # type: ignore[attr-defined]
        if time.monotonic() > deadline:
            raise SystemExit(f"the studio page never satisfied {function}")
        time.sleep(0.1)


def studio(run: Layout, work: Path) -> None:
    from playwright.sync_api import sync_playwright

    from terravolve.studio.app import create_app
    from terravolve.studio.server import serving_in_thread, studio_url

    table = read_scores(run, run.latest_generation())
    if table is not None:
        terravolve("keep", *table.ranked_ids()[:2], "--root", run.root)
    token = "docs"
    with serving_in_thread(create_app(run, token)) as port, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium(), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(studio_url("127.0.0.1", port, token))
            page.wait_for_selector(".card img")
            # polled with evaluate: Playwright's wait_for_function evals its text in the page, which
            # the studio's Content-Security-Policy (no 'unsafe-eval') forbids, so it never returned
            poll(page, "() => [...document.querySelectorAll('.card img')].every(i => i.complete && i.naturalWidth > 0)")
            page.screenshot(path=str(work / "studio.png"))
            # the large view of the measure's best, filling the window
            best = table.ranked_ids()[0] if table is not None else None
            if best is not None:
                page.click(f"#card-{best} .thumb")
                poll(page, "() => { const i = document.getElementById('large-picture'); "
                           "return i.complete && i.naturalWidth > 0; }")
                page.screenshot(path=str(work / "studio-large.png"))
                put(work / "studio-large.png", "studio-large.png")
        finally:
            browser.close()
    put(work / "studio.png", "studio.png")


def lineage(run: Layout, work: Path) -> None:
    from playwright.sync_api import sync_playwright

    from terravolve.studio.app import create_app
    from terravolve.studio.server import serving_in_thread, studio_url

    table = read_scores(run, min(4, run.latest_generation()))
    assert table is not None, "generation 4 of the run is not scored"
    token = "docs"
    with serving_in_thread(create_app(run, token)) as port, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium(), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(studio_url("127.0.0.1", port, token))
            page.goto(f"http://127.0.0.1:{port}/lineage/{table.ranked_ids()[0]}")
            page.wait_for_selector(".lineage-view g.node")
            page.wait_for_function("() => [...document.querySelectorAll('.lineage-view image')].length > 0")
            page.wait_for_timeout(1500)  # the thumbnails: an SVG image has no "complete" to wait on
            page.screenshot(path=str(work / "studio-lineage.png"))
        finally:
            browser.close()
    put(work / "studio-lineage.png", "studio-lineage.png")


def landscape(run: Layout, work: Path) -> None:
    """16 random genomes of the landscape profile (seed 11) as 320x240 draft and final contact
    sheets, and its three best by GCF at 1920x1080 final."""
    folder = work / "landscape"
    if folder.exists():
        shutil.rmtree(folder)
    terravolve("init", "--profile", "landscape", "--seed", "11", "--root", folder)
    layout = Layout(folder)
    for quality in ("final", "draft"):  # the draft last: it is the run's, and what is scored
        terravolve("render", "--root", folder, "--size", "320x240", "--quality", quality)
        pictures = sorted(layout.render_dir(0).glob("g0000-*.png"))
        contact_sheet(pictures, work / f"landscape-{quality}.png")
        put(work / f"landscape-{quality}.png", f"landscape-sheet-{quality}.png")
    terravolve("score", "0", "--root", folder)
    table = read_scores(layout, 0)
    assert table is not None
    for old in DOCS.glob("landscape-g0000-*-1920x1080-final.png"):
        old.unlink()
    for gid in table.ranked_ids()[:3]:
        terravolve("export", gid, "--root", folder)
        put(layout.export_file(gid, (1920, 1080), "final"), f"landscape-{gid}-1920x1080-final.png")


def explorer(run: Layout, work: Path) -> None:
    folder = work / "explorer"
    if folder.exists():
        shutil.rmtree(folder)
    terravolve("init", "--profile", "explorer", "--seed", "11", "--root", folder)
    terravolve("render", "--root", folder)
    terravolve("report", "--root", folder)
    put(Layout(folder).contact_sheet(0), "explorer-generation0.png")


PARTS: dict[str, Callable[[Layout, Path], None]] = {
    "sheets": sheets, "experiment": experiment, "export": export, "heightmap": heightmap,
    "flyover": flyover, "studio": studio, "gallery": gallery, "explorer": explorer, "landscape": landscape,
    "lineage": lineage}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=ROOT / "runs" / "experiment1")
    parser.add_argument("--work", type=Path, help="keep the work files here (default: a temporary folder)")
    parser.add_argument("parts", nargs="*", metavar="PART", help=", ".join(PARTS) + " (default: all)")
    args = parser.parse_args()
    unknown = [name for name in args.parts if name not in PARTS]
    if unknown:
        parser.error(f"unknown part {unknown[0]!r} (known: {', '.join(PARTS)})")
    run = Layout(args.run.resolve())
    if not run.genomes_dir.is_dir():
        raise SystemExit(f"{args.run}: no run here (make experiment1)")
    with tempfile.TemporaryDirectory(prefix="terravolve-docs-") as temporary:
        work = args.work.resolve() if args.work else Path(temporary)
        work.mkdir(parents=True, exist_ok=True)
        for name in args.parts or list(PARTS):
            start = time.monotonic()
            PARTS[name](run, work)
            print(f"{name}: {time.monotonic() - start:.0f} s, load average {os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    main()
