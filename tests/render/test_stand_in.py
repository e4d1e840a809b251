"""The terrain's stand-in (templates/landscape.pov.j2): what its plain pigment and its crop save change no
picture; its finer bands near the camera do change it (they cast the shadows there), and shade no sunlit slope."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.images import read_rgb8
from terravolve.core.paths import Layout
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.render.generation import plan_jobs
from terravolve.render.job import render_one
from terravolve.render.manifest import RenderStatus
from terravolve.render.scene import (
    STAND_IN_BANDS,
    TEMPLATE_NAME,
    VIEW_REACH,
    VIEW_SPREAD,
    render_template,
    scene_values,
    stand_in_bands,
    stand_in_crop,
    sun_direction,
)

#: Small, but large enough for the ridges' shadows to cover many pixels.
SIZE = (80, 60)
#: The stand-in's material in the scene text (its height fields are written once, in a macro).
PLAIN = "pigment { rgb 0 }"


def _stand_in(text: str) -> str:
    """The stand-in's macro in a scene's text."""
    match = re.search(r"#macro StandInPart\(First, Last\).*?\n#end", text, re.DOTALL)
    assert match is not None
    return match[0]


def _bands(text: str) -> list[str]:
    """The fine stand-ins' height fields in a scene's text."""
    return re.findall(r"#declare StandInBand\d+ = height_field \{.*?\n\}", text, re.DOTALL)


def _shadow_share(log: Path) -> float:
    """POV-Ray's shadow rays that met something, over those it cast."""
    found = re.findall(r"Shadow Ray Tests:\s+(\d+)\s+Succeeded:\s+(\d+)", log.read_text(encoding="utf-8"))
    return sum(int(s) for _, s in found) / max(1, sum(int(t) for t, _ in found))


@pytest.mark.povray
def test_the_stand_in_shades_as_the_ground_s_texture_did(tmp_path: Path) -> None:
    """The stand-in is seen only by the sun's shadow rays: the grid's plain pigment gives the very
    pixels the ground's texture (its colour, raised by its drop) gave (the bands are plain too), the
    grid and the bands sampled only on the sun's side of the view those of the whole grid and of
    the whole bands, and its shadows do show: the bands' too, more than the grid's alone (the
    bands change the picture)."""
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=1)[0]  # the landscape's sun is low, to one side
    [job] = plan_jobs(Layout(tmp_path / "plain"), [genome], size=SIZE)
    macro = _stand_in(job.text)
    bands = _bands(job.text)
    values = scene_values(genome, "draft")
    assert values["stand_in_crop"] == "west" and "StandInKeep, 0," in macro
    assert values["stand_in_bands"] == stand_in_bands("west")
    assert macro.count(PLAIN) == 1 and "\n    smooth\n" not in macro
    assert len(bands) == len(STAND_IN_BANDS) and all(band.count(PLAIN) == 1 and ", 0,\n" in band for band in bands)
    # as it was: the ground's texture, raised by the stand-in's drop, on smooth triangles
    drop = values["stand_in_drop"]
    textured = job.text.replace(macro, macro.replace(PLAIN, f"texture {{ Ground translate y*{drop} }}")
                                .replace("no_image", "smooth\n    no_image"))
    variants = {
        "plain": job.text,
        # the whole grid and the whole of each band sampled, the sun's side not known
        "whole": render_template(TEMPLATE_NAME, {**values, "stand_in_crop": "",
                                                 "stand_in_bands": [{**band, "crop": ""} for band in stand_in_bands("west")]}),
        "textured": textured,
        # the grid alone (no bands): the bands cast the shadows near the camera
        "grid": render_template(TEMPLATE_NAME, {**values, "stand_in_bands": []}),
        # every stand-in casting no shadow: the pictures must then differ (the test sees shadows)
        "shadowless": re.sub(r"(object \{ StandIn\w+ no_reflection)", r"\1 no_shadow", job.text),
    }
    pictures, shares = {}, {}
    for name, text in variants.items():
        [own] = plan_jobs(Layout(tmp_path / name), [genome], size=SIZE)
        record = render_one(replace(own, text=text))
        assert record.status == RenderStatus.RENDERED, record.message
        pictures[name] = read_rgb8(own.output).astype(np.int16)
        shares[name] = _shadow_share(own.log)
    assert np.array_equal(pictures["plain"], pictures["textured"])
    assert np.array_equal(pictures["plain"], pictures["whole"])
    assert float(np.abs(pictures["plain"] - pictures["shadowless"]).mean()) > 1.0
    assert shares["plain"] > shares["grid"] > 0.0 and not np.array_equal(pictures["plain"], pictures["grid"])


@pytest.mark.povray
def test_the_bands_shade_no_sunlit_slope(tmp_path: Path) -> None:
    """Under a high sun the terrain shades almost nothing of itself: the bands, lowered by their few
    metres, must not either (without their drop they shade most of the ground: shadow acne)."""
    genome = next(g for g in random_genomes(load_profile("experiment1"), 0, 64, seed=5)
                  if g.values["sun_elevation"] > 60.0 and stand_in_crop(sun_direction(g.values["sun_elevation"],
                                                                                      g.values["sun_heading"])))
    [job] = plan_jobs(Layout(tmp_path / "bands"), [genome], size=SIZE)
    bands = _bands(job.text)
    assert bands
    undropped = job.text
    for band in bands:
        undropped = undropped.replace(band, re.sub(r"\n     - [0-9.]+ - StandInBand\d+Share\*\(StandInDrop", "\n     - 0*(StandInDrop", band))
    assert undropped != job.text
    shares = {}
    for name, text in {"bands": job.text, "undropped": undropped}.items():
        [own] = plan_jobs(Layout(tmp_path / name), [genome], size=SIZE)
        record = render_one(replace(own, text=text))
        assert record.status == RenderStatus.RENDERED, record.message
        shares[name] = _shadow_share(own.log)
    assert shares["bands"] < 0.002 < 0.05 < shares["undropped"]


@pytest.mark.parametrize("crop", ["west", "east", "both", ""])
def test_the_bands_cover_the_view_and_the_sun_s_side(crop: str) -> None:
    """Each band holds the view to its far edge, reaches beyond it only on the sun's side, and lies
    above the grid (its drop a share of the grid's, under 1)."""
    for band, (near, far, cell) in zip(stand_in_bands(crop), STAND_IN_BANDS, strict=True):
        west, width = float(band["west"]), float(band["width"])
        view = VIEW_SPREAD * far + VIEW_REACH
        assert west <= -view and west + width >= view
        assert (west < -view - cell * 3) == (crop in ("east", "")), (crop, west)
        assert (west + width > view + cell * 3) == (crop in ("west", "")), (crop, west + width)
        assert float(band["near"]) == near and float(band["near"]) + float(band["depth"]) == far
        assert 0.0 < float(band["share"]) < 1.0
        assert band["crop"] == crop
    assert stand_in_bands(crop, extra_genes=True) == []


@pytest.mark.parametrize(("heading", "crop"), [
    (90.0, "west"), (140.0, "west"),     # east; behind, but moving east faster than the view widens
    (270.0, "east"), (220.0, "east"),
    (0.0, "both"), (30.0, "both"),       # ahead, within the view's spread
    (180.0, ""), (160.0, ""),            # behind: the view's edges outrun the shadow rays
])
def test_the_stand_in_covers_the_sun_s_side(heading: float, crop: str) -> None:
    assert stand_in_crop(sun_direction(10.0, heading)) == crop
    assert stand_in_crop(sun_direction(10.0, heading), extra_genes=True) == ""
