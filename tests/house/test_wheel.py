"""The built wheel and sdist: what they carry, and a tiny run from a folder outside the tree.

The wheel is built the way a user builds it (``python -m build``: the sdist, then the
wheel from the unpacked sdist) from a copy of the project's sources, installed without
its dependencies into a throwaway virtual environment (they come from this one's
site-packages, added as a plain path, so the checkout's editable install is not seen),
and used from an empty folder.
"""

from __future__ import annotations

import subprocess
import tarfile
import zipfile
from pathlib import Path

import pytest

import terravolve
from tests.helpers.house import PROJECT, clean_env, one

pytestmark = [pytest.mark.slow, pytest.mark.povray]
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
