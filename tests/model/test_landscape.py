"""The landscape profile and colours in HSL: decoding into natural ranges, the profile's
schema, and genome files that hold HSL colour genes."""

from __future__ import annotations

import colorsys
from collections.abc import Callable
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from terravolve.core.errors import GenomeError, ProfileError
from terravolve.model.genes import (
    CODE_MAX,
    COLOURS,
    GENE_NAMES,
    SCALAR_NAMES,
    GeneSpec,
    colour_genes,
    decode_gene,
    hsl_to_rgb,
    material_rgb,
)
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.genome_xml import genome_to_xml, parse_genome, read_genome, write_genome
from terravolve.model.profile import Profile, load_profile
from tests.helpers.runs import make_genome

SHIPPED = Path(__file__).resolve().parents[2] / "genomes" / "profiles"


@pytest.fixture(scope="module")
def landscape() -> Profile:
    return load_profile("landscape")


def hsl_of(rgb: tuple[float, float, float]) -> tuple[float, float, float]:
    """Hue (degrees), saturation, lightness of an sRGB colour in 0..255, by the standard library."""
    h, lightness, s = colorsys.rgb_to_hls(*(c / 255.0 for c in rgb))
    return 360.0 * h, s, lightness


def within_hue(hue: float, low: float, high: float, slack: float = 1e-6) -> bool:
    """Whether a hue (0..360) lies in a range that may wrap (low may be negative)."""
    return (hue - low + slack) % 360.0 <= (high - low) + 2 * slack


# ---- decoding --------------------------------------------------------------------------

def test_hsl_to_rgb_known_colours() -> None:
    assert hsl_to_rgb(0, 1, 0.5) == pytest.approx((255, 0, 0))
    assert hsl_to_rgb(120, 1, 0.25) == pytest.approx((0, 127.5, 0))
    assert hsl_to_rgb(-120, 1, 0.5) == pytest.approx((0, 0, 255))      # hue taken modulo 360
    assert hsl_to_rgb(600, 1, 0.5) == pytest.approx(hsl_to_rgb(240, 1, 0.5))
    assert hsl_to_rgb(77, 0, 0.4) == pytest.approx((102, 102, 102))    # no saturation: a grey
    assert hsl_to_rgb(30, 2, 1.5) == pytest.approx((255, 255, 255))    # clamped, never beyond 0..255


def test_rgb_genes_decode_to_their_channels(experiment1: Profile) -> None:
    genome = random_genomes(experiment1, 0, 1, seed=3)[0]
    for material in COLOURS:
        assert genome.colour(material) == tuple(genome.values[n] for n in colour_genes(material, "rgb"))
    assert genome.hsl_colours == ()


def test_the_ends_of_each_colour_gene_decode_to_its_range(landscape: Profile) -> None:
    for material in COLOURS:
        for name in colour_genes(material, "hsl"):
            spec = landscape.spec(name)
            assert decode_gene(0, spec) == spec.minimum
            assert decode_gene(CODE_MAX, spec) == pytest.approx(spec.maximum, rel=1e-12)


@given(st.lists(st.integers(0, CODE_MAX), min_size=20, max_size=20))
def test_every_code_decodes_into_the_landscape_ranges(codes: list[int]) -> None:
    profile = load_profile("landscape")
    genome = Genome("g0000-00", 0, profile.name, profile.specs, tuple(codes))
    for material in COLOURS:
        hue_spec, saturation_spec, lightness_spec = (profile.spec(n) for n in colour_genes(material, "hsl"))
        rgb = genome.colour(material)
        assert all(0.0 <= c <= 255.0 for c in rgb)
        hue, saturation, lightness = hsl_of(rgb)
        assert lightness_spec.minimum - 1e-9 <= lightness <= lightness_spec.maximum + 1e-9
        assert saturation_spec.minimum - 1e-6 <= saturation <= saturation_spec.maximum + 1e-6
        if saturation > 1e-3:  # a grey has no hue
            assert within_hue(hue, hue_spec.minimum, hue_spec.maximum, slack=0.05)


def test_decoding_is_a_pure_function_of_the_codes(landscape: Profile) -> None:
    a = make_genome(landscape, "g0000-01", code=77, rock_hue=3)
    b = make_genome(landscape, "g0003-09", code=77, rock_hue=3)
    assert [a.colour(m) for m in COLOURS] == [b.colour(m) for m in COLOURS]
    data = genome_to_xml(a)
    again = parse_genome(data, Path("g0000-01.xml"))
    assert [again.colour(m) for m in COLOURS] == [a.colour(m) for m in COLOURS]


