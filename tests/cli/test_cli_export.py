"""Tests of ``terravolve export`` and ``terravolve keep`` (click's CliRunner, real POV-Ray)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from terravolve.core.images import image_size
from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


def test_export_renders_a_final_picture_named_by_id_size_and_quality(
        exported: tuple[Path, dict[str, Any]]) -> None:
    root, answer = exported
    picture = root / "exports" / "g0000-01-64x48-final.png"
    assert answer["files"] == {"g0000-01": str(Layout(root).export_file("g0000-01", (64, 48), "final"))}
    assert answer["counts"]["rendered"] == 1
    assert image_size(picture) == (64, 48)
    assert (root / "exports" / ".work" / "g0000-01-64x48-final.key").is_file()
    # the run's own pictures and settings are left alone
    assert not Layout(root).picture_file("g0000-01").exists()
    from terravolve.run.settings import read_settings

    assert read_settings(Layout(root)).size is None


def test_a_second_export_is_cached(exported: tuple[Path, dict[str, Any]]) -> None:
    root, _ = exported
    picture = root / "exports" / "g0000-01-64x48-final.png"
    before = picture.stat().st_mtime_ns
    result = invoke("export", "g0000-01", "--root", root, "--size", "64x48", "--json")
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert [p["status"] for p in answer["pictures"]] == ["cached"]
    assert picture.stat().st_mtime_ns == before


@pytest.mark.parametrize("ids", [["g0007-01"], ["g0000-01", "g0000-09"]])
def test_an_unknown_id_is_exit_3_on_one_line_naming_it(exported: tuple[Path, dict[str, Any]],
                                                       ids: list[str]) -> None:
    root, _ = exported
    result = invoke("export", *ids, "--root", root, "--size", "64x48")
    assert result.exit_code == 3
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and ids[-1] in lines[0] and lines[0].startswith("terravolve: error:")


def test_export_refuses_what_is_no_id(exported: tuple[Path, dict[str, Any]]) -> None:
    root, _ = exported
    result = invoke("export", "../etc/passwd", "--root", root)
    assert result.exit_code == 3 and "not a genome id" in result.output


def test_export_defaults_to_1920x1080_final() -> None:
    from terravolve.cli.export import export
    from terravolve.cli.options import EXPORT_QUALITY_NAME, EXPORT_SIZE_TEXT
    from terravolve.render.settings import EXPORT_QUALITY, EXPORT_SIZE

    assert EXPORT_SIZE_TEXT == "1920x1080" and EXPORT_SIZE == (1920, 1080)
    assert EXPORT_QUALITY_NAME == EXPORT_QUALITY == "final"
    defaults = {p.name: p.default for p in export.params}
    assert defaults["size"] == EXPORT_SIZE_TEXT and defaults["quality"] == EXPORT_QUALITY_NAME
    assert {"jobs", "timeout", "no_sandbox", "backend", "scheduler"} <= set(defaults)


def test_keep_writes_lists_and_removes_favourites(tmp_path: Path) -> None:
    root = tmp_path / "run"
    init_run(root, "experiment1", 4, 5)
    keep_file = root / "renders" / "keep.txt"
    result = invoke("keep", "--root", root)
    assert result.exit_code == 0 and "no favourites" in result.output
    assert invoke("keep", "g0000-02", "1-g0000-00.png", "--root", root).exit_code == 0
    assert invoke("keep", "g0000-02", "--root", root).exit_code == 0  # once only
    lines = [line for line in keep_file.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    assert lines == ["g0000-02", "g0000-00"]
    assert invoke("keep", "--root", root).output.split() == ["g0000-02", "g0000-00"]
    assert invoke("keep", "--remove", "g0000-02", "--root", root).exit_code == 0
    listed = json.loads(invoke("keep", "--root", root, "--json").output)
    assert listed["kept"] == ["g0000-00"]
    unknown = invoke("keep", "g0000-09", "--root", root)
    assert unknown.exit_code == 3 and "g0000-09" in unknown.output
    assert invoke("keep", "--remove", "--root", root).exit_code == 2
