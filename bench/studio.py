"""How long the studio's page of a 16-picture generation takes to load in headless Chromium.

Paints a run of two 16-picture generations at 320x240 (the default size; synthetic
pictures, no POV-Ray), serves it with uvicorn on the loopback, and loads the latest
generation's page in Debian's Chromium through Playwright, from navigation start to the
load event (every picture decoded), first with an empty cache and then warm. Prints
the median of the repeats.

    PYTHONPATH=pipeline:tests python bench/studio.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
LOAD_TIME = "() => { const t = performance.getEntriesByType('navigation')[0]; return t.loadEventEnd - t.startTime; }"


def load_times(browser_path: str, base: str, token: str, repeats: int) -> tuple[list[float], list[float]]:
    """Milliseconds to load generation 1's page, each repeat in a fresh context (an empty cache), then again."""
    from playwright.sync_api import sync_playwright

    from terravolve.studio.app import COOKIE

    page_url = f"{base}/generation/1"
    cold: list[float] = []
    warm: list[float] = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=browser_path, args=ARGS)
        for _ in range(repeats):
            context = browser.new_context()
            context.add_cookies([{"name": COOKIE, "value": token, "url": base}])
            page = context.new_page()
            page.goto(page_url, wait_until="load")
            cold.append(page.evaluate(LOAD_TIME))
            page.goto(page_url, wait_until="load")
            warm.append(page.evaluate(LOAD_TIME))
            context.close()
        browser.close()
    return cold, warm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from report_helpers import make_report_run
    from terravolve.studio.app import create_app
    from terravolve.studio.server import new_token, serving_in_thread

    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        sys.exit("no chromium on the PATH (Debian: apt-get install chromium)")
    with tempfile.TemporaryDirectory() as folder:
        layout = make_report_run(Path(folder) / "run", population=16, generations=2, size=(320, 240))
        token = new_token()
        with serving_in_thread(create_app(layout, token)) as port:
            cold, warm = load_times(browser_path, f"http://127.0.0.1:{port}", token, repeats)
    print(f"studio page of 16 pictures of 320x240, {repeats} repeats: median {statistics.median(cold):.0f} ms "
          f"without cache (min {min(cold):.0f}, max {max(cold):.0f}), "
          f"{statistics.median(warm):.0f} ms with the pictures cached (min {min(warm):.0f}, max {max(warm):.0f})")


if __name__ == "__main__":
    main()
