"""Helpers of the tests that need a run: small runs, genomes, placeholder pictures, rankings by
renaming, tagging and rating, and scores tables."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.paths import Layout
from terravolve.model.genome import Genome
from terravolve.model.profile import Profile
from terravolve.render.job import RenderJob, RenderSummary
from terravolve.run.settings import init_run

TAGS = "user.xdg.tags"
RATING = "user.baloo.rating"
#: The population of the run the branch tests branch from.
BRANCH_POPULATION = 6
TINY = (48, 36)  # width, height of the renders of the POV-Ray tests
#: A run and its placeholder pictures by id.
PlacedRun = tuple[Layout, dict[str, Path]]
#: A rendered generation: its run, the jobs planned and what rendering them did.
Rendered = tuple[Layout, tuple[list[RenderJob], RenderSummary]]


def make_run(root: Path, population: int = 8, profile: str = "experiment1", seed: int = 1) -> Layout:
    """A run folder with a random generation 0."""
    layout, _, _ = init_run(root, profile, population, seed)
    return layout


def root_args(layout: Layout) -> list[str | Path]:
    """The ``--root`` arguments of a command on ``layout``."""
    return ["--root", layout.root]


def place_pictures(layout: Layout, generation: int = 0, *, grey_step: int | None = None) -> dict[str, Path]:
    """A picture per genome, by id in the order of the ids: placeholder bytes (for what reads
    only names and xattrs), or with ``grey_step`` a real 48x36 PNG, flat at grey
    ``grey_step`` times the genome's index (for what reads pixels)."""
    from terravolve.core.images import write_png

    folder = layout.render_dir(generation)
    folder.mkdir(parents=True, exist_ok=True)
    pictures = {}
    for number, gid in enumerate(layout.genome_ids(generation)):
        path = folder / f"{gid}.png"
        if grey_step is None:
            path.write_bytes(b"\x89PNG placeholder")
        else:
            write_png(path, np.full((36, 48, 3), grey_step * number, dtype=np.uint8))
        pictures[gid] = path
    return pictures


def rename(picture: Path, prefix: str) -> Path:
    """Rank a picture the way a user does in a file manager: rename it."""
    target = picture.with_name(prefix + picture.name)
    picture.rename(target)
    return target


def set_xattr(path: Path, name: str, value: str) -> None:
    """Set an extended attribute, skipping the test where the filesystem has none."""
    if not hasattr(os, "setxattr"):
        pytest.skip("this platform has no extended attributes (os.setxattr)")
    try:
        os.setxattr(path, name, value.encode("utf-8"))
    except OSError as exc:
        if exc.errno in (errno.ENOTSUP, errno.EOPNOTSUPP, errno.EPERM):
            reason = f"the filesystem of {path.parent} has no user extended attributes ({exc.strerror})"
            print(reason)
            pytest.skip(reason)
        raise


def write_scores(layout: Layout, generation: int, scores: dict[str, float], measure: str = "gcf",
                 other: dict[str, float] | None = None) -> Path:
    """A real scores.tsv whose ``measure`` column holds ``scores`` (the other measure: ``other``)."""
    from terravolve.score.scores import build_table, format_scores

    ids = list(scores)
    second = "kolmogorov" if measure == "gcf" else "gcf"
    raw = {measure: [scores[g] for g in ids], second: [(other or scores)[g] for g in ids]}
    path = layout.scores_file(generation)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(format_scores(build_table(generation, measure, ids, raw)), encoding="utf-8")
    return path


def make_genome(profile: Profile, gid: str, code: int = 128, **codes: int) -> Genome:
    """A genome with every evolved gene at ``code`` except the ones named."""
    unknown = set(codes) - set(profile.gene_names)
    assert not unknown, unknown
    values = tuple(0 if spec.static else codes.get(spec.name, code) for spec in profile.specs)
    generation = int(gid[1:5])
    return Genome(gid, generation, profile.name, profile.specs, values)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes, to prove nothing changed."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}
