"""Make docs/studio-sweep.png: the studio's sweep view of a landscape genome's water level.

A landscape run of seed 11 (as docs/pictures.py's landscape part) in a work folder; g0000-08, the
one GCF likes best there, swept along water_level into 8 codes by `terravolve sweep`, rendered at
320x240 draft, and its sweep page in Chromium through Playwright. Prints the seconds it took and
the load average.

Usage: python docs/studio_sweep.py [--work DIR]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars"]
GENOME, GENE, STEPS = "g0000-08", "water_level", 8


def terravolve(*args: str | Path) -> None:
    subprocess.run([sys.executable, "-m", "terravolve", "-q", *map(str, args)], check=True)


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    raise SystemExit("no chromium on the PATH (Debian: apt-get install chromium)")


def main() -> None:
    from playwright.sync_api import sync_playwright

    from terravolve.core.paths import Layout
    from terravolve.studio.app import create_app
    from terravolve.studio.server import serving_in_thread, studio_url

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, help="keep the work files here (default: a temporary folder)")
    args = parser.parse_args()
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="terravolve-sweep-") as temporary:
        work = args.work.resolve() if args.work else Path(temporary)
        folder = work / "sweep-run"
        if folder.exists():
            shutil.rmtree(folder)
        terravolve("init", "--profile", "landscape", "--seed", "11", "--root", folder)
        terravolve("sweep", GENOME, GENE, "--steps", str(STEPS), "--root", folder)
        terravolve("render", "1", "--root", folder, "--size", "320x240", "--quality", "draft")
        terravolve("score", "1", "--root", folder)
        token = "docs"
        shot = work / "studio-sweep.png"
        with serving_in_thread(create_app(Layout(folder), token)) as port, sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium(), args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1900, "height": 420})
                page.goto(studio_url("127.0.0.1", port, token))
                page.goto(f"http://127.0.0.1:{port}/sweep/1")
                # a function, not an expression: the studio's Content-Security-Policy forbids eval
                page.wait_for_function("() => [...document.querySelectorAll('.sweep-cell img')]"
                                       ".every(i => i.complete && i.naturalWidth > 0)")
                page.screenshot(path=str(shot))
            finally:
                browser.close()
        shutil.copyfile(shot, DOCS / "studio-sweep.png")
    print(f"studio-sweep: {time.monotonic() - start:.0f} s, load average {os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    main()
