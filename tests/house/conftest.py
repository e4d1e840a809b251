"""Fixtures of the whole-project tests: the built wheel and sdist and a virtualenv with the wheel,
a run holding every kind of file, and a read-only run and a full disk (both need mount)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.house import PROJECT, clean_env, one, painted_run


@pytest.fixture(scope="module")
def scored_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """Four painted genomes, scored, one kept, reported: every kind of file a run holds."""
    layout, _, _ = init_run(tmp_path_factory.mktemp("battery") / "run", "experiment1", 4, 8)
    for n, gid in enumerate(layout.genome_ids(0)):
        write_png(layout.picture_file(gid), np.random.default_rng(n).integers(0, 255, (36, 48, 3), dtype=np.uint8))
    runner = CliRunner()
    for args in (["score", "0"], ["keep", "g0000-01"], ["rank", "0", "g0000-02", "g0000-01"], ["report"]):
        assert runner.invoke(cli, [*args, "--root", str(layout.root)]).exit_code == 0, args
    return layout


SOURCES = ("pyproject.toml", "README.md", "LICENSE", "pipeline", "templates", "genomes/profiles")


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sdist and the wheel, built from a clean copy of the sources."""
    work = tmp_path_factory.mktemp("build")
    source = work / "src"
    for name in SOURCES:
        target = source / name
        if (PROJECT / name).is_dir():
            shutil.copytree(PROJECT / name, target,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "*.toml.bak"))
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(PROJECT / name, target)
    out = work / "dist"
    result = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out),
                             str(source)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def venv(dist: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment with the wheel installed (not editable)."""
    env = tmp_path_factory.mktemp("venv") / "env"
    subprocess.run([sys.executable, "-m", "venv", str(env)], check=True, timeout=300)
    pip = subprocess.run([str(env / "bin" / "python"), "-m", "pip", "install", "-q", "--no-deps",
                          "--no-index", str(one(dist, "terravolve-*.whl"))],
                         capture_output=True, text=True, timeout=300, env=clean_env())
    assert pip.returncode == 0, pip.stderr
    site = Path(subprocess.run([str(env / "bin" / "python"), "-c",
                                "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True, env=clean_env()).stdout.strip())
    (site / "terravolve-test-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return env


def _mount(*args: str) -> bool:
    try:
        return subprocess.run(["mount", *args], capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _umount(path: Path) -> None:
    subprocess.run(["umount", str(path)], capture_output=True, timeout=30)


@pytest.fixture
def read_only_run(tmp_path: Path) -> Iterator[Layout]:
    """A run of 4 painted genomes, then bound read-only onto itself."""
    layout = painted_run(tmp_path / "run")
    folder = str(layout.root)
    if not (_mount("--bind", folder, folder) and _mount("-o", "remount,ro,bind", folder)):
        _umount(layout.root)
        pytest.skip("cannot bind-mount read-only here (needs root)")
    yield layout
    _umount(layout.root)


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 64 KiB tmpfs: room for a few genomes, not for a generation of 40."""
    folder = tmp_path / "disk"
    folder.mkdir()
    if not _mount("-t", "tmpfs", "-o", "size=64k", "tmpfs", str(folder)):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    yield folder
    _umount(folder)
