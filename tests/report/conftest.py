"""Fixtures of the report tests (the reported run they share with the export tests: tests/conftest.py)."""

from __future__ import annotations

import pytest

from terravolve.core.paths import Layout
from tests.helpers.report import make_report_run


@pytest.fixture(scope="module")
def history_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """Three generations: 0 ranked by gcf, 1 by a person (top three), 2 not bred from."""
    return make_report_run(tmp_path_factory.mktemp("history") / "run", population=8, generations=3)
