"""Helpers of the studio tests: the token the test studios are served with, and the browser."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from tests.helpers.browser import find_chromium

TOKEN = "test-token"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium() -> str:
    """The Chromium the studio's browser tests open it in (skips the test when there is none)."""
    return find_chromium("studio")


def wait_until(page: Any, function: str, timeout: float = 30.0, arg: object = None) -> Any:
    """Poll ``function`` (JavaScript, a function) in the page until it returns something truthy, and
    return that. Not Playwright's wait_for_function: that evals its text inside the page, which
    the studio's Content-Security-Policy (no 'unsafe-eval') forbids; evaluate() is not eval. A page
    that navigates meanwhile is asked again once the next one is there."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            found = page.evaluate(function, arg)
        except Exception as exc:  # the page navigated away under the call: ask the next one
            if "context was destroyed" not in str(exc) and "navigat" not in str(exc):
                raise
            found = None
        if found:
            return found
        if time.monotonic() > deadline:
            raise AssertionError(f"the page never satisfied {function}")
        time.sleep(0.05)


def start_studio(root: Path, log: Path, *args: str) -> tuple[subprocess.Popen[str], str]:
    """``terravolve studio --no-browser`` of ``root`` in its own process, its stderr into ``log``:
    the process and the first line it printed ("" when it ended without one)."""
    with log.open("w") as errors:
        process = subprocess.Popen([sys.executable, "-m", "terravolve", "studio", "--no-browser", "--root",
                                    str(root), *args], stdout=subprocess.PIPE, stderr=errors, text=True,
                                   env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert process.stdout is not None
    line = process.stdout.readline()
    if not line:
        process.wait(60)
    return process, line
