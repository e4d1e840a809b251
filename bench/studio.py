"""How long the studio's page of a 16-picture generation takes: its HTML, and the whole page in Chromium.

Paints a run of four 16-picture generations at 320x240 (the default size; synthetic
pictures, no POV-Ray), three of them ranked by a person (so the page's agreement
line fits taste models, as in a real run), and serves it with uvicorn on the
loopback. Then measures, each the median (and best) of the repeats:

- the page's HTML alone (a keep-alive HTTP client; wall and CPU time of this
  process, which runs the server too);
- the whole page in Debian's Chromium through Playwright, from navigation start to
  the load event (every thumbnail's sheet fetched and decoded): the first view of a new
  studio (no sheets made yet), with the browser's cache empty (the sheets
  made), and warm (the browser has them);
- for scale, the same browser loading the smallest answer the studio gives (a 404
  page), the floor this machine sets at its present load.

    PYTHONPATH=pipeline:tests python bench/studio.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
LOAD_TIME = "() => { const t = performance.getEntriesByType('navigation')[0]; return t.loadEventEnd - t.startTime; }"
PAGE = 3  # the latest generation: not bred from, so it can be ranked


def figures(name: str, values: list[float]) -> str:
    return f"{name}: median {statistics.median(values):.0f} ms (best {min(values):.0f}, worst {max(values):.0f})"


def html_times(base: str, token: str, repeats: int) -> tuple[list[float], list[float]]:
    """Wall and CPU milliseconds of GET /generation/PAGE, after one request to warm up."""
    import httpx

    from terravolve.studio.app import COOKIE

    wall: list[float] = []
    cpu: list[float] = []
    with httpx.Client(base_url=base, cookies={COOKIE: token}) as client:
        client.get(f"/generation/{PAGE}").raise_for_status()
        for _ in range(repeats):
            started, used = time.perf_counter(), time.process_time()
            client.get(f"/generation/{PAGE}").raise_for_status()
            wall.append((time.perf_counter() - started) * 1000)
            cpu.append((time.process_time() - used) * 1000)
    return wall, cpu


def load(browser: Any, base: str, token: str, url: str, times: int) -> list[float]:
    """Load times of ``url`` in one fresh browser context (an empty cache), ``times`` times in a row."""
    from terravolve.studio.app import COOKIE

    context = browser.new_context()
    context.add_cookies([{"name": COOKIE, "value": token, "url": base}])
    page = context.new_page()
    found = []
    for _ in range(times):
        page.goto(base + url, wait_until="load")
        found.append(page.evaluate(LOAD_TIME))
    loaded = page.eval_on_selector_all(".card img", "imgs => imgs.filter(i => i.complete && i.naturalWidth > 0).length")
    context.close()
    if url == f"/generation/{PAGE}" and loaded != 16:
        raise SystemExit(f"only {loaded} of 16 thumbnails loaded")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    repeats = parser.parse_args().repeats

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from playwright.sync_api import sync_playwright
    from report_helpers import make_report_run

    from terravolve.studio.app import create_app
    from terravolve.studio.server import new_token, serving_in_thread

    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        sys.exit("no chromium on the PATH (Debian: apt-get install chromium)")
    page_url = f"/generation/{PAGE}"
    first: list[float] = []
    cold: list[float] = []
    warm: list[float] = []
    floor: list[float] = []
    with tempfile.TemporaryDirectory() as folder:
        layout = make_report_run(Path(folder) / "run", population=16, generations=PAGE + 1,
                                 person_ranked=(0, 1, 2), size=(320, 240))
        token = new_token()
        print(f"load average before: {Path('/proc/loadavg').read_text().strip()}")
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=browser_path, args=ARGS)

            def serve(measure: Callable[[str], None]) -> None:
                with serving_in_thread(create_app(layout, token)) as port:
                    measure(f"http://127.0.0.1:{port}")

            for _ in range(max(3, repeats // 5)):  # a new studio each time, its thumbnails not made yet
                shutil.rmtree(layout.thumbnails_dir(PAGE), ignore_errors=True)
                serve(lambda base: first.extend(load(browser, base, token, page_url, 1)))

            def steady(base: str) -> None:
                load(browser, base, token, page_url, 1)  # the server warmed up: thumbnails made
                html_wall, html_cpu = html_times(base, token, repeats)
                print(figures("page HTML, wall", html_wall) + "; " + figures("CPU", html_cpu))
                for _ in range(repeats):
                    empty_then_cached = load(browser, base, token, page_url, 2)
                    cold.append(empty_then_cached[0])
                    warm.append(empty_then_cached[1])
                    floor.append(load(browser, base, token, "/generation/9999", 1)[0])

            serve(steady)
            browser.close()
        print(f"load average after: {Path('/proc/loadavg').read_text().strip()}")
    print(f"studio page of 16 pictures of 320x240 in headless Chromium, navigation to load event, {repeats} repeats:")
    print("  " + figures("first view of a new studio (thumbnails made)", first))
    print("  " + figures("browser cache empty", cold))
    print("  " + figures("thumbnails in the browser's cache", warm))
    print("  " + figures("floor: a 404 page of the same server", floor))


if __name__ == "__main__":
    main()
