"""Helpers of the whole-project tests: the project's folder, a clean environment to install it
in, and a small painted run."""

from __future__ import annotations

import os
from pathlib import Path

from terravolve.core.paths import Layout
from tests.helpers.runs import make_run, place_pictures

#: The project's folder (the checkout: pyproject.toml, Makefile, pipeline/, tests/).
PROJECT = Path(__file__).resolve().parents[2]


def one(folder: Path, pattern: str) -> Path:
    """The one file in ``folder`` that matches ``pattern`` (asserts there is exactly one)."""
    found = sorted(folder.glob(pattern))
    assert len(found) == 1, found
    return found[0]


def clean_env() -> dict[str, str]:
    """This process's environment without what would point Python at the checkout."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


def painted_run(root: Path) -> Layout:
    """A run of 4 genomes with flat pictures, ranked in id order."""
    layout = make_run(root, population=4, seed=8)
    place_pictures(layout, grey_step=50)
    layout.person_ranking_file(0).write_text("\n".join(layout.genome_ids(0)) + "\n", encoding="utf-8")
    return layout
