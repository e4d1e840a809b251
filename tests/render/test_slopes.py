"""Tests of terravolve.render.slopes: each genome's own slope bound, measured by POV-Ray, and its proof."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.model.genes import CODE_MAX
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.profile import load_profile
from terravolve.render import scene, slopes
from terravolve.render.generation import measure_slopes, plan_jobs, run_jobs
from terravolve.render.settings import RenderSettings
from tests.helpers.runs import make_genome
from tests.render.test_scene import GRADIENT_REPORT

#: The proof's pictures: small (the bound is the same at every size: see render/slopes.py).
PROOF_SIZE = (160, 120)
#: The margin cut this far, the proof must fail (the margin is what holds the steepest slopes).
CUT = 0.5
#: Some slopes, one per terrain slice.
SLOPES = tuple(0.1 * (k + 1) for k in range(len(scene.SLICE_EDGES) - 1))


def test_slice_rows_cover_every_slice_and_its_overlap() -> None:
    rows = slopes.slice_rows(266)
    step = scene.TERRAIN_DEPTH / 266
    assert len(rows) == len(scene.SLICE_EDGES) - 1
    for (first, last), edge, next_edge in zip(rows, scene.SLICE_EDGES, scene.SLICE_EDGES[1:], strict=False):
        near, far = max(0.0, edge - scene.SLICE_OVERLAP), min(scene.TERRAIN_DEPTH, next_edge + scene.SLICE_OVERLAP)
        # the rows' samples reach past the slice's box at both ends (or the map's edge)
        assert first == 0 or scene.TERRAIN_DEPTH - (first + 0.5) * step >= far
        assert last == 265 or scene.TERRAIN_DEPTH - (last + 0.5) * step <= near


def test_ray_steepness() -> None:
    assert scene.ray_steepness(1800.0, -1000.0, 600.0, 0.0) == 1.0
    # 2800 m down over 28 km: a slope of 0.1
    assert scene.ray_steepness(1800.0, -1000.0, 600.0, 28000.0) == pytest.approx(0.1 / (1.01 ** 0.5))
    # the mountains' top above the camera counts when it is the larger difference
    assert scene.ray_steepness(1800.0, 0.0, 31800.0, 30000.0) == pytest.approx(2 ** -0.5)


def test_without_slopes_the_scene_is_the_envelope_s() -> None:
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=3)[0]
    bounded = scene.scene_text(genome, "draft", SLOPES)
    assert scene.scene_text(genome, "draft") != bounded
    assert bounded.count("min(CameraSteepness, ") == len(scene.SLICE_EDGES) - 1
    assert "min(CameraSteepness, 1) + 0.1*min(" in bounded
    with pytest.raises(ValueError, match="slopes for"):
        scene.scene_text(genome, "draft", (0.1, 0.2))


def proof_genomes() -> list[Genome]:
    """Random genomes of every measured profile, and the extremes of the terrain genes."""
    genomes = []
    for seed, name in enumerate(("landscape", "experiment1", "experiment2")):
        genomes += random_genomes(load_profile(name), 0, 4, seed=41 + seed)
    landscape, experiment1 = load_profile("landscape"), load_profile("experiment1")
    genomes += [make_genome(experiment1, "g0000-99", terrain_height=CODE_MAX, terrain_spikes=CODE_MAX, sun_elevation=3),
                make_genome(experiment1, "g0000-99", terrain_height=CODE_MAX, terrain_spikes=0, water_level=0),
                make_genome(experiment1, "g0000-99", terrain_height=250, terrain_spikes=122, water_level=76),
                make_genome(landscape, "g0000-99", terrain_height=CODE_MAX, terrain_spikes=CODE_MAX, water_level=CODE_MAX)]
    return [g.derive(f"g0000-{i:02d}", g.codes, g.origin) for i, g in enumerate(genomes)]


def slice_bounds(genome: Genome, measured: tuple[float, ...], size: tuple[int, int], margin: float) -> list[float]:
    """Each slice's max_gradient in a draft of ``size``, as the template works it out, with ``margin``."""
    steepness = scene.camera_steepness(*size, scene.genome_camera(genome))
    bounds = []
    for s, slope in zip(scene.genome_slices(genome, measured, "draft"), measured, strict=True):
        envelope = steepness + float(s["terrain_gradient"])
        bounds.append(min(envelope, min(steepness, float(s["ray_steepness"])) + margin * slope))
    return bounds


