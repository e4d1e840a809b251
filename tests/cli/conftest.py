"""Fixtures of the command-line tests: small runs for the commands to work on, an export made by
the CLI, and two synthetic pictures to measure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke
from tests.helpers.pictures import checkerboard, noise, ramp
from tests.helpers.report import make_report_run
from tests.helpers.runs import make_run


@pytest.fixture
def init_root(tmp_path: Path) -> Path:
    """A run folder of 3 genomes, seed 8, made by ``terravolve init``."""
    root = tmp_path / "run"
    result = invoke("init", "--root", str(root), "--population", "3", "--seed", "8")
    assert result.exit_code == 0, result.output
    return root


@pytest.fixture
def run_of_eight(tmp_path: Path) -> Layout:
    """A run of 8 genomes, seed 11, for the ga and rank commands."""
    return make_run(tmp_path / "run", population=8, seed=11)


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """A run of 3 genomes in generation 0 and an empty generation 1; g0000-01 exported at 64x48
    final (the module's one render, one POV-Ray on two threads), with the JSON printed."""
    root = tmp_path_factory.mktemp("export") / "run"
    layout, _, _ = init_run(root, "experiment1", 3, 5)
    layout.generation_dir(1).mkdir()  # the export takes a genome of any generation, not the latest's
    result = invoke("export", "g0000-01", "--root", root, "--size", "64x48", "--jobs", "2", "--json")
    assert result.exit_code == 0, result.output
    return root, json.loads(result.output)


@pytest.fixture()
def images(tmp_path: Path) -> list[Path]:
    paths = [tmp_path / "board.png", tmp_path / "ramp.png"]
    write_png(paths[0], checkerboard(2, 40, 60))
    write_png(paths[1], ramp(40, 60))
    return paths


@pytest.fixture(scope="module")
def small_report_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    return make_report_run(tmp_path_factory.mktemp("cli-report") / "run", population=6,
                           generations=2)


@pytest.fixture()
def noise_run(tmp_path: Path) -> tuple[Layout, list[str]]:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, seed=9)
    ids = [p.stem for p in layout.genome_files(0)]
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), noise(i, (24, 32, 3)) // (i + 1))
    return layout, ids


@pytest.fixture()
def spaced_root(tmp_path: Path) -> Path:
    init_run(tmp_path / "my run", "experiment1", 5, 2)
    return tmp_path / "my run"
