"""The terrain's stand-in (templates/landscape.pov.j2): what its plain, opaque pigment saves changes no picture."""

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
from terravolve.render.scene import scene_values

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
    the ground's texture (its colour, raised by its drop) gave, and its shadows do show."""
    genome = random_genomes(load_profile("landscape"), 0, 1, seed=1)[0]  # the landscape's sun is low
    [job] = plan_jobs(Layout(tmp_path / "plain"), [genome], size=SIZE)
    macro = _stand_in(job.text)
    assert macro.count(PLAIN) == 1 and "\n    smooth\n" not in macro
    # as it was: the ground's texture, raised by the stand-in's drop, on smooth triangles
    drop = scene_values(genome, "draft")["stand_in_drop"]
    textured = macro.replace(PLAIN, f"texture {{ Ground translate y*{drop} }}").replace("no_image", "smooth\n    no_image")
    variants = {
        "plain": job.text,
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
    assert float(np.abs(pictures["plain"] - pictures["shadowless"]).mean()) > 1.0
