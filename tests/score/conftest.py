"""Fixtures of the score tests: a run with synthetic pictures of distinct measures."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from tests.helpers.pictures import distinct_picture
from tests.helpers.runs import make_run


@pytest.fixture()
def synthetic_run(tmp_path: Path) -> tuple[Layout, list[str]]:
    layout = make_run(tmp_path, population=6, seed=5)
    ids = layout.genome_ids(0)
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), distinct_picture(i))
    return layout, ids
