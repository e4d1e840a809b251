"""The ground's and the water's materials in the scene: beaches, desert sand, slope bands."""

from __future__ import annotations

import pytest

from terravolve.model.genome import Genome
from terravolve.model.profile import Profile
from terravolve.render.scene import desert_share, scene_text, scene_values
from tests.helpers.runs import make_genome


def _altitude(values: dict[str, object], key: str) -> float:
    """A band's edge (the ground map's 0..1) back in metres."""
    return float(str(values["ground_bottom"])) + float(str(values[key])) * float(str(values["ground_span"]))


def _grass(profile: Profile, rgb: tuple[int, int, int], waves: int = 128) -> Genome:
    r, g, b = rgb
    return make_genome(profile, "g0000-00", grass_r=r, grass_g=g, grass_b=b, water_waves=waves)


@pytest.mark.parametrize(("rgb", "expected"), [
    ((60, 140, 50), 0.0),      # green
    ((140, 100, 60), 1.0),     # brown: a desert
    ((160, 100, 50), 1.0),     # ochre
    ((130, 130, 60), 0.0),     # dry yellow-green grass is no desert yet
    ((190, 40, 40), 0.0),      # red is no desert's colour
    ((110, 110, 110), 0.0),    # a grey has no hue to speak of
    ((60, 60, 160), 0.0),      # blue
])
def test_desert_share(rgb: tuple[int, int, int], expected: float) -> None:
    assert desert_share(rgb) == pytest.approx(expected)


def test_beach_is_metres_above_the_water(experiment1: Profile) -> None:
    values = scene_values(_grass(experiment1, (60, 140, 50)), "draft")
    water = float(str(values["water_level"]))
    wet, beach = _altitude(values, "wet_top"), _altitude(values, "vegetation_bottom")
    assert 0.0 < wet - water < 2.0
    assert wet < beach < water + 15.0


def test_desert_colours_bring_sand_inland(experiment1: Profile) -> None:
    green = scene_values(_grass(experiment1, (60, 140, 50)), "draft")
    brown = scene_values(_grass(experiment1, (140, 100, 60)), "draft")
    water = float(str(brown["water_level"]))
    assert _altitude(brown, "vegetation_bottom") - water > 50.0
    assert _altitude(brown, "vegetation_bottom") > _altitude(green, "vegetation_bottom") + 40.0


def test_higher_waves_wet_more_shore(experiment1: Profile) -> None:
    calm = scene_values(_grass(experiment1, (60, 140, 50), waves=0), "draft")
    rough = scene_values(_grass(experiment1, (60, 140, 50), waves=255), "draft")
    assert _altitude(rough, "wet_top") - float(str(rough["water_level"])) \
        > _altitude(calm, "wet_top") - float(str(calm["water_level"])) + 0.5


def test_water_mirrors_an_unlowered_terrain(experiment1: Profile) -> None:
    genome = _grass(experiment1, (60, 140, 50))
    text, drop = scene_text(genome, "draft"), "- StandInDrop("
    shadows = text[text.index("#macro StandInPart"):text.index("#declare StandInReach")]
    mirror = text[text.index("#declare WaterMirror"):text.index("light_group {")]
    assert drop in shadows and drop not in mirror
    assert "no_image" in mirror and "no_shadow" in mirror
    group = text[text.index("light_group {"):]
    group = group[:group.index("global_lights off")]
    assert group.count("no_reflection") == group.count("object { StandIn")
    assert "object { WaterMirror }" in group


def test_the_stand_in_lies_closer_under_the_lowland(experiment1: Profile) -> None:
    """Its drop is the lowland's short of the mountains and grows with their weight to the relief's."""
    from terravolve.render.scene import LOWLAND_RELIEF, MOUNTAIN_START, STAND_IN_DROP_RELIEF

    values = scene_values(_grass(experiment1, (60, 140, 50)), "draft")
    near, far = float(str(values["stand_in_lowland_drop"])), float(str(values["stand_in_drop"]))
    assert near <= 10.0 + STAND_IN_DROP_RELIEF * LOWLAND_RELIEF < far
    text = scene_text(_grass(experiment1, (60, 140, 50)), "draft")
    drop = text[text.index("#declare StandInDrop"):text.index("#macro StandInPart")]
    assert f"{values['stand_in_lowland_drop']} + ({values['stand_in_drop']} - " in drop
    assert f"(Z - {values['mountain_start']})" in drop and float(str(values["mountain_start"])) == MOUNTAIN_START
