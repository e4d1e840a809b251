"""The house plan holds: the stage packages are layered as docs/architecture.md draws them
(the import contracts in pyproject.toml, checked by import-linter), and no module imports
itself through others."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp

ROOT = Path(__file__).resolve().parents[2]


def test_the_import_contracts_are_kept() -> None:
    lint = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def test_no_module_imports_itself_through_others() -> None:
    graph = grimp.build_graph("terravolve")
    circles = [(module, imported) for module in sorted(graph.modules)
               for imported in sorted(graph.find_modules_directly_imported_by(module))
               if imported != module and graph.chain_exists(importer=imported, imported=module)]
    assert circles == []


def test_every_stage_is_a_package_and_the_top_level_holds_no_stage_module() -> None:
    package = ROOT / "pipeline" / "terravolve"
    top = sorted(p.name for p in package.glob("*.py"))
    assert top == ["__init__.py", "__main__.py"]
    stages = sorted(p.name for p in package.iterdir() if (p / "__init__.py").is_file())
    assert stages == ["cli", "core", "export", "ga", "model", "rank", "render", "report", "run", "score", "studio"]
