"""Fixtures of the export tests: a small run, and a height map and a fly-over made by the CLI."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


@pytest.fixture
def small(tmp_path: Path) -> Layout:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 5)
    return layout


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[Layout, dict[str, Any]]:
    """A run of 3 genomes; a 1 s fly-over of g0000-01 at 4 fps, 64x48 draft, made by the CLI."""
    root = tmp_path_factory.mktemp("flyover") / "run"
    layout, _, _ = init_run(root, "experiment1", 3, 5)
    result = invoke("export", "g0000-01", "--flyover", "1", "--fps", "4", "--root", root,
                    "--size", "64x48", "--quality", "draft", "--jobs", "2", "--json")
    assert result.exit_code == 0, result.output
    return layout, json.loads(result.output)


@pytest.fixture(scope="module")
def mapped(tmp_path_factory: pytest.TempPathFactory) -> tuple[Layout, dict[str, Any]]:
    """A run of 3 genomes; g0000-02's height map at 64x48 (with its GeoTIFF and .r16), made by the CLI, with its JSON."""
    root = tmp_path_factory.mktemp("heightmap") / "run"
    layout, _, _ = init_run(root, "experiment1", 3, 5)
    result = invoke("export", "g0000-02", "--heightmap", "--geotiff", "--r16", "--root", root, "--size", "64x48",
                    "--json")
    assert result.exit_code == 0, result.output
    return layout, json.loads(result.output)
