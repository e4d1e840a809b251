"""The built wheel and sdist: what they carry, and a tiny run from a folder outside the tree.

The wheel is built the way a user builds it (``python -m build``: the sdist, then the
wheel from the unpacked sdist) from a copy of the project's sources, installed without
its dependencies into a throwaway virtual environment (they come from this one's
site-packages, added as a plain path, so the checkout's editable install is not seen),
and used from an empty folder.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

import terravolve

pytestmark = [pytest.mark.slow, pytest.mark.povray]
PROJECT = Path(__file__).resolve().parents[2]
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


def one(folder: Path, pattern: str) -> Path:
    found = sorted(folder.glob(pattern))
    assert len(found) == 1, found
    return found[0]


def test_the_wheel_and_sdist_carry_templates_profiles_readme_and_licence(dist: Path) -> None:
    wheel = zipfile.ZipFile(one(dist, "terravolve-*.whl")).namelist()
    for name in ("terravolve/templates/landscape.pov.j2", "terravolve/templates/gallery.html.j2",
                 "terravolve/profiles/experiment1.toml", "terravolve/profiles/experiment2.toml",
                 "terravolve/py.typed", "terravolve/cli/__init__.py", "terravolve/render/scene.py"):
        assert name in wheel
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in wheel)
    metadata = zipfile.ZipFile(one(dist, "terravolve-*.whl")).read(
        next(n for n in wheel if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: MIT" in metadata
    assert f"Version: {terravolve.__version__}" in metadata
    assert "Keywords:" in metadata and "Classifier: Topic :: Artistic Software" in metadata
    assert "# Terravolve" in metadata  # the README is the long description
    with tarfile.open(one(dist, "terravolve-*.tar.gz")) as sdist:
        names = {n.split("/", 1)[1] for n in sdist.getnames() if "/" in n}
    for name in ("README.md", "LICENSE", "templates/landscape.pov.j2", "genomes/profiles/experiment1.toml",
                 "pipeline/terravolve/__init__.py"):
        assert name in names


def clean_env() -> dict[str, str]:
    """This process's environment without what would point Python at the checkout."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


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


def test_a_tiny_run_from_an_empty_folder_outside_the_tree(venv: Path, tmp_path: Path) -> None:
    command = str(venv / "bin" / "terravolve")
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    env = clean_env()

    def run(*args: str) -> str:
        result = subprocess.run([command, *args], cwd=folder, env=env, capture_output=True,
                                text=True, timeout=600)
        assert result.returncode == 0, f"terravolve {' '.join(args)}: {result.stderr}"
        return result.stdout

    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import terravolve; print(terravolve.__file__)"],
                           cwd=folder, env=env, capture_output=True, text=True, check=True).stdout
    assert str(venv) in where and str(PROJECT) not in where
    assert terravolve.__version__ in run("--version")
    run("init", "--population", "4", "--seed", "3")
    run("render", "--size", "40x30", "--jobs", "2")
    run("score")
    run("evolve", "--generations", "1", "--measure", "gcf", "--size", "40x30", "--jobs", "2")
    run("report")
    assert (folder / "renders" / "report" / "index.html").is_file()
    pictures = sorted((folder / "renders" / "gen-0001").glob("g0001-*.png"))
    assert len(pictures) == 4
    out = run("gcf", str(pictures[0]))
    assert float(out.split("\t")[1]) > 0