# ---- the profile -----------------------------------------------------------------------

def test_landscape_has_the_paper_s_scalars_and_hsl_colours(landscape: Profile) -> None:
    assert landscape.gene_names == SCALAR_NAMES + tuple(
        n for m in COLOURS for n in colour_genes(m, "hsl"))
    assert len(landscape.gene_names) == len(GENE_NAMES) and not any(s.static for s in landscape.specs)
    assert landscape.spec("grass_hue").unit == "deg" and landscape.spec("rock_lightness").unit == ""
    assert landscape.elite == 0


def test_landscape_sun_is_low_to_mid_and_never_behind_the_camera(landscape: Profile) -> None:
    """The camera looks north (heading 0): a sun at 180 lights the view from behind it."""
    elevation, heading = landscape.spec("sun_elevation"), landscape.spec("sun_heading")
    assert 3 <= elevation.minimum and elevation.maximum <= 45
    for code in range(CODE_MAX + 1):
        towards = decode_gene(code, heading) % 360.0
        assert abs(towards - 180.0) >= 70.0, code  # at most 20 degrees past the side


def test_landscape_relief_stands_above_the_lowland_and_its_water(landscape: Profile) -> None:
    from terravolve.render.scene import LOWLAND_BASE, LOWLAND_RELIEF

    lowland_top = LOWLAND_BASE + LOWLAND_RELIEF
    assert landscape.spec("terrain_height").minimum >= 7000
    # the highest water leaves the upper lowland dry and the mountains far above it
    assert landscape.spec("water_level").maximum <= lowland_top - 300
    assert LOWLAND_BASE < landscape.spec("water_level").minimum


def test_every_random_landscape_colour_is_inside_the_profile_ranges(landscape: Profile) -> None:
    for seed in range(40):
        for genome in random_genomes(landscape, 0, 16, seed):
            for material in COLOURS:
                values = [genome.values[n] for n in colour_genes(material, "hsl")]
                specs = [landscape.spec(n) for n in colour_genes(material, "hsl")]
                slack = 1e-12  # eq. 8 in floating point: min + 255 x step may pass max by an ulp
                assert all(s.minimum <= v <= s.maximum + slack for v, s in zip(values, specs, strict=True))
                assert genome.colour(material) == pytest.approx(hsl_to_rgb(*values))


