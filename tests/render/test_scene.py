"""Tests of terravolve.render.scene: genome → POV-Ray scene text, and what POV-Ray makes of it."""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from hypothesis import given
from hypothesis import strategies as st

from terravolve.core.paths import Layout, templates_dir
from terravolve.model.genes import CODE_MAX, GENE_NAMES
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.genome_xml import write_genome
from terravolve.model.profile import Profile, load_profile
from terravolve.render import scene
from terravolve.render.generation import plan_jobs, run_jobs
from terravolve.render.scene import PRESETS, TEMPLATE_NAME, format_number, scene_text, scene_values, write_scenes
from tests.helpers.runs import TINY, make_genome

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "landscape-draft.pov"
#: The same genome's codes in the landscape profile (its own framing and light).
LANDSCAPE_GOLDEN = GOLDEN.with_name("landscape-profile-draft.pov")
#: Mean absolute difference (0..255 per channel) two pictures must exceed to
#: count as visibly different. Renders are deterministic, so the noise floor is
#: exactly 0; 2.0 is, for instance, a tenth of the picture changing by 20 levels,
#: which the eye sees at once. The weakest single-gene effects measure about 4.5.
VISIBLE = 2.0
#: Or: this share of the pixels changes by NOTICEABLE levels or more in some channel.
VISIBLE_SHARE = 0.1
NOTICEABLE = 6.0


def golden_genome(profile: Profile) -> Genome:
    """A fixed genome with every gene set to a different code."""
    codes = {name: (37 * i + 11) % (CODE_MAX + 1) for i, name in enumerate(GENE_NAMES)}
    return make_genome(profile, "g0003-07", **codes)


def test_golden_scene(experiment1: Profile) -> None:
    text = scene_text(golden_genome(experiment1), "draft")
    if os.environ.get("TERRAVOLVE_UPDATE_GOLDEN"):
        GOLDEN.write_text(text, encoding="utf-8")
    assert text == GOLDEN.read_text(encoding="utf-8"), \
        "scene text changed: check the pictures, then rerun with TERRAVOLVE_UPDATE_GOLDEN=1"


def test_golden_landscape_profile_scene(experiment1: Profile) -> None:
    landscape = load_profile("landscape")
    genome = Genome("g0003-07", 3, "landscape", landscape.specs, golden_genome(experiment1).codes)
    text = scene_text(genome, "draft")
    if os.environ.get("TERRAVOLVE_UPDATE_GOLDEN"):
        LANDSCAPE_GOLDEN.write_text(text, encoding="utf-8")
    assert text == LANDSCAPE_GOLDEN.read_text(encoding="utf-8"), \
        "scene text changed: check the pictures, then rerun with TERRAVOLVE_UPDATE_GOLDEN=1"


def test_the_landscape_profile_has_its_own_light() -> None:
    """Brighter lights on the ground and a fill from the camera's side; the paper's profiles keep the paper's."""
    assert (scene.profile_lighting("experiment1") == scene.profile_lighting("experiment2")
            == scene.profile_lighting("explorer") == scene.PAPER_LIGHTING == scene.Lighting())
    own = scene.profile_lighting("landscape")
    assert own.sun > 1.0 and own.sky_light > scene.SKY_LIGHT and own.camera_fill > 0.0
    paper = {name: scene_values(random_genomes(load_profile(name), 0, 1, seed=5)[0], "draft")
             for name in ("experiment1", "experiment2")}
    landscape = scene_values(random_genomes(load_profile("landscape"), 0, 1, seed=5)[0], "draft")
    for values in paper.values():
        assert values["camera_fill_direction"] == "" and "camera's side" not in scene.render_template(
            TEMPLATE_NAME, values)
        assert values["ambient"] == format_number(scene.AMBIENT)
    assert landscape["camera_fill_direction"] != "" and "camera's side" in scene.render_template(TEMPLATE_NAME, landscape)
    assert landscape["ambient"] == format_number(own.ambient)


