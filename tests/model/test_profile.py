"""Profiles: the shipped experiments and every way a profile file can be wrong."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from terravolve.core.errors import ProfileError
from terravolve.model.genes import GENE_NAMES
from terravolve.model.profile import load_profile

SHIPPED = Path(__file__).resolve().parents[2] / "genomes" / "profiles"


def test_experiment1_is_table_1() -> None:
    p = load_profile("experiment1")
    assert [s.name for s in p.specs] == list(GENE_NAMES)
    assert (p.spec("terrain_height").minimum, p.spec("terrain_height").maximum) == (2000, 20000)
    assert (p.spec("water_level").minimum, p.spec("water_level").maximum) == (-800, 500)
    assert (p.spec("cloud_density").maximum, p.spec("cloud_depth").maximum) == (0.05, 100)
    assert not any(s.static for s in p.specs)
    assert p.elite == 0


def test_experiment2_is_table_2() -> None:
    p = load_profile("experiment2")
    assert (p.spec("water_level").minimum, p.spec("water_level").maximum) == (-1200, -500)
    assert (p.spec("cloud_density").maximum, p.spec("cloud_depth").maximum) == (0.01, 10)
    statics = [s.name for s in p.specs if s.static]
    assert statics == [n for n in GENE_NAMES if n[-2:] in ("_r", "_g", "_b")]
    assert p.spec("sand_r").minimum == 194


def test_profile_by_path(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text((SHIPPED / "experiment1.toml").read_text().replace('name = "experiment1"', 'name = "mine"'))
    assert load_profile(str(path)).name == "mine"


BASE = (SHIPPED / "experiment1.toml").read_text()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("{ min = 0,    max = 90 }", "{ min = 90, max = 90 }"), "min 90 >= max 90"),
    (lambda t: t.replace("{ min = 0,    max = 90 }", "{ min = 95, max = 90 }"), ">= max"),
    (lambda t: "\n".join(l for l in t.splitlines() if not l.startswith("sun_heading")), "missing gene(s): sun_heading"),
    (lambda t: t + "moon_phase = { min = 0, max = 1 }\n", "unknown gene(s): moon_phase"),
    (lambda t: t.replace("sand  = { min = 0, max = 255 }", "sand = { static = [300, 10, 10] }"), "0..255"),
    (lambda t: t.replace("sand  = { min = 0, max = 255 }", "sand = { static = [1.5, 10, 10] }"), "integer in 0..255"),
    (lambda t: t.replace("{ min = 0,    max = 90 }", "{ min = 0 }"), "needs either min and max"),
    (lambda t: t.replace("[genes]", "[genes"), "not valid TOML"),
    (lambda t: t.replace("{ min = 0,    max = 90 }", '{ min = "a", max = 90 }'), "must be a number"),
    (lambda t: t + "deep = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deep"),
    (lambda t: t.replace("{ min = 0,    max = 90 }", "{ min = 0, max = " + "9" * 5000 + " }"), "number too long"),
])
def test_bad_profile_is_a_clear_error(tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(edit(BASE))
    with pytest.raises(ProfileError) as info:
        load_profile(str(path))
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_unknown_profile_name() -> None:
    with pytest.raises(ProfileError, match="no profile named 'nope'"):
        load_profile("nope")


def test_explorer_adds_the_extra_genes_after_the_paper_s_20() -> None:
    from terravolve.model.genes import EXTRA_GENE_NAMES

    p = load_profile("explorer")
    assert p.gene_names == GENE_NAMES + EXTRA_GENE_NAMES
    assert not any(s.static for s in p.specs)
    assert p.spec("camera_height").unit == "m" and p.spec("camera_heading").maximum == 360


def test_a_profile_names_the_extra_genes_it_has(tmp_path: Path) -> None:
    text = (SHIPPED / "experiment2.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(text.replace("[genes]", "[genes]\ncamera_height = { min = 900, max = 3000 }"
                                            "\nterrain_seed = { static = 42 }"))
    p = load_profile(path)
    assert p.gene_names == GENE_NAMES + ("terrain_seed", "camera_height")
    assert p.spec("terrain_seed").static and p.spec("terrain_seed").minimum == 42
    path.write_text(text.replace("[genes]", "[genes]\ncamera_zoom = { min = 1, max = 2 }"))
    with pytest.raises(ProfileError, match="unknown gene\\(s\\): camera_zoom"):
        load_profile(path)
