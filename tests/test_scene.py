"""Tests of terravolve.render.scene: genome → POV-Ray scene text, and what POV-Ray makes of it."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from conftest import TINY, make_genome
from terravolve.genes import CODE_MAX, GENE_NAMES
from terravolve.genome import random_genomes
from terravolve.genome_xml import write_genome
from terravolve.paths import Layout, templates_dir
from terravolve.profile import Profile
from terravolve.render import scene
from terravolve.render.generation import plan_jobs, run_jobs
from terravolve.render.scene import QUALITIES, TEMPLATE_NAME, format_number, scene_text, scene_values, write_scenes

GOLDEN = Path(__file__).parent / "golden" / "landscape-draft.pov"
#: Mean absolute difference (0..255 per channel) two pictures must exceed to
#: count as visibly different. Renders are deterministic, so the noise floor is
#: exactly 0; 2.0 is, for instance, a tenth of the picture changing by 20 levels,
#: which the eye sees at once. The weakest single-gene effects measure about 4.5.
VISIBLE = 2.0


def golden_genome(profile: Profile):
    """A fixed genome with every gene set to a different code."""
    codes = {name: (37 * i + 11) % (CODE_MAX + 1) for i, name in enumerate(GENE_NAMES)}
    return make_genome(profile, "g0003-07", **codes)


def test_golden_scene(experiment1: Profile) -> None:
    text = scene_text(golden_genome(experiment1), "draft")
    if os.environ.get("TERRAVOLVE_UPDATE_GOLDEN"):
        GOLDEN.write_text(text, encoding="utf-8")
    assert text == GOLDEN.read_text(encoding="utf-8"), \
        "scene text changed: check the pictures, then rerun with TERRAVOLVE_UPDATE_GOLDEN=1"


def test_template_gets_every_variable(experiment1: Profile) -> None:
    import jinja2
    from jinja2 import meta

    env = jinja2.Environment()
    source = (templates_dir() / TEMPLATE_NAME).read_text(encoding="utf-8")
    wanted = meta.find_undeclared_variables(env.parse(source)) - {"slice"}
    given = set(scene_values(golden_genome(experiment1), "draft"))
    assert wanted <= given
    assert given - wanted == set(), "values the template never uses"


def test_scene_holds_no_genome_text(experiment1: Profile) -> None:
    genome = golden_genome(experiment1)
    text = scene_text(genome, "draft")
    assert genome.id not in text and genome.profile not in text
    # every value is code-formatted: no exponents, no Python reprs
    assert not re.search(r"\d[eE][+-]?\d", text)
    assert "None" not in text and "nan" not in text.lower()


def test_scene_is_deterministic_and_the_same_at_every_quality(experiment1: Profile) -> None:
    """A draft previews its final picture: only POV-Ray's anti-aliasing differs."""
    genome = golden_genome(experiment1)
    assert scene_text(genome, "draft") == scene_text(genome, "draft")
    assert scene_text(genome, "draft") == scene_text(genome, "final")


def test_unknown_quality_is_refused(experiment1: Profile) -> None:
    from terravolve.errors import SettingsError

    with pytest.raises(SettingsError, match="unknown quality"):
        scene_text(golden_genome(experiment1), "ultra")


@pytest.mark.parametrize("value, text", [(0.0, "0"), (-0.0, "0"), (1e-7, "0.0000001"), (1e8, "100000000"),
                                         (12.5, "12.5"), (-3.0, "-3"), (2 / 3, "0.666667")])
def test_format_number(value: float, text: str) -> None:
    assert format_number(value) == text


def test_write_scenes_only_when_changed(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    genomes = random_genomes(experiment1, 0, 3, seed=4)
    for genome in genomes:
        write_genome(genome, layout.generation_dir(0))
    first = write_scenes(layout, 0)
    assert [p.name for p in first] == ["g0000-00.pov", "g0000-01.pov", "g0000-02.pov"]
    stamps = [p.stat().st_mtime_ns for p in first]
    os.utime(first[0], ns=(1, 1))  # an old file with the right text is not rewritten either
    again = write_scenes(layout, genomes)
    assert again == first
    assert [p.stat().st_mtime_ns for p in again][1:] == stamps[1:]
    assert first[0].stat().st_mtime_ns == 1
    assert not list(layout.render_dir(0).glob(".*tmp"))


def test_an_edited_scene_is_written_anew_from_its_genome(tmp_path: Path, experiment1: Profile) -> None:
    from terravolve.render.generation import plan_jobs

    layout = Layout(tmp_path)
    genome = random_genomes(experiment1, 0, 1, seed=4)[0]
    write_genome(genome, layout.generation_dir(0))
    [scene] = write_scenes(layout, 0)
    scene.write_text("// edited by hand\n", encoding="utf-8")
    os.utime(scene, ns=(2**62, 2**62))  # newer than the genome and the template: still not trusted
    write_scenes(layout, 0)
    assert scene.read_text(encoding="utf-8") == scene_text(genome, "draft")
    scene.write_text("// edited by hand\n", encoding="utf-8")
    [job] = plan_jobs(layout, [genome], (48, 36))
    assert job.text == scene_text(genome, "draft") == scene.read_text(encoding="utf-8")


def _pixels(path: Path) -> np.ndarray:
    return oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8).astype(np.float64)


