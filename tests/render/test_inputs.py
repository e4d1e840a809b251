"""Tests of terravolve.render.inputs: an unchanged genome's picture is told up to date without its
scene, and whatever its scene is made of, changed, renders it again (the real POV-Ray, tiny)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from terravolve.core import templates as core_templates
from terravolve.core.paths import Layout, templates_dir
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.render import inputs
from terravolve.render.generation import render_generation
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings
from terravolve.run.settings import init_run
from tests.helpers.runs import TINY

RENDERED, CACHED = RenderStatus.RENDERED, RenderStatus.CACHED


def _render(layout: Layout) -> dict[str, RenderStatus]:
    summary = render_generation(layout, 0, settings=RenderSettings(TINY, jobs=2), progress=False)
    summary.raise_for_failures()
    return {record.id: record.status for record in summary.records}


@pytest.mark.povray
def test_an_unchanged_genome_is_told_without_its_scene_and_a_changed_one_renders_again(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 4)
    first, second, third = ids = layout.genome_ids(0)
    assert set(_render(layout).values()) == {RENDERED}
    def scenes() -> dict[str, tuple[int, int]]:
        return {gid: (layout.scene_file(gid).stat().st_ino, layout.scene_file(gid).stat().st_mtime_ns) for gid in ids}

    written = scenes()
    assert _render(layout) == dict.fromkeys(ids, CACHED)
    assert scenes() == written  # no scene was generated (a scene is written atomically: a new file)
    # an edited scene is not taken as the picture's: written again from the genome, the ordinary way
    text = layout.scene_file(first).read_text(encoding="utf-8")
    layout.scene_file(first).write_text(text + "// edited\n", encoding="utf-8")
    assert _render(layout) == dict.fromkeys(ids, CACHED)
    assert layout.scene_file(first).read_text(encoding="utf-8") == text

    # a changed genome: one evolved gene one code up (or down)
    genome = read_genome(layout.genome_file(first))
    index = next(i for i, spec in enumerate(genome.specs) if not spec.static)
    codes = list(genome.codes)
    codes[index] += 1 if codes[index] < 255 else -1
    write_genome(genome.derive(first, codes, genome.origin), layout.generation_dir(0))
    assert _render(layout) == {first: RENDERED, second: CACHED, third: CACHED}

    # a changed slope: the second's kept slopes lowered bound its search tighter, a new scene
    record = json.loads(layout.inputs_file(second).read_text())
    assert record["slopes"] is not None  # experiment1's terrains are measured
    slopes_file = layout.slopes_file(record["slopes_key"])
    slopes_file.write_text(json.dumps({"format": 1, "slopes": [0.5 * s for s in record["slopes"]]}) + "\n")
    assert _render(layout) == {first: CACHED, second: RENDERED, third: CACHED}

    # a picture renamed with a rank is still told up to date, under its name
    renamed = layout.picture_file(third).with_name(f"1-{third}.png")
    layout.picture_file(third).rename(renamed)
    summary = render_generation(layout, 0, settings=RenderSettings(TINY, jobs=2), progress=False)
    assert {r.id: (r.status, r.message) for r in summary.records}[third] == (CACHED, f"kept as {renamed.name}")

    # a changed picture (not a whole PNG) renders again
    layout.picture_file(first).write_bytes(layout.picture_file(first).read_bytes()[:-20])
    assert _render(layout)[first] == RENDERED


@pytest.mark.povray
def test_a_changed_scene_template_renders_every_picture_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                               ) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 5)
    assert set(_render(layout).values()) == {RENDERED}
    assert set(_render(layout).values()) == {CACHED}
    changed = tmp_path / "templates"
    shutil.copytree(templates_dir(), changed)
    landscape = changed / "landscape.pov.j2"
    landscape.write_text(landscape.read_text() + "// the template changed\n")

    def caches_cleared() -> None:
        core_templates.template_environment.cache_clear()
        inputs.code_identity.cache_clear()

    caches_cleared()
    try:
        with monkeypatch.context() as patched:
            for module in (core_templates, inputs):
                patched.setattr(module, "templates_dir", lambda: changed)
            assert set(_render(layout).values()) == {RENDERED}
            assert layout.scene_file(layout.genome_ids(0)[0]).read_text().endswith("// the template changed\n")
            assert set(_render(layout).values()) == {CACHED}
    finally:
        caches_cleared()
    # the shipped template again: rendered again
    assert set(_render(layout).values()) == {RENDERED}
