"""Helpers of the studio tests: the token the test studios are served with, and the browser."""

from __future__ import annotations

from tests.helpers.browser import find_chromium

TOKEN = "test-token"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium() -> str:
    """The Chromium the studio's browser tests open it in (skips the test when there is none)."""
    return find_chromium("studio")
