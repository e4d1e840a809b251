"""Fixtures of the studio tests: painted runs, the studio app in a test client and served on a
port, and a browser."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest
from starlette.testclient import TestClient

from terravolve.core.paths import Layout
from terravolve.studio.app import create_app
from tests.helpers.report import make_report_run
from tests.helpers.studio import CHROMIUM_ARGS, TOKEN, chromium

if TYPE_CHECKING:
    from playwright.sync_api import Browser


@pytest.fixture(scope="module")
def painted(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """Two generations of 16 painted, scored pictures (no POV-Ray); generation 1 is not bred from."""
    return make_report_run(tmp_path_factory.mktemp("studio") / "run", population=16, generations=2)


@pytest.fixture
def studio_run(painted: Layout, tmp_path: Path) -> Layout:
    target = tmp_path / "run"
    shutil.copytree(painted.root, target)
    return Layout(target)


@pytest.fixture
def fresh(tmp_path: Path) -> Layout:
    """A run of three random genomes, nothing rendered yet."""
    from terravolve.run.settings import init_run

    layout, _, _ = init_run(tmp_path / "fresh", "experiment1", 3, 5)
    return layout


@pytest.fixture
def client(studio_run: Layout) -> Iterator[TestClient]:
    with TestClient(create_app(studio_run, TOKEN), base_url="http://127.0.0.1") as client:
        yield client


@pytest.fixture
def authed(client: TestClient) -> TestClient:
    assert client.get(f"/?token={TOKEN}").status_code == 200  # follows to the latest generation, sets the cookie
    return client


@pytest.fixture
def served(studio_run: Layout) -> Iterator[str]:
    """The studio of ``run`` on a free loopback port, served by uvicorn in a thread; yields its address."""
    from terravolve.studio.server import serving_in_thread, studio_url

    with serving_in_thread(create_app(studio_run, TOKEN)) as port:
        yield studio_url("127.0.0.1", port, TOKEN)


@pytest.fixture
def browser() -> Iterator[Browser]:
    browser_path = chromium()
    playwright_api = pytest.importorskip("playwright.sync_api")
    with playwright_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=browser_path, args=CHROMIUM_ARGS)
        try:
            yield launched
        finally:
            launched.close()
