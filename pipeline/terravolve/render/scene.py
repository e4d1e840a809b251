"""Scenes: a genome becomes POV-Ray scene text through the Jinja2 landscape template.

The template (``templates/landscape.pov.j2``) documents the gene → scene
mapping; this module turns decoded gene values into the numbers it needs.
Only numbers formatted here reach the scene: no text from a genome does.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, Decimal
from functools import cache
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING

from terravolve.core import atomic
from terravolve.core.errors import GenomeError
from terravolve.core.paths import Layout
from terravolve.core.templates import template_environment
from terravolve.model.genes import material_rgb
from terravolve.model.genome import Genome
from terravolve.render.settings import Quality, quality_of

if TYPE_CHECKING:
    import jinja2

TEMPLATE_NAME = "landscape.pov.j2"


@dataclass(frozen=True)
class Preset:
    """A quality's render preset: POV-Ray's anti-aliasing.

    The scene is the same at every quality (same clouds, water, light and trace
    depth), so a draft previews its final picture: both add samples where neighbouring
    pixels differ (POV-Ray's adaptive method 2), the draft one level of them at a looser
    threshold (no stair-stepped skylines at 160 x 120: +5 % CPU, measured), the final
    three at a tighter one.
    """

    name: str
    antialias: float | None  # POV-Ray's +A threshold; None renders without anti-aliasing
    aa_depth: int = 2


#: Every quality's preset: ``draft`` for evolution, ``final`` for pictures a person keeps.
PRESETS: dict[str, Preset] = {
    Quality.DRAFT: Preset("draft", antialias=0.3, aa_depth=1),
    Quality.FINAL: Preset("final", antialias=0.2, aa_depth=3),
}
#: Rays a pixel may spawn through water and cloud layers (the same at every quality).
TRACE_LEVEL = 8
#: Cloud layers: slices of one 3D cloud field between the base and the top of the clouds.
CLOUD_LAYERS = 3

# ---- the fixed world: camera and ground plan, in metres --------------------
CAMERA_ALTITUDE = 1800.0
LOOK_AT_ALTITUDE = 900.0
LOOK_AT_DISTANCE = 20000.0
CAMERA_ANGLE = 62.0
TERRAIN_SCALE = 24000.0      # horizontal size of the largest terrain features
TERRAIN_HALF_WIDTH = 110000.0
TERRAIN_DEPTH = 140000.0     # how far north the terrain reaches
LOWLAND_BASE = -1000.0       # the lowest lowland, below every profile's water
LOWLAND_RELIEF = 1600.0      # lowland from LOWLAND_BASE to LOWLAND_BASE + relief
#: An envelope of the lowland's slope (metres per metre): its noise at twice the ridges' frequency.
LOWLAND_SLOPE = 2.0 * LOWLAND_RELIEF / TERRAIN_SCALE
MOUNTAIN_START = 5000.0      # mountains begin this far north of the camera ...
MOUNTAIN_RAMP = 25000.0      # ... and reach full height this much further
RANGE_FLOOR = 0.25           # weakest mountains across the view, as a fraction


@dataclass(frozen=True)
class Framing:
    """Where the mountains stand and how wide the camera sees: the paper's, or a profile's own.

    ``mountain_start``: the mountains begin this far north of the camera (metres) and reach
    full height ``mountain_ramp`` further; ``camera_angle``: the camera's horizontal field of
    view (degrees); ``look_at_altitude``: the camera looks at this altitude (metres)
    LOOK_AT_DISTANCE ahead. ``relief``: None, the same for every genome; else the
    terrain_height (metres) these are for, a taller relief's framing following from them
    (``for_relief``).
    """

    mountain_start: float = MOUNTAIN_START
    mountain_ramp: float = MOUNTAIN_RAMP
    camera_angle: float = CAMERA_ANGLE
    look_at_altitude: float = LOOK_AT_ALTITUDE
    relief: float | None = None

    def for_relief(self, terrain_height: float) -> Framing:
        """The framing of a genome of this terrain_height: this one, or (with a ``relief``) for a
        taller relief its mountains farther off, by the heights' ratio to RELIEF_DISTANCE_POWER,
        and the camera looking up, by LOOK_UP metres of look-at altitude per metre of relief
        over the framing's."""
        if self.relief is None:
            return self
        taller = max(terrain_height, self.relief)
        farther = (taller / self.relief) ** RELIEF_DISTANCE_POWER
        return Framing(round(self.mountain_start * farther), round(self.mountain_ramp * farther), self.camera_angle,
                       round(self.look_at_altitude + LOOK_UP * (taller - self.relief)))


#: The paper's framing (experiment1, experiment2, explorer and any profile not in FRAMINGS).
PAPER_FRAMING = Framing()
#: Profiles with a framing of their own, by name. The landscape's relief was a strip on the
#: horizon (mountains beyond 5 km, full height at 30 km, seen at 62 degrees: the skyline
#: under a tenth of the picture's height above eye level, bench/look_framing.py): its
#: mountains begin at 2.5 km and stand full at 17.5 km, seen at 45 degrees (a longer lens,
#: the composition of a landscape photograph), so near ranges, valleys and lakes fill the
#: view and the far ranges rise behind them.
#: That is its lowest relief's (7 km): a taller one rose as a wall of rock filling the view
#: (12 % of random landscapes had under 15 % of sky, all of them 11.7 km or more: near peaks
#: at the ramp's start, or a full range's crest above the frame's top edge), so a taller
#: relief's mountains stand farther off and the camera looks up at them (Framing.for_relief:
#: at 16 km they begin at 3.8 km and the camera looks 2.6 degrees up instead of 2.6 down).
FRAMINGS: dict[str, Framing] = {
    "landscape": Framing(mountain_start=2500.0, mountain_ramp=15000.0, camera_angle=45.0, relief=7000.0),
}
#: Framing.for_relief: how much farther a taller relief's mountains stand (the heights' ratio
#: to this power: 1 would keep the range's angle, a tall range no grander than a low one,
#: and fewer pictures with more than a strip of relief, bench/look_framing.py), and how many
#: metres higher the camera looks per metre of relief (LOOK_AT_DISTANCE ahead: 0.2 until the
#: ridged noise's offset of 1.25 made the masses heavier, when 3 of 48 landscapes of seeds 11,
#: 2000 and 5 were walls again; 0.3 none, a farther distance, power 0.65, did not help).
RELIEF_DISTANCE_POWER = 0.5
LOOK_UP = 0.3


def profile_framing(profile: str) -> Framing:
    """A profile's framing (by its name): its own in FRAMINGS, else the paper's."""
    return FRAMINGS.get(profile, PAPER_FRAMING)


def genome_framing(genome: Genome) -> Framing:
    """A genome's framing: its profile's, for its terrain_height (Framing.for_relief)."""
    return profile_framing(genome.profile).for_relief(max(genome.values["terrain_height"], 1.0))


#: Largest value of the ridged multifractal over the terrain, by gain: sampled with POV-Ray
#: on a 300 x 300 grid of the ground plan in four fields (bench/ridge_maxima.py), plus 5 %.
RIDGE_MAXIMA: tuple[tuple[float, float], ...] = ((0.5, 2.67), (1.0, 3.21), (1.5, 3.21))
RANGES_MAXIMUM = 0.84        # largest value of the noise that varies the ranges
OCTAVES = 5                  # finer octaves would be smaller than a pixel at 320 x 240
ACCURACY = 3.0               # metres: coarser leaves shadow acne (dark single pixels)
#: Farther off, a slice's accuracy is this share of a pixel's width at its near edge (the
#: template's PixelAngle x its distance), where that is coarser than ACCURACY: the root
#: search stops a few levels sooner where a pixel spans tens of metres (at 320 x 240, 25 m
#: from 15 km, 75 m from 45 km), the point found moving along the ray, inside the pixel.
#: Not with extra genes (their camera moves). bench/scene_cost.py: the same pictures.
ACCURACY_PIXEL_SHARE = 0.5
#: Where the terrain is cut into slices (metres north of the camera), each with
#: its own box and max_gradient: the mountains' weight ramps up over them. Beyond the
#: ramp the ground is cut again (45 and 70 km), so that each part's per-genome bound,
#: box top and accuracy are its own (the far ground's steepest slopes, highest peaks
#: and coarsest pixels are not the nearer ground's).
SLICE_EDGES: tuple[float, ...] = (0.0, 5000.0, 10000.0, 17500.0, 30100.0, 45000.0, 70000.0, TERRAIN_DEPTH)
#: The height field standing in for the terrain in shadows (and bounding its slices' boxes):
#: grid cells of about 420 m, lowered by a few metres plus 2.7 % of the relief (more than the
#: grid's error in the rounded valleys of the ridged noise: 2 % for the 370 m cells of a 600 x
#: 400 grid, scaled by the square of the cell; the finer bands below pay for the coarser grid,
#: the scene's parse no dearer than with the 600 x 400 grid alone). The relief
#: grows with the mountains' weight, and so does the drop: short of the mountains it is the
#: lowland's (2 % of LOWLAND_RELIEF, one smooth octave), so a lowland hill shades the ground
#: behind it (lowered by the whole relief's drop, hundreds of metres, it shaded almost
#: nothing of the lowland under a sun of 10-20 degrees).
STAND_IN_GRID = (520, 346)
#: The grid the water's mirror is half of (the stand-in's grid until the finer bands below).
MIRROR_GRID = (600, 400)
#: The ground any picture without extra genes sees: |x| <= VIEW_SPREAD x z + VIEW_REACH (metres),
#: wider than any picture's (the paper's 62 degrees see |x| <= 0.6 z ahead, 0.64 z at the
#: corners of a tall picture; the landscape's 45 degrees less). The slope map measures it (a narrower
#: lens's map as much narrower: slopes.map_spread).
VIEW_SPREAD = 0.75
VIEW_REACH = 500.0
STAND_IN_DROP_METRES = 5.0
STAND_IN_DROP_RELIEF = 0.027
#: The grid's cell across (metres) in a picture 200 pixels wide or more (the template's grid
#: follows the picture below that).
STAND_IN_CELL = 2.0 * TERRAIN_HALF_WIDTH / (STAND_IN_GRID[0] - 1)
#: Finer stand-ins nested in the grid by distance, for the sun's shadows only: (near, far,
#: cell), metres north of the camera and across a cell in a picture 200 pixels wide or more
#: (coarser in smaller ones, as the grid). A grid cell spans about 400 m, 80 pixels of a
#: 320 x 240 picture at 2.5 km: near ridges and lowland bumps cast shadows with straight,
#: polygonal edges, and lowered by the grid's drop (which grows with the cell, below) the
#: gullies of the mountains in the middle distance cast none. Each band covers the view
#: (VIEW_SPREAD, VIEW_REACH) as far as its far edge, and STAND_IN_BAND_SUN times its far
#: edge's distance beyond it on the sun's side (where the shadows of the ground in view
#: come from); the grid under it stays as it was (it bounds the terrain's slices), lower.
STAND_IN_BANDS: tuple[tuple[float, float, float], ...] = ((0.0, 6000.0, 50.0), (6000.0, 24000.0, 150.0))
STAND_IN_BAND_SUN = 0.1
#: A band lies STAND_IN_BAND_METRES under the terrain plus the grid's drop beyond those
#: metres times (its cell over the grid's) squared: the height field's error between its
#: samples (where the ground is hollow, its flat triangles above it) shrinks with the
#: square of the cell (its cell in the picture: in one under 200 pixels wide, coarser, as the
#: grid's, the share grows with it, at most the grid's drop; at 80 x 60 a band lowered by the
#: share of its nominal cell shaded 3 % of an experiment1 lake under a 60-degree sun).
STAND_IN_BAND_METRES = 5.0
SLICE_OVERLAP = 100.0        # metres each slice reaches into its neighbours
WATER_FLOOR_DEPTH = 2.0      # metres below the water where the terrain's boxes end
#: How far a wave may tilt the water, as a share of the angle the camera's ray meets it at
#: (bumps of strength S tilt the normal by up to about S radians). A slope tilted away from
#: the camera by more than that angle is hidden behind the crest in front of it, and beyond
#: half of it its reflection points into the water: untilted, the far swell of a rough
#: genome mirrored the shore in hard-rimmed blots all over the lake. So a wave's strength
#: stays S up to the distance where the cap reaches it and falls as 1/distance beyond.
WAVE_TILT_SHARE = 0.5
#: The most any octave of the water's normal tilts it (bumps of strength S tilt it by up to
#: about S radians): calm water, whose reflections stay where the shore stands.
WAVE_TILT_MAX = 0.1
#: The water's octaves: each one's length over the swell's, and strength over the swell's.
WAVE_OCTAVES: tuple[tuple[float, float], ...] = ((1.0, 1.0), (1 / 2.3, 0.85), (1 / 5.1, 0.7))
RIPPLE_LENGTH = 45.0         # metres: the ripples (water_roughness)
SHALLOW_DEPTH = 30.0         # metres of water beyond which the bottom no longer shows
SHALLOW_SHARE = 0.15         # of SHALLOW_DEPTH: where the shallows' colour stands (the bottom fades fast)
FINE_RIPPLE_RATIO = 2.7      # the fine ripples' length: the ripples' over this
WATER_SPECULAR = 0.18        # the sun's glint on calm water (less on rippled water)
#: The shore's first metres of water (SHORE_DEPTH + 4 cm per metre of waves) mirror
#: SHORE_REFLECTION of what deeper water does: a soft waterline.
SHORE_DEPTH = 2.5
#: What the water mirrors of the land lies under a veil of the air's colour, this share of
#: it: the sky that ripples too fine for a pixel spread each reflected ray over (the
#: template's GroundMirrored); the sky's own reflection is as it was.
MIRROR_VEIL = 0.4
#: The deep water's own colour (its body's scattered light) keeps at least this share of a
#: rough water's however calm it is: calm water was a black mirror.
WATER_BODY_FLOOR = 0.6
SHORE_REFLECTION = 0.75
#: The bottom's colour under the first centimetres of water, over the sand's: darker than the
#: wet sand beside it (WET_SAND), so the shore darkens from the beach into the water (at 0.7,
#: brighter than the wet sand, the waterline was a pale line of its own).
SHORE_WATER = 0.42
#: The ground's bands: snow lies above LOWLAND top + SNOW_LINE_BASE + SNOW_LINE_SHARE x relief
#: (so low relief stays bare and high relief is white above a few kilometres), fully
#: white SNOW_BLEND_SHARE x relief + 150 m higher. Each band's edge wanders up and down
#: by a noise of these amplitudes (metres, or shares of the relief).
SNOW_LINE_BASE = 1500.0
SNOW_LINE_SHARE = 0.25
SNOW_BLEND_SHARE = 0.05
BAND_JITTER = {"wet": 0.8}
#: The shore (metres above the water): wet sand as high as the waves run up (WET_RUN_UP +
#: WET_RUN_UP_PER_WAVE x water_waves), then a beach BEACH + BEACH_PER_WAVE x water_waves high
#: above it whose damp sand dries over its whole height (the wet sand's colour turning the
#: dry sand's: a hard step from wet to dry a metre up, seen edge-on across a lake, was a
#: bright dashed line along the shore), blending into the vegetation over BEACH_BLEND; its
#: edge wanders by BEACH_JITTER of its height. Dry sand lies further inland only where the vegetation's
#: colour is a desert's (desert_share): up to DESERT_SAND higher, over DESERT_BLEND more.
WET_RUN_UP = 0.3
WET_RUN_UP_PER_WAVE = 0.012
BEACH = 0.8
BEACH_PER_WAVE = 0.03
BEACH_BLEND = 4.0
BEACH_JITTER = 0.6
DESERT_SAND = 25.0
DESERT_BLEND = 60.0
DESERT_JITTER = 45.0
#: The ground's slope bands, in degrees of the height's gradient over SLOPE_STEP metres
#: (the relief a pixel resolves, not the rock's bumps) plus a noise of SLOPE_JITTER degrees
#: over patches SLOPE_JITTER_LENGTHS across, so the edges wander across the slopes: grass
#: up to GRASS_ANGLE, scree at the foot of the rock (SCREE_ANGLE), bare rock from
#: ROCK_ANGLE; above the snow line snow holds up to SNOW_ANGLE, rock shows from
#: SNOW_ROCK_ANGLE. Strata show only on rock steeper than STRATA_ANGLES (blended over
#: the two: POV-Ray's slope pattern of the surface itself).
SLOPE_STEP = 60.0
SLOPE_JITTER = 9.0
SLOPE_JITTER_LENGTHS = (700.0, 180.0)
GRASS_ANGLE = 23.0
SCREE_ANGLE = 34.0
ROCK_ANGLE = 43.0
SNOW_ANGLE = 38.0
SNOW_ROCK_ANGLE = 50.0
STRATA_ANGLES = (34.0, 46.0)
ROCK_JITTER_SHARE = 0.1
SNOW_JITTER_SHARE = 0.12
JITTER_LENGTHS = (1300.0, 430.0)   # metres: the band noise's two octaves
#: Each slice's max_gradient over its slope bound, as base + per_relief x the terrain's
#: relief over MARGIN_RELIEF: bench/gradients.py (160 random genomes of both profiles, at
#: 200 x 150 and 320 x 240) found the steepest slope along the camera's rays, with 5 % to
#: spare, needing up to 0.47, 0.29 and 1.19 of the bound in the near two slices and the far
#: one whatever the relief, and in the two slices between, where the mountains ramp up and
#: their flanks face the camera, a share that grows with the relief: 0.15, 0.47, 0.41 and
#: 0.78 (third slice) and 0.44, 0.55, 0.62 and 0.96 (fourth) for reliefs of 0-5, 5-10, 10-15
#: and 15-20 km. These leave 9 % or more above every one of them. The near slice's base was
#: 0.52 while its bound held the linear ramp's slope (its box reaches 100 m past where the
#: mountains began); the smoothstep ramp starts flat, so its bound lost that part, and its
#: lowland reached 0.92 of 0.52 x the envelope (test_max_gradient_bounds_the_steepest_slope).
#: Since the ridges' gain stays at 1.3 or less (RIDGE_GAINS) and they are warped (the envelope
#: times WARP_STRETCH), bench/gradients.py (36 random genomes of landscape and experiment1 at
#: 160 x 120) found at most 0.50, 0.11, 0.32, 0.46 and 0.71 of the envelope in the five slices
#: (0.83, 0.31, 0.53, 0.45 and 0.53 of the margins then: 0.6, 0.35, 0.35 + 0.55, 0.5 + 0.7,
#: 1.35); the margins beyond the near slice are 0.8 of those. The far slice (beyond 30 km) is
#: now three (SLICE_EDGES), each with its margin: the envelope is flat beyond the ramp.
#: Held against each genome's own framing (the landscape's mountains start nearer and its tall
#: reliefs are looked up at) and with f_ridged_mf's offset at 1.25 (RIDGE_OFFSET), the same
#: bench (36 genomes of landscape and experiment1 and 40 more of landscape, 160 x 120) found at
#: most 0.69, 0.31, 0.47, 0.60, 0.71, 0.74 and 0.51 in the seven slices, and a landscape genome
#: of the slope proof 0.42 in the second; at the offset of 1 (the framing's bench then held
#: against the paper's) 0.69, 0.34, 0.52 (1.23 and 0.97 of the second and third slices'
#: margins then: 0.28, 0.28 + 0.44): the second and third margins are 0.5 and 0.35 + 0.55,
#: and the lowland's part of each bound has at least LOWLAND_MARGIN. Against these bounds the
#: 76 genomes reached at most 0.87 of them (experiment1's near lowland; the landscape's 0.65,
#: 0.58, 0.80, 0.87, 0.63, 0.65, 0.45).
SLICE_MARGINS: tuple[tuple[float, float], ...] = ((0.6, 0.0), (0.5, 0.0), (0.35, 0.55), (0.4, 0.56), (1.1, 0.0),
                                                 (1.1, 0.0), (1.1, 0.0))
MARGIN_RELIEF = 20000.0      # metres: the highest terrain_height of the profiles
#: The lowland's part of every slope bound needs more than the near slices' margins: short of
#: the paper's mountains (5 km) an experiment1 genome's lowland needed 0.69 of it (seed 8's
#: g0000-14 in bench/gradients.py), where the landscape's near slice, with its mountains from
#: 2.5 km, needed at most 0.42 of its whole bound; so a slice's margin applies to its
#: mountains' part and at least LOWLAND_MARGIN to the lowland's (slope_bound's last term).
LOWLAND_MARGIN = 0.8
#: With extra genes the near slices' bound is not loose: a camera looking down from 4 km
#: at another part of the field meets the mountains' ramp and slopes together (explorer
#: genomes reached 0.9 of the envelope up to 17.5 km); these keep the whole envelope there
#: (or the margin above, where that is larger).
EXTRA_SLICE_MARGINS: tuple[float, ...] = (1.0, 1.0, 1.0, 0.9, 1.35, 1.35, 1.35)
PEAK_MARGIN = 1.02           # the sampled maxima are on a grid: room for peaks between
#: The per-genome bound (render/slopes.py): a slice's max_gradient from the genome's own
#: terrain, the steepest camera ray that can enter the slice's box (ray_steepness) plus a
#: margin times the steepest radial slope (towards or away from the camera: the only direction
#: a camera ray crosses a point of the ground in) that the genome's slope map sampled in the
#: slice. The rays of a picture meet only some of the ground's slopes, the more of the
#: steepest the finer they are: the margin grows by SLOPE_MARGIN_PER_DOUBLING per doubling of
#: the rays across the view (image_width x 2^aa_depth: the anti-aliasing's rays are where
#: pixels differ, at the ridges) from SLOPE_MARGIN_BASE at SLOPE_MARGIN_RAYS (a 160 x 120
#: draft), up to SLOPE_MARGIN (the ground's steepest slope wherever it is: the map's samples
#: are about 530 m apart, and maps of 130 m found up to 1.21 times their slopes before the
#: ridges' domain warp). bench/gradients.py --slopes (10 genomes of landscape and
#: experiment1, draft, before the warp) found the steepest slope along the rays needing up
#: to 0.94 of the map's slope at 160 x 120 and 1.06 at 320 x 240 (the far slice; the near
#: ones 0.69 and less); the proof's 16 genomes needed up to 1.12 at 160 x 120 before the
#: warp and 1.23 with it. These leave 9 % or more above them.
#: test_slope_bound_holds_the_steepest_slope proves it.
SLOPE_MARGIN = 1.6
SLOPE_MARGIN_BASE = 1.35
SLOPE_MARGIN_PER_DOUBLING = 0.05
SLOPE_MARGIN_RAYS = 320
#: Objects are written in metres and scaled by this into kilometres: POV-Ray
#: tests an object whose bounding box holds more than about 2e10 cubic units
#: against every ray, as if it were infinite (measured: a 1.6e10 box is culled
#: behind a nearer hit, a 3.6e10 one is not), and in metres every slice does.
WORLD_SCALE = 0.001
CLOUD_DEPTH_UNIT = 20.0      # metres of cloud per unit of cloud_depth
#: Where the terrain's noise field is sampled moves with the terrain genes, so genomes
#: differ in composition (ranges, valleys, islands), not only in scale; one code step
#: moves it a few hundred metres, so a small mutation keeps the landscape recognisable.
FIELD_SHIFT_BY_SPIKES = 96000.0   # metres across the field over spikes 0..1
FIELD_SHIFT_BY_HEIGHT = 3.4       # metres along it per metre of terrain height
#: The brightest a cloud may be (linear light) before the picture's tone curve.
CLOUD_PEAK = 0.9
#: Cloud self-shadowing: the sun's share of a slice's light where the field towards the sun
#: is dense, and how far towards it the field is sampled (metres: a step, plus the layer
#: above the slice along the sun's slant, at most the reach).
CLOUD_SHADE = 0.2
CLOUD_SHADE_STEP = 600.0
CLOUD_SHADE_REACH = 4000.0
#: The light of the sky and the ground (see the template): the constant ambient of every
#: surface (it was 0.25 of the sky's colour), the sky's dome as a shadowless light from
#: above (tilted this much towards the sun, where the sky is brightest) and its strength
#: over the sky's colour, and the bounce light from low (this elevation, sin) opposite the
#: sun, its strength over the sun's light. The dome's colour is the sky's average, bluer
#: than its horizon: at a low sun the horizon glows orange around the sun, but most of the
#: dome is still blue.
AMBIENT = 0.07
#: The sun's strength at the horizon and high up (before 0.2 x the sine of its elevation): a
#: low sun still lights the slopes turned to it warmly against the sky's blue in the shadows
#: (it was 0.35 at the horizon, and a low sun's landscape was one dull blue-grey).
SUN_LOW = 0.6
SUN_HIGH = 1.3
SKY_LIGHT = 0.34
SKY_LIGHT_TILT = 0.35
BOUNCE_LIGHT = 0.16
BOUNCE_ELEVATION = 0.3
#: The sky's dome, seen as a light: its colour under a high sun and at the horizon's sun.
DOME_DAY = (0.28, 0.40, 0.70)
DOME_DUSK = (0.30, 0.34, 0.56)
#: Back light (the sun ahead of the camera): the slopes the camera sees face away from
#: the sun, so the sky behind the camera (blue, brightest near the horizon) lights them, as
#: Terragen's "reverse light" does: the bounce light gains this much of the dome's colour
#: times how far ahead the sun stands (the cosine of its heading off the view, 0 from the side on).
BACK_FILL = 0.8
#: A fill from the camera's side (a profile's own, see Lighting): a shadowless light from
#: behind the camera, this high (sin), its colour halfway between the dome's and the sun's.
CAMERA_FILL_ELEVATION = 0.35


@dataclass(frozen=True)
class Lighting:
    """How strong the sun and the sky's lights are: the paper's, or a profile's own.

    ``sun``: the sun's strength, times SUN_LOW..SUN_HIGH's; ``sky_light`` and ``bounce_light``:
    the dome's and the bounce light's, as SKY_LIGHT and BOUNCE_LIGHT; ``camera_fill``: a
    shadowless light from behind the camera (CAMERA_FILL_ELEVATION), its strength (0: none,
    the paper's scene has none); ``ambient``: the constant ambient of every surface, as AMBIENT.
    Only the lights on the ground change: the sky, the clouds and the air stay as they are.
    """

    sun: float = 1.0
    sky_light: float = SKY_LIGHT
    bounce_light: float = BOUNCE_LIGHT
    camera_fill: float = 0.0
    ambient: float = AMBIENT


#: The paper's light (experiment1, experiment2, explorer and any profile not in LIGHTINGS).
PAPER_LIGHTING = Lighting()
#: Profiles with a light of their own, by name. The landscape's low sun (4-16 degrees, from
#: the right: the shadows it casts) grazes the slopes the camera sees, and its pictures were
#: dark and muddy (bench/look_shadows.py, seed 11 at 160x120: mean sRGB median 65, lower half
#: 39, darkest 30; experiment1's finals 110 and 79). Measured one at a time there: a higher
#: sun more behind the camera (8-28 degrees, 60-118) +10/+8 but the terrain shaded itself in
#: 62 % of the pictures, not 94 %; the sky's dome 0.34 -> 0.8 +5/+7; a fill from the camera's
#: side (0.5) +8/+7; the sun alone x1.5 +1/+2. What lifts the ground is the exposure of all
#: its lights together, the sky itself left as it is (a whiter sky was a 2x exposure's flaw):
#: x4 of the sun (and its bounce), the dome and the ambient, and a fill from the camera's
#: side of 0.6, 99/70, darkest 49, nothing clipped, the shadows the same.
LIGHTINGS: dict[str, Lighting] = {
    "landscape": Lighting(sun=4.0, sky_light=4.0 * SKY_LIGHT, camera_fill=0.6, ambient=4.0 * AMBIENT),
}


def profile_lighting(profile: str) -> Lighting:
    """A profile's light (by its name): its own in LIGHTINGS, else the paper's."""
    return LIGHTINGS.get(profile, PAPER_LIGHTING)


#: Aerial perspective (metres; see the template): one filtering fog thinning with height
#: (this share of it filtering), so the far ground turns blue and darker, not grey. Its
#: colour is the air's own (Rayleigh blue; under a low sun dimmer and a little violet),
#: whitened by the dust and water of the low air (this share of grey), and towards the
#: sun's hue at full brightness when the camera looks into a low sun (the light the air
#: scatters forwards: HAZE_FORWARD straight at a sun on the horizon, less as it climbs or
#: stands to the side, none behind the camera). There was a second, whitish fog over the
#: lowland: where a ray crosses the most low air (the far ground just under the horizon)
#: POV-Ray's two fogs together came out brighter than either, a white line under the sky.
#: At 150 km the fog veiled the lowland a few kilometres from the camera grey-green (the
#: ground fog is densest where the ground is low) and layered the middle distance like
#: cardboard; at 600 km the near ground keeps its colour and the far ranges still turn blue
#: (looked at on seed 11's genomes 3, 5 and 11 at 480x360 final, 150/600/1500 km and none).
AIR_DISTANCE = 600000.0
AIR_ALTITUDE = 3000.0
AIR_FILTER = 0.15
AIR_DAY = (0.50, 0.63, 0.86)
AIR_DUSK = (0.42, 0.42, 0.58)
AIR_WHITE = 0.25
HAZE_FORWARD = 0.4
#: The glow around the sun: a broad soft halo (a low power of the cosine to the sun) and a
#: tighter aureole, each the share of the sky it turns to the glow's colour at the sun, so a low sun brightens a wide
#: part of the sky instead of one hot point (which the water mirrors as a white column).
HALO_POWER = 5.0
HALO = 0.35
AUREOLE_POWER = (24.0, 90.0)   # under a low sun, under a high one
AUREOLE = 0.75

# ---- the extra genes (genes.EXTRA_GENES), when a profile has them ----------
#: The ridged multifractal's H and lacunarity without the terrain_roughness gene.
RIDGE_H = 0.9
#: The ridged multifractal's gain at terrain_spikes 0 and 1 (ridge_gain).
RIDGE_GAINS = (0.6, 1.3)
#: The ridges' domain warp: the field's coordinates are shifted by up to WARP_SHIFT metres,
#: each by a sine of the other of WARP_LENGTH metres (a noise would cost a seventh more
#: of the mountains' height), so the ridges wind instead of running in straight creases.
WARP_SHIFT = 1000.0
WARP_LENGTH = 24000.0
#: How much steeper the warp can make the ridges: a coordinate changes by up to 1 + its
#: shift's slope per metre.
WARP_STRETCH = 1.0 + 2.0 * math.pi * WARP_SHIFT / WARP_LENGTH
RIDGE_LACUNARITY = 2.1
#: f_ridged_mf's offset: each octave's signal is (offset - |noise|)^2 and weights the next
#: octave by gain x itself. At POV-Ray's 1 a flank's signal is small, so under a gain of 1
#: the fine octaves fade on the flanks too: seen from a few kilometres, a mountain is the
#: first octave's planar faces split by one straight crease (folded paper). At 1.25 they
#: carry on down the flanks (gullies, spurs), the valley floors a little higher (the noise's
#: median 0.65 of its largest value, 0.47 at 1: bench/ridge_maxima.py).
RIDGE_OFFSET = 1.25
#: terrain_seed: one unit moves the field this far (metres east, north), more than the
#: view spans, so each seed is another landscape; the noise lattice repeats only after
#: 4096 units (98,000 km at the ridges' scale), far beyond 255 seeds.
SEED_STEP = (173000.0, 131000.0)
OCTAVES_RANGE = (1, 10)      # terrain_octaves is rounded and kept within these
#: The fine octaves are those whose features a stand-in grid cell (about 400 m) cannot
#: follow: the stand-in drops by their share of the relief beyond the paper's terrain.
FINE_OCTAVE = 3
#: camera_height: the camera stays this far above the highest ground near it (the
#: lowland; mountains start MOUNTAIN_START away) and above the water, and under the clouds.
CAMERA_CLEARANCE = 100.0
#: The extra terrain genes' slope envelope (TerrainShape.detail) leaves out that each
#: octave's weight follows the octave before (its slope adds to the slope): over 16
#: random explorer genomes bench/gradients.py needed up to 1.2 of it; this leaves room.
DETAIL_MARGIN = 1.25
#: Metres: with extra terrain genes, finer octaves and creases left dark single pixels
#: at ACCURACY (an explorer draft at 320 x 240: 20 of them, none at 0.5 m), at no
#: measurable cost (12.3 s of CPU either way).
EXTRA_ACCURACY = 0.5
CLOUD_CLEARANCE = 300.0
#: Vegetation hues (degrees) that say desert (desert_share).
DESERT_HUES = (32.0, 52.0)
RED_HUES = (8.0, 20.0)
#: Wet sand's colour over the sand's.
WET_SAND = 0.55
#: Metres: the grass's finest detail (tufts, bushes), where a pixel resolves it near the camera.
GRASS_DETAIL = 25.0
#: The rock's strata: rotated so (degrees about x and z) they dip across the slopes.
STRATA_TILT = (14.0, 0.0, -24.0)



def format_number(value: float, digits: int = 6) -> str:
    """A float as POV-Ray reads it: positional, 6 (or ``digits``) significant digits, no exponent."""
    if not math.isfinite(value):
        raise GenomeError(f"cannot put {value!r} into a scene")
    # the binary value's exact decimal, rounded half to even at its 6th digit: what numpy's
    # format_float_positional(precision=6, unique=False, fractional=False) writes (1.5 million
    # values compared, ties included), without numpy, which a scene's key would import
    exact = Decimal(value)
    if not exact:
        return "0"
    rounded = exact.quantize(Decimal(1).scaleb(exact.adjusted() - digits + 1), rounding=ROUND_HALF_EVEN)
    if rounded.adjusted() > exact.adjusted():  # 999999.5 rounds to 1000000: 6 digits of that
        rounded = exact.quantize(Decimal(1).scaleb(exact.adjusted() - digits + 2), rounding=ROUND_HALF_EVEN)
    text = f"{rounded:f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


def format_vector(values: Sequence[float]) -> str:
    return ", ".join(format_number(v) for v in values)


def _clamp(value: float, low: float, high: float) -> float:
    return min(high, max(low, value))


def _mix(a: Sequence[float], b: Sequence[float], t: float) -> tuple[float, ...]:
    return tuple(x + (y - x) * t for x, y in zip(a, b, strict=True))


def _unit(v: Sequence[float]) -> tuple[float, ...]:
    length = math.sqrt(sum(c * c for c in v))
    return tuple(c / length for c in v)


def _linear(channel: float) -> float:
    """An 8-bit sRGB channel as the linear value POV-Ray (assumed_gamma 1) works in."""
    c = _clamp(channel, 0.0, 255.0) / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _colour(values: Mapping[str, float], name: str) -> tuple[float, float, float]:
    """A material's colour in linear light, from its genes (R, G, B, or hue, saturation, lightness)."""
    r, g, b = material_rgb(values, name)
    return (_linear(r), _linear(g), _linear(b))


def desert_share(grass: Sequence[float]) -> float:
    """How much a vegetation colour (8-bit sRGB) says desert, 0..1: dry yellow to brown grass.

    1 for hues from RED_HUES[1] to DESERT_HUES[0] degrees (browns, oranges), falling to 0 at
    DESERT_HUES[1] (yellow-green: dry grass is not yet a desert) and at RED_HUES[0] (a red is
    no desert's colour), none for greens and beyond or for a grey.
    """
    hue, saturation, _ = colorsys.rgb_to_hsv(*(_clamp(c, 0.0, 255.0) / 255.0 for c in grass))
    degrees = hue * 360.0
    if degrees > 180.0:   # blues, purples, magentas: no desert
        return 0.0
    share = min(_clamp((degrees - RED_HUES[0]) / (RED_HUES[1] - RED_HUES[0]), 0.0, 1.0),
                _clamp((DESERT_HUES[1] - degrees) / (DESERT_HUES[1] - DESERT_HUES[0]), 0.0, 1.0))
    return share * _clamp(saturation / 0.15, 0.0, 1.0)


def stand_in_crop(to_sun: Sequence[float], extra_genes: bool = False) -> str:
    """Which sides of the stand-in's grid beyond the view no shadow ray meets: "west", "east",
    "both" or "" (neither), from the unit vector ``to_sun`` (x east, z north).

    A shadow ray leaves a point in view (|x| <= VIEW_SPREAD x z + VIEW_REACH, z >= 0) towards
    the sun, (x, z) moving by (e, n) per unit. The view's western edge moves by -VIEW_SPREAD x n
    along x as the ray's z changes: while e >= -VIEW_SPREAD x n the ray never falls behind it,
    so it never meets the ground west of the view (likewise east while e <= VIEW_SPREAD x n). The
    stand-in there shades nothing in any picture: it is not sampled (nor counted in the slices'
    box tops: no camera ray meets the ground there either). Not with extra genes (their camera
    moves).
    """
    if extra_genes:
        return ""
    east, north = to_sun[0], to_sun[2]
    spread = VIEW_SPREAD * north
    west_free, east_free = east + spread > 1e-6, spread - east > 1e-6
    return "both" if west_free and east_free else "west" if west_free else "east" if east_free else ""


def stand_in_bands(crop: str, extra_genes: bool = False) -> list[dict[str, str]]:
    """The fine stand-ins (STAND_IN_BANDS), formatted for the template: each one's west edge,
    width, near edge, depth, cell, its crop (stand_in_crop's) and the sign of the crop's test
    ("", "-" or "-abs", as the grid's), and its drop's metres and share of the grid's drop beyond STAND_IN_DROP_METRES.

    ``crop`` is stand_in_crop's answer: a band reaches beyond the view only on the sun's side
    (for a sun behind, "", on both). None with extra genes (their camera moves over the field).
    """
    if extra_genes:
        return []
    bands = []
    for near, far, cell in STAND_IN_BANDS:
        half = VIEW_SPREAD * far + VIEW_REACH + 2.0 * cell
        reach = STAND_IN_BAND_SUN * far
        west = -half - (reach if crop in ("east", "") else 0.0)
        east = half + (reach if crop in ("west", "") else 0.0)
        bands.append({
            "west": format_number(west),
            "width": format_number(east - west),
            "near": format_number(near),
            "depth": format_number(far - near),
            "cell": format_number(cell),
            "crop": crop,
            "sign": {"west": "", "east": "-", "both": "-abs", "": ""}[crop],
            "keep": format_number(VIEW_REACH + 2.0 * cell),
            "metres": format_number(STAND_IN_BAND_METRES),
            "share": format_number((cell / STAND_IN_CELL) ** 2),
        })
    return bands


def sun_direction(elevation: float, heading: float) -> tuple[float, float, float]:
    """Unit vector towards the sun; heading 0 = north (+z), 90 = east (+x)."""
    e, h = math.radians(elevation), math.radians(heading)
    return (math.cos(e) * math.sin(h), math.sin(e), math.cos(e) * math.cos(h))


def ridge_gain(spikes: float) -> float:
    """The ridged multifractal's gain: how much fine octaves break up the ridges.

    f_ridged_mf weights each octave by gain x the octave before's signal (at most 1): at a
    gain of 1 or less the fine octaves lie on the crests and fade into the valleys (sharp
    crests, smooth valley floors, as in real ranges); above about 1.5 they are at full
    strength everywhere, and their sum is round humps with V-shaped notches between them.
    """
    return RIDGE_GAINS[0] + (RIDGE_GAINS[1] - RIDGE_GAINS[0]) * _clamp(spikes, 0.0, 1.0)


def peak_sharpness(spikes: float) -> float:
    """How sharp the peaks are: 1 rounded (the ridge value), 2 sharp (its square)."""
    return 1.0 + _clamp(spikes, 0.0, 1.0)


def ridge_maximum(gain: float) -> float:
    """The largest ridged-multifractal value at this gain (piecewise linear in the table).

    For the paper's terrain: H = RIDGE_H, RIDGE_LACUNARITY and OCTAVES.
    """
    points = RIDGE_MAXIMA
    if gain <= points[0][0]:
        return points[0][1]
    for (g0, m0), (g1, m1) in pairwise(points):
        if gain <= g1:
            return m0 + (m1 - m0) * (gain - g0) / (g1 - g0)
    return points[-1][1]


def ridge_weights(gain: float, h: float, octaves: int) -> list[tuple[float, float]]:
    """Per octave of f_ridged_mf: (its amplitude lacunarity^-iH, the bound of its weight).

    POV-Ray's f_ridged_mf: each octave's signal (RIDGE_OFFSET - |noise|)^2 is at most
    RIDGE_OFFSET^2 times its weight, clamp(gain x the previous octave's signal, 0, 1) (the
    first octave's is 1); so octave i's weight is at most min(1, gain x RIDGE_OFFSET^2 x the
    bound of octave i - 1's).
    """
    weights, bound = [], 1.0
    for i in range(octaves):
        if i:
            bound = min(1.0, gain * RIDGE_OFFSET ** 2 * bound)
        weights.append((RIDGE_LACUNARITY ** (-h * i), bound))
    return weights


def ridge_bound(gain: float, h: float, octaves: int) -> float:
    """An upper bound of f_ridged_mf: the sum of each octave's amplitude x signal bound.

    Within 1-3 % of the maxima POV-Ray samples for the paper's terrain (RIDGE_MAXIMA
    less its 5 %): for extra terrain genes it normalises the ridge value instead.
    """
    return RIDGE_OFFSET ** 2 * sum(a * b for a, b in ridge_weights(gain, h, octaves))


def ridge_detail(gain: float, h: float, octaves: int) -> float:
    """An envelope of the ridged multifractal's gradient over its bound (per unit frequency).

    Octave i's slope is its amplitude x lacunarity^i x RIDGE_OFFSET x its weight's bound (the
    signal's derivative 2 (offset - |noise|) |noise'|, the constant 2 |noise'| left out).
    """
    slope = RIDGE_OFFSET * sum(a * b * RIDGE_LACUNARITY ** i
                               for i, (a, b) in enumerate(ridge_weights(gain, h, octaves)))
    return slope / ridge_bound(gain, h, octaves)


def fine_share(gain: float, h: float, octaves: int) -> float:
    """The share of the ridge bound in octaves FINE_OCTAVE and finer."""
    weights = ridge_weights(gain, h, octaves)
    return RIDGE_OFFSET ** 2 * sum(a * b for a, b in weights[FINE_OCTAVE:]) / ridge_bound(gain, h, octaves)


def profile_slope(sharpness: float) -> float:
    """The steepest slope of the mountain profile r(2 - p + (p - 1)r) over r in 0..1: max(2 - p, p)."""
    return max(2.0 - sharpness, sharpness)


@dataclass(frozen=True)
class TerrainShape:
    """The ridged multifractal of one genome, and what its extra genes do to the bounds.

    Without the extra terrain genes (terrain_octaves, terrain_roughness,
    ridge_sharpness) it is the paper's terrain: ``detail`` and ``fine`` are 1 and
    the maximum is the sampled table's.
    """

    gain: float
    h: float
    octaves: int
    sharpness: float
    maximum: float
    detail: float = 1.0   # the slope envelope's factor over the paper's terrain at this gain
    fine: float = 1.0     # the stand-in's drop factor over the paper's terrain at this gain
    accuracy: float = ACCURACY  # metres: the isosurface's root search


def terrain_shape(values: Mapping[str, float]) -> TerrainShape:
    """The terrain's ridged multifractal from a genome's decoded values (see the template)."""
    spikes = values["terrain_spikes"]
    gain = ridge_gain(spikes)
    paper = TerrainShape(gain, RIDGE_H, OCTAVES, peak_sharpness(spikes), ridge_maximum(gain))
    extra = {"terrain_octaves", "terrain_roughness", "ridge_sharpness"} & set(values)
    if not extra:
        return paper
    octaves = int(_clamp(round(values.get("terrain_octaves", OCTAVES)), *OCTAVES_RANGE))
    h = RIDGE_H if "terrain_roughness" not in values else 1.0 - _clamp(values["terrain_roughness"], 0.0, 1.0)
    sharpness = _clamp(values.get("ridge_sharpness", paper.sharpness), 0.0, 2.0)
    maximum = ridge_bound(gain, h, octaves) if {"terrain_octaves", "terrain_roughness"} & extra else paper.maximum
    # the paper's envelope holds for its ridge gradient over its maximum and its profile;
    # scale it by how much steeper this ridge and profile can be (never below 1)
    slope = ridge_detail(gain, h, octaves) * ridge_bound(gain, h, octaves) / maximum
    paper_slope = ridge_detail(gain, RIDGE_H, OCTAVES) * ridge_bound(gain, RIDGE_H, OCTAVES) / paper.maximum
    steeper = slope / paper_slope * profile_slope(sharpness) / profile_slope(paper.sharpness)
    fine = fine_share(gain, h, octaves) / fine_share(gain, RIDGE_H, OCTAVES)
    return TerrainShape(gain, h, octaves, sharpness, maximum, DETAIL_MARGIN * max(1.0, steeper), max(1.0, fine),
                        EXTRA_ACCURACY)


@dataclass(frozen=True)
class CameraView:
    """Where the camera stands and looks: altitude, look-at altitude, compass heading."""

    altitude: float = CAMERA_ALTITUDE
    look_at_altitude: float = LOOK_AT_ALTITUDE
    heading: float | None = None  # None: no camera_heading gene (the paper's fixed view north)
    angle: float = CAMERA_ANGLE   # horizontal field of view, degrees (the profile's Framing)


def camera_view(values: Mapping[str, float], framing: Framing = PAPER_FRAMING) -> CameraView:
    """The camera of a genome: the paper's fixed camera, moved by camera_height and camera_heading.

    The camera stays CAMERA_CLEARANCE above the lowland near it and above the water,
    and CLOUD_CLEARANCE under the cloud base; it looks at the same point ahead as the
    fixed camera, never upwards (a camera below it looks level). Its field of view and
    (without camera_height) the point it looks at are the framing's.
    """
    heading = values.get("camera_heading")
    if "camera_height" not in values:
        return CameraView(look_at_altitude=framing.look_at_altitude, heading=heading, angle=framing.camera_angle)
    floor = max(LOWLAND_BASE + LOWLAND_RELIEF, values["water_level"]) + CAMERA_CLEARANCE
    ceiling = max(floor, values["cloud_altitude"] - CLOUD_CLEARANCE)
    altitude = _clamp(values["camera_height"], floor, ceiling)
    return CameraView(altitude, min(LOOK_AT_ALTITUDE, altitude), heading, framing.camera_angle)


def camera_pitch(camera: CameraView = CameraView()) -> float:
    """How far the camera looks down, in radians (negative: up, as at a landscape's tall relief)."""
    return math.atan2(camera.altitude - camera.look_at_altitude, LOOK_AT_DISTANCE)


def genome_camera(genome: Genome) -> CameraView:
    """A genome's camera: camera_view in its framing (genome_framing)."""
    return camera_view(genome.values, genome_framing(genome))


def camera_steepness(width: int, height: int, camera: CameraView = CameraView()) -> float:
    """|d_y| of the steepest camera ray (bottom middle; top middle if the camera looks up) of a
    width x height picture.

    The template computes the same in POV-Ray (CameraSteepness) from the
    picture it renders; this is for the benches and tests that check it.
    """
    pitch = camera_pitch(camera)
    half = math.tan(math.radians(camera.angle / 2)) * height / width
    return (abs(math.sin(pitch)) + half * math.cos(pitch)) / math.sqrt(1 + half * half)


def mountain_weight(z: float, framing: Framing = PAPER_FRAMING) -> float:
    """How much of the mountains' height stands at distance z (0 near, 1 far).

    A smoothstep r^2 (3 - 2r) of the ramp's share r: a linear ramp kinked where the
    mountains begin (a straight seam across the view, and a wedge of rock-coloured
    slope, at the mountains' start); this one starts and ends flat.
    """
    r = _clamp((z - framing.mountain_start) / framing.mountain_ramp, 0.0, 1.0)
    return r * r * (3.0 - 2.0 * r)


def ramp_slope(z: float, framing: Framing = PAPER_FRAMING) -> float:
    """How fast the mountains' weight rises at distance z, per metre: 6r(1 - r)/the ramp's length."""
    r = _clamp((z - framing.mountain_start) / framing.mountain_ramp, 0.0, 1.0)
    return 6.0 * r * (1.0 - r) / framing.mountain_ramp


#: Points along a slice where its mountains' slope is bounded (ramp_slope and
#: mountain_weight are smooth: the maximum between two points is within 0.1 % of theirs).
RAMP_SAMPLES = 200


@cache
def _ramp_samples(z_near: float, z_far: float, framing: Framing) -> tuple[tuple[float, float], ...]:
    """(ramp_slope, mountain_weight) at RAMP_SAMPLES + 1 points from z_near to z_far: the same for
    every genome, so worked out once per slice and process."""
    zs = (z_near + (z_far - z_near) * k / RAMP_SAMPLES for k in range(RAMP_SAMPLES + 1))
    return tuple((ramp_slope(z, framing), mountain_weight(z, framing)) for z in zs)


def slope_bound(terrain_height: float, spikes: float, *, z_near: float = TERRAIN_DEPTH,
                z_far: float = TERRAIN_DEPTH, detail: float = 1.0, framing: Framing = PAPER_FRAMING) -> float:
    """An envelope of the height's slope (metres per metre) between two distances.

    The height grows linearly with terrain_height over TERRAIN_SCALE; the
    steepness per unit of relief (2.5 + 4 sqrt(spikes)) is an envelope of
    the steepest slopes POV-Ray found over 120 random genomes of both
    profiles at 320 x 240, anti-aliased (bench/gradients.py). The mountains
    are relief x W(z) x M(x, z) with M at most 1, so their slope is at most
    relief x W'(z) (the ramp, towards the camera) + W(z) x M's slope: the
    largest sum over the slice's distances (the far slice starts beyond the
    ramp and its overlap). The extra terrain
    genes multiply the mountains' envelope by ``detail`` (TerrainShape). Each
    slice multiplies the envelope by its margin (slice_margins);
    test_max_gradient_bounds_the_steepest_slope holds the result.

    The isosurface function is y - height, so along a ray of unit direction d
    it changes by at most |d_y| + this slope per unit of length. Only camera
    rays meet the terrain (it casts no shadow and is not reflected), so the
    template adds the steepest camera ray's |d_y| (which depends on the
    picture's shape) to make the max_gradient.
    """
    s = _clamp(spikes, 0.0, 1.0)
    relief = max(terrain_height, 0.0)
    per_relief = 2.5 + 4.0 * math.sqrt(s)  # |grad height| x TERRAIN_SCALE / relief
    lowland = LOWLAND_SLOPE
    steepest = relief * per_relief * detail * WARP_STRETCH / TERRAIN_SCALE
    start, ramp = framing.mountain_start, framing.mountain_ramp
    if z_far <= start or z_near >= start + ramp:
        mountains = mountain_weight(z_far, framing) * steepest
    else:
        mountains = max(relief * slope + weight * steepest
                        for slope, weight in _ramp_samples(z_near, z_far, framing)) * 1.001
    return mountains + lowland


def terrain_gradient(terrain_height: float, spikes: float, z_near: float, z_far: float,
                     margin: float, *, detail: float = 1.0, framing: Framing = PAPER_FRAMING) -> float:
    """A slice's slope bound with its margin: the terrain's part of its max_gradient (the
    lowland's part of the bound with at least LOWLAND_MARGIN)."""
    bound = slope_bound(terrain_height, spikes, z_near=z_near, z_far=z_far, detail=detail, framing=framing)
    lowland = LOWLAND_SLOPE
    return margin * (bound - lowland) + max(margin, LOWLAND_MARGIN) * lowland


def slice_margins(terrain_height: float, extra_genes: bool = False) -> tuple[float, ...]:
    """Each terrain slice's max_gradient over its slope bound, near to far (see SLICE_MARGINS)."""
    share = _clamp(terrain_height / MARGIN_RELIEF, 0.0, 1.0)
    margins = tuple(base + per_relief * share for base, per_relief in SLICE_MARGINS)
    if extra_genes:
        return tuple(max(m, e) for m, e in zip(margins, EXTRA_SLICE_MARGINS, strict=True))
    return margins


def ray_steepness(camera_altitude: float, bottom: float, top: float, near: float) -> float:
    """The steepest |d_y| (of a unit direction) of a camera ray that can enter a slice's box.

    The camera stands at <0, camera_altitude, 0>; the box lies ``near`` metres or more ahead,
    between ``bottom`` and ``top``: a ray that reaches it climbs or falls at most
    (the larger height difference) over ``near`` per metre it goes across.
    """
    if near <= 0.0:
        return 1.0
    slope = max(camera_altitude - bottom, top - camera_altitude, 0.0) / near
    return slope / math.sqrt(1.0 + slope * slope)


def slope_margin(width: int, aa_depth: int) -> float:
    """The per-genome bound's margin over the measured slope in a picture ``width`` pixels wide,
    anti-aliased ``aa_depth`` deep (0: not at all): what the template works out (slope_margin_text)."""
    rays = width * 2 ** aa_depth / SLOPE_MARGIN_RAYS
    return min(SLOPE_MARGIN, SLOPE_MARGIN_BASE + SLOPE_MARGIN_PER_DOUBLING * max(0.0, math.log2(rays)))


def slope_margin_text(aa_depth: int) -> str:
    """slope_margin as POV-Ray works it out from the picture's width (image_width)."""
    f = format_number
    return (f"min({f(SLOPE_MARGIN)}, {f(SLOPE_MARGIN_BASE)} + {f(SLOPE_MARGIN_PER_DOUBLING)}"
            f"*max(0, log(image_width*{2 ** aa_depth}/{SLOPE_MARGIN_RAYS})/log(2)))")


def terrain_slices(terrain_height: float, spikes: float, *, water_level: float = LOWLAND_BASE,
                   detail: float = 1.0, margins: tuple[float, ...] | None = None,
                   slopes: Sequence[float] | None = None, camera_altitude: float = CAMERA_ALTITUDE,
                   aa_depth: int = 3, pixel_share: float = ACCURACY_PIXEL_SHARE,
                   framing: Framing = PAPER_FRAMING) -> list[dict[str, str]]:
    """Box corners, max_gradient and top's bounds of each terrain slice, formatted for the template.

    With ``slopes`` (a genome's steepest radial slope in each slice, render/slopes.py) each
    slice's max_gradient is also held under the per-genome bound, ray_steepness (at most the
    picture's CameraSteepness) + slope_margin x its slope (for pictures anti-aliased
    ``aa_depth`` deep), when that is the lower one. Each slice's ``accuracy_reach`` (kilometres,
    "" for none) times the picture's PixelAngle is the coarsest accuracy its search may stop at
    (``pixel_share`` of a pixel's width at its near edge: ACCURACY_PIXEL_SHARE; 0, the accuracy alone).

    The boxes stop just under the water: the water is opaque, so rays that
    hit it need not search the drowned terrain behind it. ``top`` is the
    highest the terrain can be in a slice (metres); the template lowers a box
    to the highest the stand-in found there plus how much higher the ground can
    rise between its samples: ``top_slope`` (the slope envelope, or the
    max_gradient's bound where that is steeper) times their distance.
    """
    relief = max(terrain_height, 0.0)
    if margins is None:
        margins = slice_margins(relief)
    if slopes is not None and len(slopes) != len(SLICE_EDGES) - 1:
        raise ValueError(f"{len(slopes)} slopes for {len(SLICE_EDGES) - 1} terrain slices")
    slices = []
    for k, ((edge, next_edge), margin) in enumerate(zip(pairwise(SLICE_EDGES), margins, strict=True)):
        # neighbours overlap: a ray that meets the ground right at an edge is
        # then found by the nearer slice, never as the face of the farther box
        near = max(SLICE_EDGES[0], edge - SLICE_OVERLAP)
        far = min(SLICE_EDGES[-1], next_edge + SLICE_OVERLAP)
        top = LOWLAND_BASE + LOWLAND_RELIEF + relief * mountain_weight(far, framing) * PEAK_MARGIN + 1.0
        bottom = min(max(LOWLAND_BASE - 1.0, water_level - WATER_FLOOR_DEPTH), top - 1.0)
        envelope = slope_bound(relief, spikes, z_near=near, z_far=far, detail=detail, framing=framing)
        slices.append({
            # the box in the slice's own space, mirrored north-south (see the template)
            "min": format_vector(tuple(WORLD_SCALE * v for v in (-TERRAIN_HALF_WIDTH, bottom, -far))),
            "east": format_number(WORLD_SCALE * TERRAIN_HALF_WIDTH),
            "near": format_number(-WORLD_SCALE * near),
            "edge": format_number(edge),
            "terrain_gradient": format_number(terrain_gradient(relief, spikes, near, far, margin, detail=detail,
                                                               framing=framing)),
            "top": format_number(top),
            "top_slope": format_number(max(1.0, margin) * envelope),
            # the per-genome bound's parts ("": none, the envelope's bound alone)
            "ray_steepness": "" if slopes is None else format_number(ray_steepness(camera_altitude, bottom, top, near)),
            "slope_gradient": "" if slopes is None else f"{format_number(slopes[k])}*{slope_margin_text(aa_depth)}",
            "accuracy_reach": format_number(WORLD_SCALE * near * pixel_share) if pixel_share > 0 and near > 0 else "",
            "kind": slice_kind(near, far, framing),
        })
    return slices


def slice_kind(near: float, far: float, framing: Framing = PAPER_FRAMING) -> str:
    """Which part of the height a terrain slice between ``near`` and ``far`` (metres) evaluates:
    the lowland alone ("lowland": short of the mountains), the mountains at full weight ("full":
    beyond their ramp), on their ramp ("ramp"), or either by where each point lies ("select")."""
    start = float(format_number(framing.mountain_start))
    full = start + float(format_number(framing.mountain_ramp))
    if far <= start:
        return "lowland"
    if near >= full:
        return "full"
    return "ramp" if near >= start else "select"


#: Digits of the terrain's folded constants (terrain_terms): the products of the scene's own
#: 6-digit numbers, written closely enough that the folded terrain is the same function.
TERRAIN_DIGITS = 12


def _field_axes(heading: float | None) -> tuple[tuple[float, float], tuple[float, float]]:
    """The noise field's (east, north) per metre of the scene's x, and per metre of its z: turned by
    the camera's heading (degrees, clockwise: the camera looks along the scene's z, which is that
    compass heading in the field), its cosine and sine at 6 digits."""
    if heading is None:
        return (1.0, 0.0), (0.0, 1.0)
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    return ((float(format_number(c)), float(format_number(s))),
            (float(format_number(-s)), float(format_number(c))))


def terrain_terms(values: Mapping[str, float], *, kilometres: bool = False,
                  framing: Framing = PAPER_FRAMING) -> dict[str, str]:
    """The terrain's height (the template's terrain_height) with its constants folded, for the template.

    The height in metres at the scene's (x, z) in metres, or (``kilometres``) in kilometres at
    the point (x, -z) of the isosurfaces' mirrored, kilometre space (see the template): each
    noise's coordinates a linear form ``x*a + z*b + c`` of the frame's own x and z (the field's
    shift, turn and frequency folded in), the mountains' constants folded into the functions
    ``mountains`` (of the ridge value and the ranges' noise) and ``ramp`` (times the share of
    the ramp). The same values as the unfolded height up to rounding: fewer operations for
    POV-Ray's function machine, which runs the height at every step of every ray's search.
    """
    f = format_number

    def number(value: float) -> float:
        return float(f(value))

    def precise(value: float) -> str:
        return format_number(value, TERRAIN_DIGITS)

    shape = terrain_shape(values)
    height = number(max(values["terrain_height"], 1.0))
    spikes = values["terrain_spikes"]
    seed = values.get("terrain_seed", 0.0)
    shift = (number(FIELD_SHIFT_BY_SPIKES * _clamp(spikes, 0.0, 1.0) + SEED_STEP[0] * seed),
             number(FIELD_SHIFT_BY_HEIGHT * height + SEED_STEP[1] * seed))
    axes = _field_axes(camera_view(values, framing).heading)
    unit_x, unit_z = (1000.0, -1000.0) if kilometres else (1.0, 1.0)
    out = WORLD_SCALE if kilometres else 1.0

    def form(x: float, z: float, constant: float) -> str:
        """x*a + z*b + c in the frame's own x and z (no term of 0, no factor of 1; a negative
        factor written as a negative number, which costs no operation of its own)."""
        terms = [what if precise(value) == "1" else f"{what}*{precise(value)}"
                 for value, what in ((x, "x"), (z, "z")) if value != 0.0]
        sign = " - " if constant < 0 else " + "
        return " + ".join(terms) + sign + precise(abs(constant))

    def linear(axis: int, frequency: float, offset: float = 0.0) -> str:
        """The field's coordinate ``axis`` (0 east, 1 north) times ``frequency``, plus ``offset``."""
        a, b = axes[axis]
        return form(a * unit_x * frequency, b * unit_z * frequency, shift[axis] * frequency + offset)

    lowland_frequency, range_frequency = number(2.0 / TERRAIN_SCALE), number(0.6 / TERRAIN_SCALE)
    ridge_frequency, warp_frequency = number(1.0 / TERRAIN_SCALE), number(2.0 * math.pi / WARP_LENGTH)
    warp = number(WARP_SHIFT)
    maximum, ranges = number(shape.maximum), number(RANGES_MAXIMUM)
    linear_part, square_part = number(2.0 - shape.sharpness), number(shape.sharpness - 1.0)
    start, length = number(framing.mountain_start), number(framing.mountain_ramp)
    floor = number(RANGE_FLOOR)
    return {
        "lowland_base": precise(LOWLAND_BASE * out),
        "lowland_relief": precise(LOWLAND_RELIEF * out),
        "lowland_x": linear(0, lowland_frequency),
        "lowland_z": linear(1, lowland_frequency),
        "ranges_x": linear(0, range_frequency, 17.3),
        "ranges_z": linear(1, range_frequency, 4.1),
        "ridge_x": linear(0, ridge_frequency),
        "ridge_z": linear(1, ridge_frequency),
        "warp_x": linear(1, warp_frequency, 1.3),   # the east coordinate's warp: a sine of the north
        "warp_z": linear(0, warp_frequency, 0.4),
        "warp": precise(warp * ridge_frequency),
        # ridge value r, ranges' noise n: height x ranges (a floor, then growing with n up to its
        # maximum) x profile (r over its maximum, blended towards its square by the sharpness)
        "profile_linear": precise(linear_part / maximum),
        "profile_square": precise(square_part / maximum ** 2),
        "ranges_floor": precise(height * out * floor),
        "ranges_rise": precise(height * out * (1.0 - floor) / ranges),
        "ranges_maximum": f(ranges),
        # the scene's z less where the mountains begin, and less where they stand full; the
        # ramp's share, (z - start)/length
        "start": form(0.0, unit_z, -start),
        "full": form(0.0, unit_z, -(start + length)),
        "ramp": form(0.0, unit_z / length, -start / length),
    }


def cloud_layers(altitude: float, thickness: float, density: float,
                 sun: Sequence[float], sky: Sequence[float], low_sun: float,
                 to_sun: Sequence[float] = (0.0, 1.0, 0.0)) -> list[dict[str, str]]:
    """The cloud layers, bottom first: altitude, colours and opacity, formatted for the template.

    The clouds are CLOUD_LAYERS horizontal slices through one 3D cloud field
    between the base (cloud_altitude) and the top (base + depth): no media, so a
    picture's clouds do not depend on how many samples it takes. Each slice holds
    a share of the optical depth (density x thickness). Seen from below, a thick
    cloud's base is darker (the light it lets through), its edges lit: the colour
    falls from the edge to the core with the optical depth, and stays under
    CLOUD_PEAK in linear light. Each slice also has shaded colours, where the cloud
    field towards the sun (``sunward`` metres along ``to_sun``, the unit vector to it:
    through the layer above the slice, farther for a low sun) is dense: the sun's
    share of its light falls to a fifth there, the sky's stays.
    """
    depth = density * thickness  # optical depth of the whole slab where the field is dense
    share = depth / CLOUD_LAYERS
    layers = []
    for k in range(CLOUD_LAYERS):
        height = altitude + thickness * (k + 0.5) / CLOUD_LAYERS
        above = depth * (CLOUD_LAYERS - k - 0.5) / CLOUD_LAYERS  # optical depth above the slice
        lit = math.exp(-0.35 * above)
        def light(scale: float, lit: float = lit, shade: float = 1.0) -> tuple[float, ...]:
            raw = [scale * (0.75 * sc * shade * (0.25 + 0.75 * lit) + 0.55 * kc) for sc, kc in zip(sun, sky, strict=True)]
            peak = max(raw)
            return tuple(c * min(1.0, CLOUD_PEAK / peak) for c in raw) if peak > 0 else tuple(raw)
        above_metres = thickness * (CLOUD_LAYERS - k) / CLOUD_LAYERS
        sunward = min(CLOUD_SHADE_REACH, CLOUD_SHADE_STEP + above_metres / max(to_sun[1], 0.2))
        core_opacity = 1.0 - math.exp(-share)
        edge_opacity = 1.0 - math.exp(-0.35 * share)
        layers.append({
            "altitude": format_number(height),
            "edge_colour": format_vector(light(1.1 + 0.3 * low_sun)),
            "core_colour": format_vector(light(0.9)),
            "shaded_edge_colour": format_vector(light(1.1 + 0.3 * low_sun, shade=CLOUD_SHADE)),
            "shaded_core_colour": format_vector(light(0.9, shade=CLOUD_SHADE)),
            "sunward": format_number(sunward),
            "edge_transmit": format_number(1.0 - edge_opacity),
            "core_transmit": format_number(1.0 - core_opacity),
        })
    return layers


def terrain_bounds(terrain_height: float) -> tuple[float, float]:
    """The lowest and highest the terrain's height can be, in metres (its boxes' bottom and top).

    The height map (export/heightmap.py) maps this range to its grey levels.
    """
    relief = max(terrain_height, 1.0)
    return LOWLAND_BASE - 1.0, LOWLAND_BASE + LOWLAND_RELIEF + relief * PEAK_MARGIN + 1.0


def genome_slices(genome: Genome, slopes: Sequence[float] | None = None,
                  quality: str = Quality.FINAL) -> list[dict[str, str]]:
    """A genome's terrain slices (terrain_slices), bounded by its measured ``slopes`` if any (with
    the margin of the quality's anti-aliasing)."""
    v = genome.values
    height = max(v["terrain_height"], 1.0)
    framing = genome_framing(genome)
    return terrain_slices(height, v["terrain_spikes"], water_level=v["water_level"],
                          detail=terrain_shape(v).detail, margins=slice_margins(height, bool(genome.extra_genes)),
                          slopes=slopes, camera_altitude=camera_view(v, framing).altitude,
                          aa_depth=PRESETS[quality_of(quality)].aa_depth,
                          pixel_share=0.0 if genome.extra_genes else ACCURACY_PIXEL_SHARE, framing=framing)


def with_slopes(genome: Genome, values: Mapping[str, object], slopes: Sequence[float] | None,
                quality: str) -> dict[str, object]:
    """``scene_values(genome, quality)`` made ``scene_values(genome, quality, slopes)``, the rest not worked out again."""
    return dict(values) if slopes is None else {**values, "terrain_slices": genome_slices(genome, slopes, quality)}


def scene_values(genome: Genome, quality: str, slopes: Sequence[float] | None = None) -> dict[str, object]:
    """Every number the template needs, formatted, from a genome's decoded values.

    ``slopes``: the genome's measured slopes (render/slopes.py), which bound each terrain
    slice's search tighter (terrain_slices); None, the envelope's bound alone.
    """
    quality_of(quality)  # the scene is the same at every quality; a wrong name is still an error
    v = genome.values
    elevation = _clamp(v["sun_elevation"], -5.0, 90.0)
    low_sun = math.exp(-max(elevation, 0.0) / 12.0)  # 1 at the horizon, ~0 above 40 degrees
    zenith = _mix((0.06, 0.20, 0.58), (0.05, 0.07, 0.20), low_sun)
    horizon = _mix((0.55, 0.68, 0.86), (0.95, 0.48, 0.22), low_sun)
    lighting = profile_lighting(genome.profile)
    strength = lighting.sun * (SUN_LOW + (SUN_HIGH - SUN_LOW) * (1.0 - low_sun)
                               + 0.2 * math.sin(math.radians(max(elevation, 0.0))))
    sun_hue = _mix((1.0, 0.96, 0.88), (1.0, 0.50, 0.20), low_sun)
    sun = tuple(c * strength for c in sun_hue)
    ambient_light = _mix(horizon, zenith, 0.5)
    framing = genome_framing(genome)
    camera = camera_view(v, framing)
    # the view turns with camera_heading: in the scene the camera looks north, so the sun
    # and the terrain's noise field turn the other way around it
    to_sun = sun_direction(elevation, v["sun_heading"] - (camera.heading or 0.0))
    sky_light_direction = _unit((SKY_LIGHT_TILT * to_sun[0], 1.0, SKY_LIGHT_TILT * to_sun[2]))
    bounce_direction = _unit((-to_sun[0], BOUNCE_ELEVATION * math.hypot(to_sun[0], to_sun[2]) + 1e-3, -to_sun[2]))
    dome = _mix(DOME_DAY, DOME_DUSK, low_sun)
    ahead = max(0.0, to_sun[2] / max(math.hypot(to_sun[0], to_sun[2]), 1e-6))  # 1: the sun straight ahead
    bounce = tuple(lighting.bounce_light * c * w + BACK_FILL * ahead * d
                   for c, w, d in zip(sun, (1.0, 0.92, 0.78), dome, strict=True))
    # from behind the camera, whichever way it looks (camera_heading turns the view, not this)
    fill_direction = _unit((0.0, CAMERA_FILL_ELEVATION, -math.sqrt(1.0 - CAMERA_FILL_ELEVATION ** 2)))
    fill = tuple(lighting.camera_fill * 0.5 * (d + h) for d, h in zip(dome, sun_hue, strict=True))
    sun_glare = tuple(c / max(sun_hue) for c in sun_hue)
    air = _mix(_mix(AIR_DAY, AIR_DUSK, low_sun), (0.8, 0.8, 0.8), AIR_WHITE)
    air = _mix(air, tuple(0.85 * c for c in sun_glare), HAZE_FORWARD * max(0.0, to_sun[2]) * (1.0 - to_sun[1]))
    glow = tuple(0.85 * c for c in _mix((1.0, 0.95, 0.80), (1.0, 0.62, 0.30), low_sun))

    height = max(v["terrain_height"], 1.0)
    shape = terrain_shape(v)
    water = v["water_level"]
    waves = max(v["water_waves"], 0.0)
    roughness = _clamp(v["water_roughness"], 0.0, 1.0)

    terrain_bottom, terrain_top = terrain_bounds(height)
    stand_in_lowland_drop = STAND_IN_DROP_METRES + STAND_IN_DROP_RELIEF * LOWLAND_RELIEF
    stand_in_drop = max(stand_in_lowland_drop, STAND_IN_DROP_METRES + STAND_IN_DROP_RELIEF * shape.fine * height)
    ground_bottom = terrain_bottom - stand_in_drop - 1.0
    ground_span = terrain_top - ground_bottom + 1.0

    def ground_stop(altitude: float) -> float:
        return _clamp((altitude - ground_bottom) / ground_span, 0.0, 1.0)

    desert = desert_share(material_rgb(v, "grass"))
    run_up = WET_RUN_UP + WET_RUN_UP_PER_WAVE * waves
    beach = BEACH + BEACH_PER_WAVE * waves
    wet_top = ground_stop(water + run_up)
    sand_bottom = max(wet_top, ground_stop(water + run_up + beach))
    sand_top = max(sand_bottom, ground_stop(water + run_up + beach + DESERT_SAND * desert))
    vegetation_bottom = max(sand_top, ground_stop(water + run_up + beach + BEACH_BLEND
                                                  + (DESERT_SAND + DESERT_BLEND) * desert))
    sand_jitter = BEACH_JITTER * beach + DESERT_JITTER * desert
    grass_line = max(vegetation_bottom, ground_stop(LOWLAND_BASE + LOWLAND_RELIEF + 0.15 * height))
    rock_line = max(grass_line, ground_stop(LOWLAND_BASE + LOWLAND_RELIEF + 0.30 * height))
    snow_altitude = LOWLAND_BASE + LOWLAND_RELIEF + SNOW_LINE_BASE + SNOW_LINE_SHARE * height
    snow_line = max(rock_line, (snow_altitude - ground_bottom) / ground_span)
    snow_full = snow_line + (SNOW_BLEND_SHARE * height + 150.0) / ground_span
    snow_jitter = SNOW_JITTER_SHARE * height / ground_span if snow_line < 1.0 else 0.0
    wave = _clamp(waves / 100.0, 0.0, 1.0)
    swell = 120.0 + 240.0 * wave
    octaves = [(swell * length, (0.035 + 0.08 * wave) * strength) for length, strength in WAVE_OCTAVES]
    # (the normal map averages its octaves: each tilts the water by a fifth of its strength)
    octaves.append((RIPPLE_LENGTH, 0.06 + 0.27 * roughness))
    octaves.append((RIPPLE_LENGTH / FINE_RIPPLE_RATIO, 0.045 + 0.2 * roughness))
    water_diffuse = 0.05 + roughness + 0.002 * waves
    # the pigment carries what the diffuse did: the deep water looks as before, the
    # shallows show the bottom (the sand's colour, darkened and tinted by the water)
    diffuse = max(0.6, water_diffuse)
    deep = tuple(c * max(WATER_BODY_FLOOR, water_diffuse / diffuse) for c in (0.01, 0.04, 0.06))
    sand = _colour(v, "sand")
    shore = tuple(c * SHORE_WATER * t for c, t in zip(sand, (0.85, 0.95, 0.95), strict=True))
    shallow = _mix(tuple(c * t for c, t in zip(shore, (0.45, 0.75, 0.8), strict=True)), deep, 0.4)

    thickness = max(v["cloud_depth"], 0.0) * CLOUD_DEPTH_UNIT
    density = max(v["cloud_density"], 0.0)
    altitude = v["cloud_altitude"]
    mix = _clamp(v["cloud_mix"], 0.0, 1.0)
    clouds = thickness >= 1.0 and density > 0.0
    cloud_edge = 0.72 - 0.5 * mix
    layers = cloud_layers(altitude, thickness, density, sun, ambient_light, low_sun, to_sun)
    f = format_number
    fv = format_vector
    return {
        "trace_level": str(TRACE_LEVEL),
        "camera_x": f(0.0),
        "camera_z": f(0.0),
        "fade_origin": "",
        "camera_altitude": f(camera.altitude),
        "look_at_altitude": f(camera.look_at_altitude),
        "look_at_distance": f(LOOK_AT_DISTANCE),
        "camera_angle": f(camera.angle),
        "camera_pitch": f(camera_pitch(camera)),
        "sun_direction": fv(to_sun),
        "sun_x": f(to_sun[0]),
        "sun_y": f(to_sun[1]),
        "sun_z": f(to_sun[2]),
        "sun_colour": fv(sun),
        "zenith_colour": fv(zenith),
        "horizon_colour": fv(horizon),
        "sky_blend": f(0.35 - 0.15 * low_sun),
        "glow_colour": fv(glow),
        "halo_power": f(HALO_POWER),
        "halo_transmit": f(1.0 - HALO),
        "glow_transmit": f(1.0 - AUREOLE),
        "glow_power": f(AUREOLE_POWER[0] + (AUREOLE_POWER[1] - AUREOLE_POWER[0]) * (1.0 - low_sun)),
        "ambient_light": fv(ambient_light),
        "ambient": f(lighting.ambient),
        "sky_light_direction": fv(sky_light_direction),
        "sky_light_colour": fv(tuple(lighting.sky_light * c for c in dome)),
        "camera_fill_direction": fv(fill_direction) if lighting.camera_fill > 0.0 else "",
        "camera_fill_colour": fv(fill),
        "bounce_direction": fv(bounce_direction),
        "bounce_colour": fv(bounce),
        "world_scale": f(WORLD_SCALE),
        "metres_per_unit": f(1.0 / WORLD_SCALE),
        "air_distance": f(AIR_DISTANCE * WORLD_SCALE),
        "air_offset": f(0.0),
        "air_altitude": f(AIR_ALTITUDE * WORLD_SCALE),
        "air_colour": fv(air),
        "air_filter": f(AIR_FILTER),
        "ridge_h": f(shape.h),
        "ridge_lacunarity": f(RIDGE_LACUNARITY),
        "ridge_offset": f(RIDGE_OFFSET),
        "octaves": str(shape.octaves),
        "ridge_gain": f(shape.gain),
        "mountain_start": f(framing.mountain_start),
        "mountain_ramp": f(framing.mountain_ramp),
        "terrain_slices": genome_slices(genome, slopes, quality),
        "height_terms": terrain_terms(v, framing=framing),
        "terrain_terms": terrain_terms(v, kilometres=True, framing=framing),
        "stand_in_columns": str(STAND_IN_GRID[0]),
        "stand_in_rows": str(STAND_IN_GRID[1]),
        "mirror_columns": str(MIRROR_GRID[0]),
        "mirror_rows": str(MIRROR_GRID[1]),
        "stand_in_west": f(-TERRAIN_HALF_WIDTH),
        "stand_in_width": f(2.0 * TERRAIN_HALF_WIDTH),
        "stand_in_depth": f(TERRAIN_DEPTH),
        "stand_in_bottom": f(terrain_bottom - stand_in_drop),
        "stand_in_span": f(terrain_top - terrain_bottom + stand_in_drop),
        "stand_in_drop": f(stand_in_drop),
        "stand_in_lowland_drop": f(stand_in_lowland_drop),
        "stand_in_drop_metres": f(STAND_IN_DROP_METRES),
        "stand_in_crop": stand_in_crop(to_sun, bool(genome.extra_genes)),
        "stand_in_bands": stand_in_bands(stand_in_crop(to_sun, bool(genome.extra_genes)), bool(genome.extra_genes)),
        "view_spread": f(VIEW_SPREAD),
        "view_reach": f(VIEW_REACH),
        "slice_overlap": f(SLICE_OVERLAP),
        "accuracy": f(shape.accuracy * WORLD_SCALE),
        "sand_colour": fv(_colour(v, "sand")),
        "grass_colour": fv(_colour(v, "grass")),
        "rock_colour": fv(_colour(v, "rock")),
        "snow_colour": fv((0.80, 0.83, 0.88)),
        "wet_sand_darkening": f(WET_SAND),
        "grass_detail": f(GRASS_DETAIL),
        "strata_tilt": fv(STRATA_TILT),
        "slope_step": f(SLOPE_STEP),
        "slope_step_across": f(SLOPE_STEP * math.sqrt(3.0) / 2.0),
        "slope_step_back": f(SLOPE_STEP / 2.0),
        "slope_jitter": f(SLOPE_JITTER),
        "slope_jitter_frequency": f(1.0 / SLOPE_JITTER_LENGTHS[0]),
        "slope_jitter_frequency_fine": f(1.0 / SLOPE_JITTER_LENGTHS[1]),
        "grass_angle": f(GRASS_ANGLE),
        "scree_angle": f(SCREE_ANGLE),
        "rock_angle": f(ROCK_ANGLE),
        "snow_angle": f(SNOW_ANGLE),
        "snow_rock_angle": f(SNOW_ROCK_ANGLE),
        # POV-Ray's slope pattern: 1 - the angle/180 degrees
        "strata_slopes": [f(1.0 - a / 180.0) for a in reversed(STRATA_ANGLES)],
        "jitter_frequency": f(ground_span / JITTER_LENGTHS[0]),
        "jitter_frequency_fine": f(ground_span / JITTER_LENGTHS[1]),
        "wet_jitter": f(BAND_JITTER["wet"] / ground_span),
        "sand_jitter": f(sand_jitter / ground_span),
        "rock_jitter": f(ROCK_JITTER_SHARE * height / ground_span),
        "snow_jitter": f(snow_jitter),
        "wet_top": f(wet_top),
        "sand_bottom": f(sand_bottom),
        "sand_top": f(sand_top),
        "vegetation_bottom": f(vegetation_bottom),
        "grass_line": f(grass_line),
        "rock_line": f(rock_line),
        "snow_line": f(snow_line),
        "snow_full": f(snow_full),
        "ground_span": f(ground_span),
        "ground_bottom": f(ground_bottom),
        "water_level": f(water),
        "water_colour": fv(deep),
        "shallow_water_colour": fv(shallow),
        "shore_water_colour": fv(shore),
        "shallow_depth": f(SHALLOW_DEPTH),
        "mirror_veil_colour": fv(air),
        "mirror_veil_transmit": f(1.0 - MIRROR_VEIL),
        "wave_tilt_share": f(WAVE_TILT_SHARE),
        "water_octaves": [{"strength": f(min(WAVE_TILT_MAX, strength)), "length": f(length),
                           "across": f(0.5 * length)} for length, strength in octaves],
        # Waves and ripples too small for a pixel fade out of the normal (see the
        # template); what they do to the water's look stays in its finish: a rough,
        # choppy surface mirrors less, shows more of its own colour and spreads the
        # sun's glint wider.
        "water_diffuse": f(diffuse),
        # the sun's glint: a narrow path, never a white sheen over the water
        "water_specular": f(WATER_SPECULAR * (1.0 - 1.5 * roughness)),
        "water_specular_roughness": f(0.002 + 0.01 * roughness + 0.0001 * waves),
        "shallow_share": f(SHALLOW_SHARE),
        "shore_depth": f(SHORE_DEPTH + 0.04 * waves),
        "shore_reflection": f(SHORE_REFLECTION),
        "reflection_min": f(_clamp(0.06 - 0.1 * roughness, 0.02, 0.06)),
        "reflection_max": f(_clamp(0.9 - 2.0 * roughness - 0.004 * waves, 0.15, 0.9)),
        "clouds": clouds,
        "cloud_layers": layers,
        "cloud_turbulence": f(0.1 + 0.9 * mix),
        "cloud_edge": f(cloud_edge),
        "cloud_core": f(cloud_edge + 0.18),
        "cloud_scale": f(9000.0),
        "cloud_scale_vertical": f(3000.0),
    }


def _template(name: str = TEMPLATE_NAME) -> jinja2.Template:
    return template_environment(html=False).get_template(name)


def render_template(name: str, values: Mapping[str, object]) -> str:
    """A scene template of templates/ (the landscape, the height map, a probe) filled with ``values``."""
    return _template(name).render(**values)


def scene_text(genome: Genome, quality: str = Quality.DRAFT, slopes: Sequence[float] | None = None) -> str:
    """The POV-Ray scene of a genome at a quality preset (same inputs, same text); ``slopes``
    as scene_values takes them."""
    return _template().render(**scene_values(genome, quality, slopes))


def genome_list(layout: Layout, generation: int | Iterable[Genome]) -> list[Genome]:
    """The genomes of a generation (a number, read from its files) or the given ones."""
    if isinstance(generation, int):
        from terravolve.model.genome_xml import read_genome

        return [read_genome(path) for path in layout.genome_files(generation)]
    return list(generation)


def write_scene(layout: Layout, genome: Genome, quality: str = Quality.DRAFT,
                values: Mapping[str, object] | None = None) -> tuple[Path, str]:
    """Write a genome's scene ``renders/gen-N/.work/<id>.pov`` from the genome (or from its
    ``values``, scene_values' or with_slopes'); its path and text.

    Whatever the file held is replaced (it is left alone only when its text is
    already right): a scene on disk, edited or received, is never what is rendered.
    """
    text = scene_text(genome, quality) if values is None else _template().render(**values)
    path = layout.scene_file(genome.id)
    atomic.write_if_changed(path, text.encode("utf-8"))
    return path, text


def write_scenes(layout: Layout, generation: int | Iterable[Genome], quality: str = Quality.DRAFT) -> list[Path]:
    """Write the scenes of a generation (a number) or of given genomes (see ``write_scene``)."""
    return [write_scene(layout, genome, quality)[0] for genome in genome_list(layout, generation)]