def test_the_landscape_profile_frames_its_own_view(experiment1: Profile) -> None:
    """Its mountains begin nearer and it sees through a longer lens; the paper's profiles keep the paper's view."""
    paper, landscape = golden_genome(experiment1), random_genomes(load_profile("landscape"), 0, 1, seed=1)[0]
    assert scene.profile_framing(paper.profile) == scene.PAPER_FRAMING == scene.profile_framing("explorer")
    own = scene.profile_framing(landscape.profile)
    assert own.mountain_start < scene.MOUNTAIN_START and own.camera_angle < scene.CAMERA_ANGLE
    for genome, framing in ((paper, scene.PAPER_FRAMING), (landscape, own.for_relief(landscape.values["terrain_height"]))):
        assert scene.genome_framing(genome) == framing
        values = scene_values(genome, "draft")
        assert float(str(values["mountain_start"])) == framing.mountain_start
        assert float(str(values["mountain_ramp"])) == framing.mountain_ramp
        assert float(str(values["camera_angle"])) == framing.camera_angle
        text = scene_text(genome, "draft")
        assert f"angle {values['camera_angle']}" in text and f"select(z - {values['mountain_start']}, 0, " in text
    # the landscape's slices are bounded for its own ramp: its near slice holds mountains the paper's has not
    near = [scene.terrain_slices(10000.0, 0.5, framing=f)[1]["top"] for f in (scene.PAPER_FRAMING, own)]
    assert float(near[1]) > float(near[0])
    # a narrower view: its steepest ray is less steep
    wide, narrow = (scene.camera_steepness(320, 240, scene.camera_view(paper.values, f)) for f in (scene.PAPER_FRAMING, own))
    assert narrow < wide


def test_a_taller_landscape_relief_stands_farther_off_and_is_looked_up_at(experiment1: Profile) -> None:
    """So a tall range is not a wall filling the view; the lowest relief keeps the profile's
    framing, and the paper's profiles keep the paper's at every height."""
    landscape = load_profile("landscape")
    low, high = (make_genome(landscape, "g0000-01", terrain_height=code) for code in (0, CODE_MAX))
    own = scene.profile_framing("landscape")
    assert scene.genome_framing(low) == dataclasses.replace(own, relief=None)
    tall = scene.genome_framing(high)
    assert tall.mountain_start > own.mountain_start and tall.mountain_ramp > own.mountain_ramp
    assert tall.camera_angle == own.camera_angle
    cameras = [scene.genome_camera(g) for g in (low, high)]
    assert scene.camera_pitch(cameras[0]) > 0 > scene.camera_pitch(cameras[1])
    # looking up, the steepest ray is the top one, as steep as a ray looking as far down
    down = scene.CameraView(look_at_altitude=2 * scene.CAMERA_ALTITUDE - cameras[1].look_at_altitude,
                            angle=cameras[1].angle)
    assert scene.camera_steepness(320, 240, cameras[1]) == pytest.approx(scene.camera_steepness(320, 240, down))
    values = scene_values(high, "draft")
    assert float(str(values["look_at_altitude"])) == tall.look_at_altitude > scene.CAMERA_ALTITUDE
    assert float(str(values["mountain_start"])) == tall.mountain_start
    for code in (0, CODE_MAX):
        paper = make_genome(experiment1, "g0000-01", terrain_height=code)
        assert scene.genome_framing(paper) == scene.PAPER_FRAMING
        assert scene.genome_camera(paper) == scene.CameraView()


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
    from terravolve.core.errors import SettingsError

    with pytest.raises(SettingsError, match="unknown quality"):
        scene_text(golden_genome(experiment1), "ultra")


@pytest.mark.parametrize("value, text", [(0.0, "0"), (-0.0, "0"), (1e-7, "0.0000001"), (1e8, "100000000"),
                                         (12.5, "12.5"), (-3.0, "-3"), (2 / 3, "0.666667")])
def test_format_number(value: float, text: str) -> None:
    assert format_number(value) == text


@given(st.floats(allow_nan=False, allow_infinity=False)
       | st.integers(-10**9, 10**9).map(lambda n: n + 0.5)  # ties at the 6th digit and beyond
       | st.integers(-10**12, 10**12).map(float))