@pytest.mark.povray
@pytest.mark.slow
def test_every_gene_is_visible(tmp_path: Path, experiment1: Profile) -> None:
    """Each gene alone at its minimum and maximum gives visibly different pictures.

    The base genome sits mid-range with sparse clouds (cloud_mix a quarter)
    so that the ground colours are in sunlight, and its water high enough
    (code 190) that there is water in view for the water genes to show on. The sun's heading is an
    angle, where the minimum 0 and maximum 360 are the same sun, so it is
    compared at 0 and 180 degrees.
    """
    base = {"cloud_mix": 64, "water_level": 190}
    genomes = [make_genome(experiment1, "g0000-00", **base)]
    pairs: dict[str, tuple[str, str]] = {}
    for name in GENE_NAMES:
        high = 128 if name == "sun_heading" else CODE_MAX
        ids = []
        for code in (0, high):
            gid = f"g0000-{len(genomes):02d}"
            genomes.append(make_genome(experiment1, gid, **{**base, name: code}))
            ids.append(gid)
        pairs[name] = (ids[0], ids[1])
    layout = Layout(tmp_path)
    summary = run_jobs(plan_jobs(layout, genomes, TINY), progress=False)
    assert summary.failed == []
    differences = {
        name: float(np.abs(_pixels(layout.picture_file(a)) - _pixels(layout.picture_file(b))).mean())
        for name, (a, b) in pairs.items()}
    invisible = {name: round(d, 2) for name, d in differences.items() if d <= VISIBLE}
    assert invisible == {}, f"genes without a visible effect: {invisible}"


#: POV-Ray's report of a slice's steepest slope against its max_gradient.
GRADIENT_REPORT = re.compile(r"Line: (\d+)\s+Shutdown Warning: The maximum gradient found was ([0-9]+\.[0-9]+)")


@pytest.mark.povray
@pytest.mark.slow
def test_max_gradient_bounds_the_steepest_slope(tmp_path: Path, experiment1: Profile,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """Every slice's max_gradient stays 5 % above the steepest slope POV-Ray finds.

    POV-Ray's own "holes" warning is no proof: it compares against the slopes
    its search met, and a search held back by a low max_gradient meets gentle
    ones. So these scenes are rendered with every terrain bound inflated (the
    search then samples densely and POV-Ray reports each slice's steepest
    slope), and the reports are held against the real bounds. Random genomes
    (the terrain genes are the same in both profiles) plus the extremes, at
    200 x 150. With scene.SLICE_MARGINS the steepest reaches 0.88 of its
    max_gradient (a near slice, where the camera's term dominates); with every
    margin 15 % smaller it reaches 0.99 and this test fails.
    """
    genomes = random_genomes(experiment1, 0, 16, seed=31)
    genomes.append(make_genome(experiment1, "g0000-16", terrain_height=CODE_MAX, terrain_spikes=CODE_MAX,
                               sun_elevation=3))
    genomes.append(make_genome(experiment1, "g0000-17", terrain_height=CODE_MAX, terrain_spikes=0))
    size = (200, 150)
    bounds = {}
    for genome in genomes:
        values = scene_values(genome, "draft")
        bounds[genome.id] = [float(s["terrain_gradient"]) for s in values["terrain_slices"]]  # type: ignore[attr-defined]
    real = scene.terrain_gradient
    monkeypatch.setattr(scene, "terrain_gradient", lambda *args: 3.0 * real(*args) + 1.0)
    layout = Layout(tmp_path)
    summary = run_jobs(plan_jobs(layout, genomes, size), progress=False)
    assert summary.failed == []
    steepness = scene.camera_steepness(*size)
    ratios = {}
    for genome in genomes:
        text = layout.scene_file(genome.id).read_text(encoding="utf-8")
        lines = [n for n, line in enumerate(text.splitlines(), 1) if line.lstrip().startswith("function { y - Height")]
        found = {int(line): float(slope) for line, slope in GRADIENT_REPORT.findall(
            layout.log_file(genome.id).read_text(encoding="utf-8"))}
        assert set(found) <= set(lines)
        ratios[genome.id] = [found[line] / (steepness + bound)
                             for line, bound in zip(lines, bounds[genome.id]) if line in found]
    assert sum(len(r) for r in ratios.values()) >= 3 * len(genomes), "POV-Ray reported too few slopes"
    steep = {gid: [round(r, 3) for r in rs] for gid, rs in ratios.items() if max(rs) > 0.95}
    assert steep == {}


def test_quality_presets() -> None:
    assert set(QUALITIES) == {"draft", "final"}
    draft, final = QUALITIES["draft"], QUALITIES["final"]
    assert draft.antialias is None and final.antialias is not None
    assert draft.declarations() == final.declarations()
