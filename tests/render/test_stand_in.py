"""The terrain's stand-in (templates/landscape.pov.j2): what its plain pigment and its crop save change no picture."""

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
from terravolve.render.scene import TEMPLATE_NAME, render_template, scene_values, stand_in_crop, sun_direction

#: Small, but large enough for the ridges' shadows to cover many pixels.
SIZE = (80, 60)
#: The stand-in's material in the scene text (its height fields are written once, in a macro).
PLAIN = "pigment { rgb 0 }"


def _stand_in(text: str) -> str:
    """The stand-in's macro in a scene's text."""
    match = re.search(r"#macro StandInPart\(First, Last\).*?\n#end", text, re.DOTALL)
    assert match is not None
    return match[0]


@pytest.mark.povray
def test_the_stand_in_shades_as_the_ground_s_texture_did(tmp_path: Path) -> None:
    """The stand-in is seen only by the sun's shadow rays: its plain pigment gives the very pixels
    the ground's texture (its colour, raised by its drop) gave, its grid sampled only on the sun's
    side of the view those of the whole grid, and its shadows do show."""
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=1)[0]  # the landscape's sun is low, to one side
    [job] = plan_jobs(Layout(tmp_path / "plain"), [genome], size=SIZE)
    macro = _stand_in(job.text)
    values = scene_values(genome, "draft")
    assert values["stand_in_crop"] == "west" and "StandInKeep, 0," in macro
    assert macro.count(PLAIN) == 1 and "\n    smooth\n" not in macro
    # as it was: the ground's texture, raised by the stand-in's drop, on smooth triangles
    drop = values["stand_in_drop"]
    textured = macro.replace(PLAIN, f"texture {{ Ground translate y*{drop} }}").replace("no_image", "smooth\n    no_image")
    variants = {
        "plain": job.text,
        # the whole grid sampled, the sun's side not known
        "whole": render_template(TEMPLATE_NAME, {**values, "stand_in_crop": ""}),
        "textured": job.text.replace(macro, textured),
        # every stand-in casting no shadow: the pictures must then differ (the test sees shadows)
        "shadowless": re.sub(r"(object \{ StandIn\d+ no_reflection)", r"\1 no_shadow", job.text),
    }
    pictures = {}
    for name, text in variants.items():
        [own] = plan_jobs(Layout(tmp_path / name), [genome], size=SIZE)
        record = render_one(replace(own, text=text))
        assert record.status == RenderStatus.RENDERED, record.message
        pictures[name] = read_rgb8(own.output).astype(np.int16)
    assert np.array_equal(pictures["plain"], pictures["textured"])
    assert np.array_equal(pictures["plain"], pictures["whole"])
    assert float(np.abs(pictures["plain"] - pictures["shadowless"]).mean()) > 1.0


@pytest.mark.parametrize(("heading", "crop"), [
    (90.0, "west"), (140.0, "west"),     # east; behind, but moving east faster than the view widens
    (270.0, "east"), (220.0, "east"),
    (0.0, "both"), (30.0, "both"),       # ahead, within the view's spread
    (180.0, ""), (160.0, ""),            # behind: the view's edges outrun the shadow rays
])
def test_the_stand_in_covers_the_sun_s_side(heading: float, crop: str) -> None:
    assert stand_in_crop(sun_direction(10.0, heading)) == crop
    assert stand_in_crop(sun_direction(10.0, heading), extra_genes=True) == ""