def test_format_number_writes_what_numpy_wrote(value: float) -> None:
    """Scenes (and so render keys) are what they were when numpy formatted their numbers."""
    text = np.format_float_positional(value, precision=6, unique=False, fractional=False, trim="-")
    assert format_number(value) == ("0" if text in ("-0", "0.", "-0.") else text.rstrip("."))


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
    [job] = plan_jobs(layout, [genome], size=(48, 36))
    assert job.text == scene_text(genome, "draft") == scene.read_text(encoding="utf-8")


def _pixels(path: Path) -> np.ndarray:
    pixels = oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8)
    assert pixels is not None
    return pixels.astype(np.float64)


#: Angles, whose minimum and maximum are the same direction: compared at 0 and 180 degrees.
ANGLES = ("sun_heading", "camera_heading")


@pytest.mark.povray
@pytest.mark.slow
@pytest.mark.parametrize("profile_name", ["experiment1", "explorer", "landscape"])
def test_every_gene_is_visible(tmp_path: Path, profile_name: str) -> None:
    """Each gene alone at its minimum and maximum gives visibly different pictures.

    The base genome sits mid-range with sparse clouds (cloud_mix a quarter)
    so that the ground colours are in sunlight, and its water high enough
    (code 190) that there is water in view for the water genes to show on. The
    headings are angles, where the minimum 0 and maximum 360 are the same
    direction, so they are compared at 0 and 180 degrees (landscape's sun_heading, over
    70 degrees, at its ends). experiment1 covers the paper's 20 genes; explorer its extra
    genes (the 20 are the same there); landscape its 20 in their narrower ranges, the
    colours as hue, saturation and lightness: a hue at its colour's highest saturation. A
    gene is visible when the pictures differ by VISIBLE on average, or when VISIBLE_SHARE
    of the pixels change by NOTICEABLE levels (a natural colour changes one material's
    part of the picture, not the whole).
    """
    profile = load_profile(profile_name)
    base = {"cloud_mix": 64, "water_level": 190}
    own_base: dict[str, dict[str, int]] = {}
    if profile_name == "landscape":
        # the sun from the side (code 220: 90 degrees), over high mountains (rock) behind a lake
        # and under open sky (terrain_spikes 192: at 128 the landscape's near range fills the view);
        # its water genes are compared on a lake before mountains, its highest water level (where
        # the terrain genes put the view on a wide lake: the water genes changed 11-15 % of the
        # pixels at terrain_height 144, terrain_spikes 128; 9 % at the mid-range 128, 128, 0-10 %
        # elsewhere, with the water up to 200 m: since the ridged noise's offset of 1.25 most views
        # have little or no water)
        # (water_level 209: about 100 m)
        base = {"cloud_mix": 64, "water_level": 209, "sun_heading": 220, "terrain_height": CODE_MAX,
                "terrain_spikes": 192}
        lake = {"cloud_mix": 64, "water_level": CODE_MAX, "sun_heading": 220, "terrain_height": 144,
                "terrain_spikes": 128}
        # and its grass genes on a wide lowland with no lake (grass grows below the mountains)
        meadow = {"cloud_mix": 64, "water_level": 0, "sun_heading": 220, "terrain_height": 64}
        # and its rock genes under its highest sun (16 degrees: at 10 the rock hue changed 9 % of the
        # pixels, most of the rock faces in shadow)
        lit_rock = {**base, "sun_elevation": CODE_MAX}
        # and its cloud genes over lower mountains under a low cloud base (the 45 degree view
        # shows less sky than the paper's 62)
        clouds = {**base, "terrain_height": 64, "cloud_altitude": 0}
        own_base = {"water_waves": lake, "water_roughness": lake, "water_level": {**lake, "water_level": 209},
                    "cloud_density": clouds, "cloud_depth": clouds,
                    **{f"grass_{channel}": meadow for channel in ("hue", "saturation", "lightness")},
                    **{f"rock_{channel}": lit_rock for channel in ("hue", "saturation", "lightness")}}
    # sand lies on beaches a metre or two high and inland only where the grass's colour says
    # desert (scene.desert_share): the sand genes are compared on a dry lowland of brown grass
    # beside a lake whose water lies just under much of the lowland (the desert's sand rises
    # some 25 m above it: 23-29 % of the pixels change with a sand gene there; the landscape's
    # lowest relief, whose camera looks down on the lowland: a taller one's looks up)
    desert = {**base, "terrain_height": 64,
              **({"water_level": 209, "terrain_spikes": CODE_MAX, "grass_hue": 0, "grass_saturation": CODE_MAX,
                  "terrain_height": 0}
                 if profile_name == "landscape"
                 else {"water_level": 150, "grass_r": 200, "grass_g": 140, "grass_b": 90})}
    own_base.update({name: desert for name in profile.gene_names if name.startswith("sand_")})
    genomes = [make_genome(profile, "g0000-00", **base)]
    pairs: dict[str, tuple[str, str]] = {}
    names = profile.gene_names[len(GENE_NAMES):] if profile_name == "explorer" else profile.gene_names
    assert names
    for name in names:
        high = 128 if name in ANGLES and profile.spec(name).maximum - profile.spec(name).minimum == 360 else CODE_MAX
        ids = []
        # at low saturation every hue is a grey: a hue is compared at its colour's most saturated
        saturated = {name.replace("_hue", "_saturation"): CODE_MAX} if name.endswith("_hue") else {}
        for code in (0, high):
            gid = f"g0000-{len(genomes):02d}"
            genomes.append(make_genome(profile, gid, **{**own_base.get(name, base), **saturated, name: code}))
            ids.append(gid)
        pairs[name] = (ids[0], ids[1])
    layout = Layout(tmp_path)
    summary = run_jobs(plan_jobs(layout, genomes, size=TINY), progress=False)
    assert summary.failed == []
    changes = {name: np.abs(_pixels(layout.picture_file(a)) - _pixels(layout.picture_file(b)))
               for name, (a, b) in pairs.items()}
    differences = {name: float(change.mean()) for name, change in changes.items()}
    # a change to a part of the picture (a material's colour, the water) is visible too
    changed = {name: float((change.max(axis=-1) >= NOTICEABLE).mean()) for name, change in changes.items()}
    print({name: (round(d, 2), round(changed[name], 3)) for name, d in differences.items()})
    invisible = {name: (round(d, 2), round(changed[name], 3)) for name, d in differences.items()
                 if d <= VISIBLE and changed[name] < VISIBLE_SHARE}
    assert invisible == {}, f"genes without a visible effect (mean difference, share changed): {invisible}"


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
    160 x 120 (explorer's at 96 x 72). With scene.slice_margins the steepest reaches 0.86 of its
    max_gradient (the high mountains' third slice; with the margins before they grew with the relief,
    1.27); with every margin 15 % smaller it reaches 0.98 and this test fails. Explorer genomes
    (random, and the roughest and steepest terrain under the highest camera)
    check the bounds of the extra genes.
    """
    genomes = random_genomes(experiment1, 0, 8, seed=31)
    genomes.append(make_genome(experiment1, "g0000-16", terrain_height=CODE_MAX, terrain_spikes=CODE_MAX,
                               sun_elevation=3))
    genomes.append(make_genome(experiment1, "g0000-17", terrain_height=CODE_MAX, terrain_spikes=0))
    # high mountains whose flanks face the camera where they ramp up: bench/gradients.py found this
    # terrain 1.27 x steeper than the third slice's bound when its margin did not grow with the relief
    genomes.append(make_genome(experiment1, "g0000-26", terrain_height=250, terrain_spikes=122, water_level=76))
    # (bench/gradients.py samples many more genomes; the suite keeps to a few, with the extremes)
    explorer = load_profile("explorer")
    genomes += [g.derive(f"g0000-{18 + i}", g.codes, g.origin)
                for i, g in enumerate(random_genomes(explorer, 0, 4, seed=32))]
    rough = {"terrain_height": CODE_MAX, "terrain_octaves": CODE_MAX, "terrain_roughness": CODE_MAX,
             "camera_height": CODE_MAX}
    genomes.append(make_genome(explorer, "g0000-24", terrain_spikes=CODE_MAX, ridge_sharpness=CODE_MAX, **rough))
    genomes.append(make_genome(explorer, "g0000-25", terrain_spikes=0, ridge_sharpness=0, **rough))
    # explorer's rough genomes (8 octaves, 0.5 m accuracy) cost several times a paper genome:
    # they render smaller, at the same shape (the camera's steepness depends on the shape only)
    sizes = {g.id: (96, 72) if g.extra_genes else (160, 120) for g in genomes}
    bounds = {}
    for genome in genomes:
        values = scene_values(genome, "draft")
        slices = values["terrain_slices"]
        assert isinstance(slices, list)
        bounds[genome.id] = [float(s["terrain_gradient"]) for s in slices]
    real = scene.terrain_gradient
    monkeypatch.setattr(scene, "terrain_gradient", lambda *args, **kwargs: 3.0 * real(*args, **kwargs) + 1.0)
    layout = Layout(tmp_path)
    jobs = [job for size in sorted(set(sizes.values()))
            for job in plan_jobs(layout, [g for g in genomes if sizes[g.id] == size], size=size)]
    summary = run_jobs(jobs, progress=False)
    assert summary.failed == []
    ratios = {}
    for genome in genomes:
        steepness = scene.camera_steepness(*sizes[genome.id], scene.genome_camera(genome))
        text = layout.scene_file(genome.id).read_text(encoding="utf-8").splitlines()
        lines = [n for n, line in enumerate(text, 1) if line.lstrip().startswith("function { y - (")]
        found = {int(line): float(slope) for line, slope in GRADIENT_REPORT.findall(
            layout.log_file(genome.id).read_text(encoding="utf-8"))}
        assert set(found) <= set(lines)
        ratios[genome.id] = [found[line] / (steepness + bound)
                             for line, bound in zip(lines, bounds[genome.id], strict=True) if line in found]
    assert sum(len(r) for r in ratios.values()) >= 3 * len(genomes), "POV-Ray reported too few slopes"
    print(f"the steepest slope reached {max(max(r) for r in ratios.values() if r):.3f} of its max_gradient")
    steep = {gid: [round(r, 3) for r in rs] for gid, rs in ratios.items() if max(rs) > 0.95}
    assert steep == {}


def test_quality_presets() -> None:
    assert set(PRESETS) == {"draft", "final"}
    draft, final = PRESETS["draft"], PRESETS["final"]
    # both anti-alias (no stair steps in a draft either); the final samples deeper and finer
    assert draft.antialias is not None and final.antialias is not None
    assert final.aa_depth > draft.aa_depth and 0 < final.antialias <= draft.antialias


# -- the extra genes (explorer) -------------------------------------------------------------------

def test_without_extra_genes_the_scene_is_the_paper_s(experiment1: Profile) -> None:
    values = golden_genome(experiment1).values
    assert scene.terrain_shape(values) == scene.TerrainShape(
        scene.ridge_gain(values["terrain_spikes"]), 0.9, 5, scene.peak_sharpness(values["terrain_spikes"]),
        scene.ridge_maximum(scene.ridge_gain(values["terrain_spikes"])))
    assert scene.camera_view(values) == scene.CameraView(1800.0, 900.0, None)


def test_the_ridge_bound_is_near_the_sampled_maxima() -> None:
    """The analytic bound (explorer's normalisation) against POV-Ray's samples less their 5 %."""
    for gain, sampled in scene.RIDGE_MAXIMA:
        bound = scene.ridge_bound(gain, scene.RIDGE_H, scene.OCTAVES)
        assert sampled / 1.05 <= bound * 1.01 and bound <= 1.05 * sampled / 1.05


def test_the_extra_terrain_genes_reach_the_ridged_multifractal() -> None:
    explorer = load_profile("explorer")
    genome = make_genome(explorer, "g0000-01", terrain_octaves=CODE_MAX, terrain_roughness=CODE_MAX,
                         ridge_sharpness=0, terrain_seed=10)
    values = scene_values(genome, "draft")
    assert values["octaves"] == "8" and values["ridge_h"] == "0.5"
    shape = scene.terrain_shape(genome.values)
    assert (shape.sharpness, shape.maximum) == (0.0, scene.ridge_bound(shape.gain, 0.5, 8))
    # the profile 2r - r^2 of r over the maximum, folded: r (2/maximum - r/maximum^2)
    terms = scene.terrain_terms(genome.values)
    maximum = float(format_number(shape.maximum))
    assert float(terms["profile_linear"]) == pytest.approx(2 / maximum, rel=1e-11)
    assert float(terms["profile_square"]) == pytest.approx(-1 / maximum ** 2, rel=1e-11)
    assert shape.detail > 2 and shape.fine > 2  # steeper, finer: wider bounds, a lower stand-in
    text = scene_text(genome)
    assert f"f_ridged_mf({terms['ridge_x']} + {terms['warp']}*sin({terms['warp_x']}), 0, " in text
    assert f"0.5, 2.1, 8, {format_number(scene.RIDGE_OFFSET)}, " in text


def test_the_camera_heading_turns_the_field_and_the_sun() -> None:
    explorer = load_profile("explorer")
    north = make_genome(explorer, "g0000-01", camera_heading=0, sun_heading=64)
    east = make_genome(explorer, "g0000-02", camera_heading=64, sun_heading=64)  # both 90.35 degrees
    # the lowland's noise at a 12 km scale (2/24 km): seed 128 shifts the field 128 x 173 km east
    assert scene.terrain_terms(north.values)["lowland_x"] == "x*0.0000833333 + 1849.34926026"
    assert scene.terrain_terms(north.values)["lowland_z"] == "z*0.0000833333 + 1400.45777315"
    # looking east, the scene's z (ahead) is the field's east, its x (right) the field's south
    terms = scene.terrain_terms(east.values)
    assert terms["lowland_x"] == "x*-0.000000513328961335 + z*0.0000833317166673 + 1849.34926026"
    assert terms["lowland_z"] == "x*-0.0000833317166673 + z*-0.000000513328961335 + 1400.45777315"
    values = scene_values(east, "draft")
    # the sun the camera faces: straight ahead (+z in the scene)
    direction = values["sun_direction"]
    assert isinstance(direction, str)
    sun = [float(c) for c in direction.split(", ")]
    assert abs(sun[0]) < 1e-6 and sun[2] > 0


@pytest.mark.parametrize("height, water, clouds, expected", [
    (0, 128, 128, 700.0),      # never under the lowland near the camera (600 m) + 100 m
    (0, 255, 128, 1600.0),     # nor under the water (1500 m here) + 100 m
    (20, 128, 128, 1431.37),   # within those, the gene's value
    (255, 128, 0, 4700.0),     # and 300 m under the lowest clouds (5000 m)
])
def test_the_camera_stays_above_the_ground_and_under_the_clouds(height: int, water: int, clouds: int,
                                                                 expected: float) -> None:
    from dataclasses import replace

    from terravolve.model.genes import GeneSpec

    explorer = load_profile("explorer")
    specs = {s.name: s for s in explorer.specs}
    specs.update(camera_height=GeneSpec("camera_height", -1000, 30000), water_level=GeneSpec("water_level", -800, 1500))
    wide = replace(explorer, specs=tuple(specs.values()))
    genome = make_genome(wide, "g0000-01", camera_height=height, water_level=water, cloud_altitude=clouds)
    camera = scene.camera_view(genome.values)
    assert camera.altitude == pytest.approx(expected, abs=0.01)
    assert camera.look_at_altitude <= camera.altitude and scene.camera_pitch(camera) >= 0
    values = scene_values(genome, "draft")
    altitude = values["camera_altitude"]
    assert isinstance(altitude, str)
    assert float(altitude) == pytest.approx(camera.altitude, rel=1e-5)
