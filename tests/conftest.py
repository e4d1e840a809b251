"""Fixtures several test packages share: the CLI runner, a run folder, the shipped profiles, and a
reported run (each package's own fixtures: its conftest.py)."""

from __future__ import annotations

import fcntl
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import settings

# No test asserts how long an example takes: the machine is shared, and at a load of 20 an
# example of a few milliseconds took 580 ms (hypothesis's deadline, 200 ms, failed the test).
settings.register_profile("terravolve", deadline=None)
settings.load_profile("terravolve")

from terravolve.core.paths import Layout
from terravolve.model.profile import Profile, load_profile
from terravolve.report.build import write_report
from terravolve.run.settings import init_run
from tests.helpers.report import make_report_run


@pytest.fixture(scope="session", autouse=True)
def user_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The user's cache (POV-Ray's version, compiled templates: core.paths.user_cache_dir) is the
    session's own, for the tests' commands and the commands they start."""
    folder = tmp_path_factory.mktemp("user-cache")
    before = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(folder)
    yield folder
    if before is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = before


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.fixture
def run_root(tmp_path: Path) -> Path:
    """A run folder with a 16-genome generation 0 of experiment1, seed 7."""
    root = tmp_path / "run"
    init_run(root, "experiment1", 16, 7)
    return root


@pytest.fixture(scope="session")
def experiment1() -> Profile:
    return load_profile("experiment1")


@contextmanager
def session_lock(tmp_path_factory: pytest.TempPathFactory, name: str) -> Iterator[Path]:
    """Hold a lock shared by the session's pytest-xdist workers (a file lock in their common
    folder); yields that folder."""
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    with open(shared / f"{name}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file is closed
        yield shared


@pytest.fixture(scope="session")
def reported_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """16 genomes, 3 generations: 0 ranked by gcf, 1 by a person (top three), 2 not bred from.

    Made and reported once a session for every module of report and export tests: they only
    read it, and change copies of it (``own_run``). Under pytest-xdist the workers share one:
    the first to need it makes it in the session's common folder under a file lock, the others
    wait for it there (each test still runs on whichever worker is free).
    """
    with session_lock(tmp_path_factory, "reported-run") as shared:
        root = shared / "reported-run" / "run"
        made = root.parent / "made"
        if not made.exists():
            shutil.rmtree(root.parent, ignore_errors=True)  # a worker that died making it
            layout = make_report_run(root, population=16, generations=3)
            write_report(layout)
            made.touch()
    return Layout(root)


@pytest.fixture
def loky_alone(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The test's loky pools are the only ones of the session meanwhile: every loky map sweeps
    what dead commands left in /dev/shm (render.backends.sweep_shared_memory), so another
    worker's map would sweep what a test leaves there to look at."""
    with session_lock(tmp_path_factory, "loky"):
        yield


@pytest.fixture
def own_run(reported_run: Layout, tmp_path: Path) -> Layout:
    """A copy of ``reported_run``, reported again, to change."""
    target = tmp_path / "run"
    shutil.copytree(reported_run.root, target)
    layout = Layout(target)
    write_report(layout)
    return layout


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A test given a browser (the studio's ``browser`` fixture) opens pages in Chromium: marked
    ``browser``, so that ``make check`` can leave it out."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.browser)
