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


def quick_start() -> str:
    """The shell block of the README's "Quick start", as written there."""
    text = (PROJECT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Quick start\n", 1)[1].split("\n## ", 1)[0]
    return section.split("```sh\n", 1)[1].split("```", 1)[0]


def test_the_readme_s_quick_start_runs_verbatim_from_an_empty_folder(venv: Path, tmp_path: Path) -> None:
    """The README's pip quick start, line by line in bash, with the installed wheel's terravolve.

    Only the render size comes from the environment (TERRAVOLVE_RENDER_SIZE, which the
    README documents): the run then renders at 48x36 throughout, so the test stays quick.
    """
    script = quick_start()
    assert script.startswith("mkdir ") and "terravolve init" in script and "terravolve next" in script
    env = {**clean_env(), "PATH": f"{venv / 'bin'}:{clean_env()['PATH']}", "TERRAVOLVE_RENDER_SIZE": "48x36"}
    done = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", script], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    run = tmp_path / "my-landscapes"
    assert (run / "renders" / "report" / "index.html").is_file()
    assert sorted(p.name for p in (run / "genomes").iterdir() if p.is_dir()) == [f"gen-000{g}" for g in range(4)]
    assert len(list((run / "renders" / "gen-0003").glob("g0003-*.png"))) == 16
    assert 'size = "48x36"' in (run / "genomes" / "run.toml").read_text(encoding="utf-8")
    assert "ranked by you, first g0000-07" in done.stdout