@pytest.mark.povray
@pytest.mark.slow
def test_slope_bound_holds_the_steepest_slope(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every slice's per-genome max_gradient stays 5 % above the steepest slope POV-Ray finds, and
    POV-Ray never warns that it was exceeded; with the margin cut to CUT of it, it does not hold.

    As test_max_gradient_bounds_the_steepest_slope: the pictures rendered with every terrain bound
    inflated (POV-Ray's search then samples densely and reports each slice's steepest slope along
    the rays), the reports held against the real bounds of the genome's own slopes.
    """
    genomes = proof_genomes()
    layout = Layout(tmp_path / "run")
    settings = RenderSettings(size=PROOF_SIZE)
    assert measure_slopes(layout, genomes, settings) == len({slopes.slopes_key(scene.scene_values(g, "draft"))
                                                            for g in genomes})
    measured = {}
    for genome in genomes:
        kept = slopes.cached_slopes(layout, scene.scene_values(genome, "draft"))
        assert kept is not None
        measured[genome.id] = kept
    # the pictures with their own bounds: POV-Ray never says the bound was too low
    summary = run_jobs(plan_jobs(layout, genomes, size=PROOF_SIZE), progress=False)
    assert summary.failed == []
    assert [r.warnings for r in summary.records if r.warnings] == []
    for genome in genomes:
        assert "min(CameraSteepness, " in layout.scene_file(genome.id).read_text(encoding="utf-8")
    # the inflated pictures: where the steepest slopes are
    real = scene.terrain_gradient
    monkeypatch.setattr(scene, "terrain_gradient", lambda *args, **kwargs: 3.0 * real(*args, **kwargs) + 1.0)
    inflated = Layout(tmp_path / "inflated")
    summary = run_jobs(plan_jobs(inflated, genomes, size=PROOF_SIZE), progress=False)
    assert summary.failed == []
    found = {}
    for genome in genomes:
        text = inflated.scene_file(genome.id).read_text(encoding="utf-8").splitlines()
        lines = [n for n, line in enumerate(text, 1) if line.lstrip().startswith("function { y - (")]
        reports = {int(line): float(slope) for line, slope in GRADIENT_REPORT.findall(
            inflated.log_file(genome.id).read_text(encoding="utf-8"))}
        found[genome.id] = [reports.get(line, 0.0) for line in lines]
    assert sum(1 for f in found.values() for v in f if v > 0) >= 3 * len(genomes), "POV-Ray reported too few slopes"

    def steep(margin: float) -> dict[str, list[float]]:
        ratios = {gid: [f / b for f, b in zip(found[gid], slice_bounds(g, measured[gid], PROOF_SIZE, margin),
                                              strict=True)]
                  for gid, g in ((g.id, g) for g in genomes)}
        return {gid: [round(r, 3) for r in rs] for gid, rs in ratios.items() if max(rs) > 0.95}

    margin = scene.slope_margin(PROOF_SIZE[0], scene.PRESETS["draft"].aa_depth)
    needed = max((f - min(scene.camera_steepness(*PROOF_SIZE), float(s["ray_steepness"]))) / m
                 for g in genomes
                 for f, s, m in zip(found[g.id], scene.genome_slices(g, measured[g.id], "draft"), measured[g.id],
                                    strict=True))
    print(f"margin {margin:.3f}; the steepest slope needed {needed:.3f} of the map's")
    assert steep(margin) == {}
    assert steep(CUT * margin) != {}, "the proof holds with the margin cut: it proves nothing"


def test_kept_slopes_are_read_by_their_key(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=3)[0]
    values = scene.scene_values(genome, "draft")
    assert slopes.cached_slopes(layout, values) is None
    path = layout.slopes_file(slopes.slopes_key(values))
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"format": slopes.SLOPES_FORMAT, "slopes": list(SLOPES)}))
    assert slopes.cached_slopes(layout, values) == SLOPES
    [job] = plan_jobs(layout, [genome], size=(48, 36))
    assert job.text == scene.scene_text(genome, "draft", SLOPES)
    path.write_text("{not json")  # a damaged file measures nothing: the envelope's bound
    [job] = plan_jobs(layout, [genome], size=(48, 36))
    assert job.text == scene.scene_text(genome, "draft")
    # a twin of another id reads the same slopes; explorer's genomes are never measured
    assert not slopes.measured(random_genomes(load_profile("explorer"), 0, 1, seed=3)[0])


def test_only_new_pictures_are_measured(tmp_path: Path) -> None:
    """A genome whose picture exists (rendered before, or ranked) keeps the bound it was rendered
    with; one whose slopes are kept is not measured again. Nothing here runs POV-Ray."""
    layout = Layout(tmp_path)
    genomes = random_genomes(load_profile("landscape"), 0, 2, seed=3)
    explorer = random_genomes(load_profile("explorer"), 0, 1, seed=3)[0].derive("g0000-02", [0] * 26, genomes[0].origin)
    layout.render_dir(0).mkdir(parents=True)
    (layout.render_dir(0) / "1-g0000-00.png").write_bytes(b"")  # ranked by a person
    values = scene.scene_values(genomes[1], "draft")
    kept = layout.slopes_file(slopes.slopes_key(values))
    kept.parent.mkdir(parents=True)
    kept.write_text(json.dumps({"format": slopes.SLOPES_FORMAT, "slopes": [0.1] * len(SLOPES)}))
    assert measure_slopes(layout, [*genomes, explorer], RenderSettings(size=(48, 36))) == 0
    assert not layout.slopes_work_file("g0000-00", ".pov").exists()


@pytest.mark.povray
def test_a_render_measures_once_and_an_up_to_date_one_never(tmp_path: Path) -> None:
    from terravolve.model.genome_xml import write_genome
    from terravolve.render.generation import render_generation
    from terravolve.render.manifest import RenderStatus

    layout = Layout(tmp_path)
    genomes = random_genomes(load_profile("landscape"), 0, 2, seed=5)
    for genome in genomes:
        write_genome(genome, layout.generation_dir(0))
    settings = RenderSettings(size=(48, 36))
    summary = render_generation(layout, 0, settings=settings, progress=False)
    assert summary.failed == []
    for genome in genomes:
        kept = slopes.cached_slopes(layout, scene.scene_values(genome, "draft"))
        assert kept is not None and all(0 < s < slopes.SLOPE_FULL for s in kept)
        # the picture was rendered with its own bound
        text = layout.scene_file(genome.id).read_text(encoding="utf-8")
        assert text == scene.scene_text(genome, "draft", kept)
    maps = {p: p.stat().st_mtime_ns for p in (layout.slopes_work_file(g.id, ".key") for g in genomes)}
    again = render_generation(layout, 0, settings=settings, progress=False)
    assert {r.status for r in again.records} == {RenderStatus.CACHED}
    assert {p: p.stat().st_mtime_ns for p in maps} == maps


def test_far_slices_search_to_a_share_of_a_pixel() -> None:
    """Beyond the near slice the root search may stop at ACCURACY_PIXEL_SHARE of a pixel's width at
    the slice's near edge (never finer than the accuracy); explorer's moving camera keeps the accuracy."""
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=3)[0]
    text = scene.scene_text(genome, "draft")
    accuracy = [line.strip() for line in text.splitlines() if line.lstrip().startswith("accuracy ")]
    assert len(accuracy) == len(scene.SLICE_EDGES) - 1
    assert accuracy[0] == f"accuracy {scene.format_number(scene.ACCURACY * scene.WORLD_SCALE)}"
    for line, edge in zip(accuracy[1:], scene.SLICE_EDGES[1:], strict=False):
        reach = scene.WORLD_SCALE * (edge - scene.SLICE_OVERLAP) * scene.ACCURACY_PIXEL_SHARE
        assert line == f"accuracy max({scene.format_number(scene.ACCURACY * scene.WORLD_SCALE)}, " \
                       f"{scene.format_number(reach)}*PixelAngle)"
    explorer = random_genomes(load_profile("explorer"), 0, 1, seed=3)[0]
    assert "PixelAngle)" not in "".join(line for line in scene.scene_text(explorer, "draft").splitlines()
                                        if line.lstrip().startswith("accuracy "))