def test_landscape_is_the_default_of_init(runner: CliRunner, tmp_path: Path) -> None:
    from terravolve.cli import cli
    from terravolve.run.settings import DEFAULT_PROFILE

    assert DEFAULT_PROFILE == "landscape"
    result = runner.invoke(cli, ["init", "--seed", "5", "--population", "4", "--root", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert 'profile = "landscape"' in (tmp_path / "genomes" / "run.toml").read_text()
    genome = read_genome(tmp_path / "genomes" / "gen-0000" / "g0000-00.xml")
    assert genome.profile == "landscape" and genome.hsl_colours == COLOURS


# ---- the schema ------------------------------------------------------------------------

BASE = (SHIPPED / "landscape.toml").read_text()
GRASS = 'grass = { space = "hsl", hue = [28, 110], saturation = [0.25, 0.52], lightness = [0.26, 0.48] }'


def test_the_base_profile_holds_the_grass_line() -> None:
    assert GRASS in BASE


def test_a_channel_may_be_static_or_given_gene_by_gene(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(BASE.replace(GRASS, 'grass = { space = "hsl", hue = 90, saturation = [0.2, 0.4], lightness = 0.3 }'))
    p = load_profile(path)
    assert p.spec("grass_hue").static and p.spec("grass_hue").minimum == 90
    assert not p.spec("grass_saturation").static
    path.write_text(BASE.replace(GRASS, "grass_hue = { min = -20, max = 40 }\ngrass_saturation = { min = 0.1, max = 0.3 }\n"
                                        "grass_lightness = { static = 0.3 }"))
    assert load_profile(path).spec("grass_hue") == GeneSpec("grass_hue", -20, 40)
    path.write_text(BASE.replace(GRASS, 'grass = { space = "rgb", r = [40, 120], g = [60, 160], b = 30 }'))
    p = load_profile(path)
    assert p.gene_names[-3:] == ("grass_r", "grass_g", "grass_b") and p.spec("grass_b").static


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('space = "hsl", hue = [28, 110]', 'space = "hsv", hue = [28, 110]'),
     "space 'hsv' is not one of rgb, hsl"),
    (lambda t: t.replace("saturation = [0.25, 0.52], lightness = [0.26, 0.48] }", "saturation = [0.25, 0.52] }"),
     "missing lightness"),
    (lambda t: t.replace("hue = [28, 110]", "hue = [28, 110], value = 1"), "unknown value"),
    (lambda t: t.replace("hue = [28, 110]", "hue = [28, 100, 125]"), "needs [min, max] or one value"),
    (lambda t: t.replace("saturation = [0.25, 0.52], lightness = [0.26, 0.48]",
                         "saturation = [0.25, 1.5], lightness = [0.26, 0.48]"), "outside 0..1"),
    (lambda t: t.replace("hue = [28, 110]", "hue = [-200, 300]"), "spans more than 360 degrees"),
    (lambda t: t.replace("hue = [28, 110]", "hue = [125, 28]"), ">= max"),
    (lambda t: t.replace(GRASS, GRASS + "\ngrass_r = { min = 0, max = 255 }"), "mixes rgb and hsl"),
    (lambda t: t.replace(GRASS, "grass_hue = { min = 0, max = 90 }"), "missing gene(s): grass_saturation, grass_lightness"),
    (lambda t: t.replace(GRASS, 'grass = { space = "hsl", hue = ["a", 125], saturation = 0.2, lightness = 0.3 }'),
     "must be a number"),
])
def test_bad_hsl_colour_is_a_clear_error(tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(edit(BASE))
    assert path.read_text() != BASE
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    assert message in str(info.value) and str(path) in str(info.value)


# ---- genome files ----------------------------------------------------------------------

def landscape_file(tmp_path: Path, landscape: Profile) -> Path:
    return write_genome(random_genomes(landscape, 0, 4, seed=9)[3], tmp_path)


def test_a_landscape_genome_is_version_3_and_round_trips(tmp_path: Path, landscape: Profile) -> None:
    path = landscape_file(tmp_path, landscape)
    text = path.read_text()
    assert '<genome version="3"' in text and 'name="grass_hue"' in text and 'name="grass_r"' not in text
    genome = read_genome(path)
    assert genome.specs == landscape.specs and genome.hsl_colours == COLOURS
    assert genome_to_xml(genome) == path.read_bytes()
    assert genome.codes == random_genomes(landscape, 0, 4, seed=9)[3].codes


def test_a_genome_with_hsl_colours_and_extra_genes_is_version_3(tmp_path: Path) -> None:
    text = BASE.replace("[genes]", "[genes]\nterrain_seed = { min = 0, max = 255 }")
    path = tmp_path / "mine.toml"
    path.write_text(text)
    genome = random_genomes(load_profile(path), 0, 1, seed=2)[0]
    assert genome.extra_genes == ("terrain_seed",)
    data = genome_to_xml(genome)
    assert b'<genome version="3"' in data
    assert parse_genome(data, Path("g0000-00.xml")) == genome


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('version="3"', 'version="2"'), "gene sand_hue is an HSL colour gene: it needs genome "
                                                         "format version 3, and this file is version 2"),
    (lambda t: t.replace('name="grass_hue"', 'name="grass_r"'), "colour grass mixes RGB and HSL genes"),
    (lambda t: t.replace('name="grass_hue"', 'name="grass_tint"'), "unknown gene 'grass_tint'"),
    (lambda t: t.replace('min="0.25" max="0.52"', 'min="0.15" max="1.55"'), "outside 0..1"),
])
def test_bad_version_3_genome_is_refused(tmp_path: Path, landscape: Profile, edit: Callable[[str], str],
                                         message: str) -> None:
    path = landscape_file(tmp_path, landscape)
    text = path.read_text()
    bad = edit(text)
    assert bad != text
    path.write_text(bad)
    with pytest.raises(GenomeError) as info:
        read_genome(path)
    assert message in str(info.value) and str(path) in str(info.value)


def test_hsl_values_need_their_whole_colour() -> None:
    with pytest.raises(KeyError):
        material_rgb({"grass_hue": 90.0, "grass_saturation": 0.3}, "grass")
