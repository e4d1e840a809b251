"""The browser the page tests open their pages in."""

from __future__ import annotations

import shutil

import pytest


def find_chromium(page: str) -> str:
    """The path of a Chromium to open ``page`` in; skips the test (saying so) when there is none."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    reason = f"no chromium on the PATH (Debian: apt-get install chromium); the {page} was not opened"
    print(reason)
    pytest.skip(reason)
