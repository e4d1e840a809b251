"""How long the studio's first page takes right after `terravolve studio` starts, and warm loads.

Paints a run of four 16-picture generations at 320x240 (the default size; synthetic
pictures, no POV-Ray), three of them ranked by a person (so the agreement line fits
taste models, as in a real run). Then, for each checkout given with --tree (default: this
one), alternating them round by round so the machine's load falls on each alike:

- starts `terravolve studio --no-browser --port 0` of that checkout (its own library and
  templates) as a person does, and as soon as it prints its address opens it in a new
  Chromium context (an empty cache): the first page after start, from navigation to the load
  event (every picture fetched and decoded), with no sheet of thumbnails on disk (a run the
  studio never showed) and again after a restart (its sheets made by the first);
- in the same studio, warm: new contexts (the browser's cache empty) and one with it filled;
- where the agreement line is fetched after the page (not in its HTML), when it showed.

Medians (and best) of the rounds, and the load average before and after.

    python bench/studio.py [--tree main=/tmp/main-tree --tree this=.] [--rounds 5]
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from checkouts import command, environment

HERE = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE))
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
LOAD_TIME = "() => { const t = performance.getEntriesByType('navigation')[0]; return t.loadEventEnd - t.startTime; }"
PAGE = 3  # the latest generation: not bred from, so it can be ranked
WARM = 4

def figures(values: list[float]) -> str:
    return f"median {statistics.median(values):.0f} ms (best {min(values):.0f}, worst {max(values):.0f})"


def loadavg() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def start(tree: Path, root: Path) -> tuple[subprocess.Popen[str], str, float]:
    """The studio of ``root`` started with ``tree``'s code: its process, address, and the
    milliseconds until it printed the address."""
    started = time.perf_counter()
    process = subprocess.Popen(command(tree, "studio", "--no-browser", "--port", "0", "--root", str(root)),
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                               env=environment(tree, PYTHONUNBUFFERED="1"))
    assert process.stdout is not None
    line = process.stdout.readline()
    found = re.search(r"http://\S+", line)
    if found is None:
        process.kill()
        raise SystemExit(f"{tree}: the studio printed no address: {line!r}")
    return process, found[0], (time.perf_counter() - started) * 1000


def load(browser: Any, url: str, times: int = 1, agreement: bool = False) -> tuple[list[float], float | None]:
    """Load times of ``url`` in one new context (an empty cache), ``times`` in a row; with the
    milliseconds from the first navigation until the agreement line showed, if asked."""
    context = browser.new_context()
    page = context.new_page()
    found = []
    shown = None
    for n in range(times):
        started = time.perf_counter()
        page.goto(url, wait_until="load", timeout=180_000)
        found.append(page.evaluate(LOAD_TIME))
        if agreement and n == 0:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                if page.evaluate("() => { const a = document.querySelector('.agreement');"
                                 " return a !== null && !a.hidden && a.textContent.length > 0; }"):
                    shown = (time.perf_counter() - started) * 1000
                    break
                time.sleep(0.02)
    loaded = page.eval_on_selector_all(".card img", "imgs => imgs.filter(i => i.complete && i.naturalWidth > 0).length")
    context.close()
    if loaded != 16:
        raise SystemExit(f"only {loaded} of 16 pictures loaded")
    return found, shown


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", metavar="LABEL=PATH",
                        help="a checkout to measure (again for more; default: this one)")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    trees = {label: Path(path).resolve() for label, path in
             (t.split("=", 1) for t in (args.tree or [f"this={HERE}"]))}

    from playwright.sync_api import sync_playwright
    from tests.helpers.report import make_report_run

    browser_path = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser_path is None:
        sys.exit("no chromium on the PATH (Debian: apt-get install chromium)")
    first: dict[str, list[float]] = {label: [] for label in trees}
    again: dict[str, list[float]] = {label: [] for label in trees}
    cold: dict[str, list[float]] = {label: [] for label in trees}
    warm: dict[str, list[float]] = {label: [] for label in trees}
    agreement: dict[str, list[float]] = {label: [] for label in trees}
    address: dict[str, list[float]] = {label: [] for label in trees}
    with tempfile.TemporaryDirectory() as folder:
        layout = make_report_run(Path(folder) / "run", population=16, generations=PAGE + 1,
                                 person_ranked=(0, 1, 2), size=(320, 240))
        before = loadavg()
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=browser_path, args=ARGS)
            for _ in range(args.rounds):
                for label, tree in trees.items():
                    for made in (False, True):
                        if not made:  # a run the studio never showed: no sheet on disk, no taste model
                            shutil.rmtree(layout.thumbnails_dir(PAGE), ignore_errors=True)
                            layout.taste_file.unlink(missing_ok=True)
                        process, url, printed = start(tree, layout.root)
                        address[label].append(printed)
                        try:
                            times, shown = load(browser, url, agreement=True)
                            (again if made else first)[label].extend(times)
                            if shown is not None and not made:
                                agreement[label].append(shown)
                            if made:
                                for _ in range(WARM):
                                    empty, _ = load(browser, url)
                                    cold[label].extend(empty)
                                cached, _ = load(browser, url, 2)
                                warm[label].append(cached[1])
                        finally:
                            process.terminate()
                            process.wait(30)
            browser.close()
        after = loadavg()
    print(f"studio page of 16 pictures of 320x240 in headless Chromium, navigation to load event, "
          f"{args.rounds} rounds; load average before {before}, after {after}")
    for label, tree in trees.items():
        print(f"{label} ({tree}):")
        print(f"  from the command to its address printed: {figures(address[label])}")
        print(f"  first page right after start, no sheet on disk: {figures(first[label])}")
        print(f"  first page right after a restart (sheets made): {figures(again[label])}")
        print(f"  warm, the browser's cache empty: {figures(cold[label])}")
        print(f"  warm, the browser's cache filled: {figures(warm[label])}")
        if agreement[label]:
            print(f"  the agreement line shown (fetched after the page), from navigation: {figures(agreement[label])}")


if __name__ == "__main__":
    main()
