"""GCF and Kolmogorov complexity against the definition in docs/architecture.md and reference values."""

from __future__ import annotations

import functools
import tempfile
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.stats import spearmanr

from terravolve.core.images import grey8, read_grey8, read_rgb8, write_png
from terravolve.score.measures import (
    COMBINATIONS,
    MEASURES,
    TIED_SCORE,
    canonical_measure,
    combine,
    components,
    load_plugins,
    measure_names,
    normalise,
    ranks,
    weighted_terms,
)
from terravolve.score.pixels import (
    BLOCK_PIXELS,
    COLOUR_BLOCK,
    box_counting_dimension,
    colourfulness,
    fractal,
    gcf,
    gcf_levels,
    gcf_weights,
    horizon,
    horizon_row,
    kolmogorov,
)
from tests.helpers.pictures import checkerboard, noise, ramp, reference_colourfulness, reference_gcf_levels, uniform

# Copies of docs/contact-sheet-{draft,final}.png as they were on 2026-12-20: fixed test data, so
# re-making the docs pictures (docs/pictures.py) changes no test.
GOLDEN = Path(__file__).resolve().parents[1] / "golden"


@functools.cache
def rendered_pictures() -> tuple[np.ndarray, ...]:
    """The 32 real renders (320x240, 16 drafts and their 16 finals) of the contact sheets in tests/golden/."""
    pictures = []
    for sheet in ("draft", "final"):
        rgb = read_rgb8(GOLDEN / f"contact-sheet-{sheet}.png")  # 4x4 cells of 320x240, 4-pixel gutters
        pictures += [np.ascontiguousarray(rgb[row * 244:row * 244 + 240, column * 324:column * 324 + 320])
                     for row in range(4) for column in range(4)]
    return tuple(pictures)


def landscape_like(seed: int, shape: tuple[int, int], grain: float) -> np.ndarray:
    """Smooth waves with noise of ``grain`` grey levels: closer to a render than pure noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[:shape[0], :shape[1]]
    period = 13.0 + 30.0 * seed
    waves = 120 + 50 * np.sin(x / period) + 40 * np.cos(y / (0.7 * period))
    grey: np.ndarray = (waves + rng.normal(0, grain, shape)).clip(0, 255).astype(np.uint8)
    return grey

#: GCF reference values of 1024x768 pictures, as docs/architecture.md gives them.
REFERENCE_VALUES = [
    (lambda: uniform(128), 0.0),
    (lambda: checkerboard(8), 28.2871),
    (lambda: checkerboard(1), 11.9910),
    (ramp, 1.3779),
]


@pytest.mark.parametrize(("image", "expected"), REFERENCE_VALUES,
                         ids=["uniform", "checkerboard-8", "checkerboard-1", "ramp"])
def test_design_reference_values(image: Callable[[], npt.NDArray[np.uint8]], expected: float) -> None:
    grey = image()
    assert grey.shape == (768, 1024)
    assert round(gcf(grey), 4) == expected


def test_checkerboard_top_left_is_black() -> None:
    board = checkerboard(8)
    assert board[0, 0] == 0 and board[0, 8] == 255 and board[8, 8] == 0


def test_weights_are_the_published_polynomial() -> None:
    weights = gcf_weights()
    assert weights.shape == (9,)
    assert weights[0] == pytest.approx((-0.406385 / 9 + 0.334573) / 9 + 0.0877526)
    assert weights[8] == pytest.approx(-0.406385 + 0.334573 + 0.0877526)


def test_levels_sum_to_gcf_and_match_the_plain_float64_definition() -> None:
    grey = noise(11, (768, 1024))
    levels = gcf_levels(grey)
    assert levels.shape == (9,)
    assert levels == pytest.approx(reference_gcf_levels(grey), rel=0, abs=1e-6)
    assert gcf(grey) == pytest.approx(float(levels @ gcf_weights()), rel=1e-12)


# Levels of BLOCK_PIXELS or more are taken in float32 blocks. L <= 100 is rounded to half an
# ulp of float32 (3.8e-6), so one |ΔL| is off by at most 7.6e-6 plus its own rounding; a mean
# of such errors is no larger, and 1e-5 bounds it. (They mostly cancel: 1024x768 noise is within 1e-6.)
BLOCKED_SHAPES = [(768, 1024), (383, 511), (181, 183), (200, 333), (3, 40000), (40000, 3), (2, 20000),
                  (1, 40000), (257, 129), (64, 1024)]


@pytest.mark.parametrize("shape", BLOCKED_SHAPES, ids=[f"{h}x{w}" for h, w in BLOCKED_SHAPES])
def test_blocked_levels_match_the_plain_float64_definition(shape: tuple[int, int]) -> None:
    assert shape[0] * shape[1] >= BLOCK_PIXELS
    for grey in (noise(shape[0] + shape[1], shape), landscape_like(1, shape, 5.0)):
        assert gcf_levels(grey) == pytest.approx(reference_gcf_levels(grey), rel=0, abs=1e-5)


def test_real_renders_match_the_plain_float64_definition() -> None:
    for rgb in rendered_pictures()[::5]:
        grey = grey8(rgb)
        assert gcf_levels(grey) == pytest.approx(reference_gcf_levels(grey), rel=0, abs=1e-5)


def test_one_pixel_checkerboard_has_contrast_only_at_level_one() -> None:
    levels = gcf_levels(checkerboard(1))
    assert levels[0] == pytest.approx(100.0)  # every neighbour differs by L = 100
    assert np.all(levels[1:] == 0)            # 2x2 means are all 0.5


@given(value=st.integers(0, 255), height=st.integers(1, 300), width=st.integers(1, 300))
@settings(max_examples=40, deadline=None)
def test_uniform_images_have_gcf_zero_at_any_size(value: int, height: int, width: int) -> None:
    assert gcf(uniform(value, height, width)) == 0.0


@given(grey=arrays(np.uint8, st.tuples(st.integers(1, 70), st.integers(1, 70))))
@settings(max_examples=150, deadline=None)
def test_any_size_matches_the_plain_definition(grey: np.ndarray) -> None:
    # Odd sizes drop a row or column per level, tiny ones lose levels: both as the plain code.
    # 1e-5 bounds level 1's float32 rounding (half an ulp of L <= 100 per pixel, two per pair).
    assert gcf_levels(grey) == pytest.approx(reference_gcf_levels(grey), rel=0, abs=1e-5)


@pytest.mark.parametrize(("shape", "live_levels"), [
    ((1, 1), 0), ((1, 2), 1), ((2, 1), 1), ((3, 5), 2), ((511, 300), 8), ((512, 300), 9), ((2, 600), 2)])
def test_vanished_levels_contribute_zero(shape: tuple[int, int], live_levels: int) -> None:
    levels = gcf_levels(noise(12, shape))
    assert np.all(levels[live_levels:] == 0)
    assert np.all(levels[:live_levels] > 0)


def test_sizes_below_2_to_the_9_work() -> None:
    for shape in [(1, 1), (1, 9), (7, 1), (13, 17), (255, 101)]:
        value = gcf(noise(13, shape))
        assert np.isfinite(value) and value >= 0


power_of_two_images = arrays(
    np.uint8, st.tuples(st.sampled_from([1, 2, 4, 8, 16, 32, 64]),
                        st.sampled_from([1, 2, 4, 8, 16, 32, 64])))


@given(grey=power_of_two_images)
@settings(max_examples=80, deadline=None)
def test_gcf_is_not_negative_and_invariant_under_flips(grey: np.ndarray) -> None:
    # Power-of-two sides so no level drops a row or column (which breaks the symmetry).
    value = gcf(grey)
    assert value >= 0
    for turned in (grey[:, ::-1], grey[::-1, :], np.rot90(grey, 2)):
        assert gcf(np.ascontiguousarray(turned)) == pytest.approx(value, rel=1e-5, abs=1e-6)


def test_flip_invariance_at_the_reference_size() -> None:
    grey = noise(14, (768, 1024))
    value = gcf(grey)
    for turned in (grey[:, ::-1], grey[::-1, :], np.rot90(grey, 2)):
        assert gcf(np.ascontiguousarray(turned)) == pytest.approx(value, rel=1e-6)


@given(rgb=arrays(np.uint8, st.tuples(st.integers(1, 40), st.integers(1, 40), st.just(3))))
@settings(max_examples=30, deadline=None)
def test_gcf_of_an_rgb_picture_is_gcf_of_its_grey_conversion(rgb: np.ndarray) -> None:
    with tempfile.TemporaryDirectory() as folder:
        write_png(Path(folder) / "rgb.png", rgb)
        write_png(Path(folder) / "grey.png", grey8(rgb))
        from_rgb, from_grey = read_grey8(Path(folder) / "rgb.png"), read_grey8(Path(folder) / "grey.png")
    assert np.array_equal(from_rgb, from_grey)
    assert gcf(from_rgb) == gcf(from_grey)
    assert kolmogorov(from_rgb) == kolmogorov(from_grey)


def test_8_and_16_bit_pngs_give_the_same_scores(tmp_path: Path) -> None:
    rgb = np.dstack([checkerboard(3, 96, 128), ramp(96, 128), noise(15, (96, 128))])
    write_png(tmp_path / "8.png", rgb)
    write_png(tmp_path / "16.png", rgb.astype(np.uint16) * 257)
    eight, sixteen = read_grey8(tmp_path / "8.png"), read_grey8(tmp_path / "16.png")
    for measure in MEASURES.values():
        assert measure(eight) == measure(sixteen)


@given(value=st.integers(0, 255), height=st.integers(8, 200), width=st.integers(8, 200),
       seed=st.integers(0, 2**32 - 1))
@settings(max_examples=30, deadline=None)
def test_kolmogorov_of_a_constant_is_below_noise(value: int, height: int, width: int,
                                                 seed: int) -> None:
    constant = kolmogorov(uniform(value, height, width))
    random = kolmogorov(noise(seed, (height, width)))
    assert 0 < constant < random


def test_kolmogorov_orders_structure() -> None:
    assert kolmogorov(uniform(7)) < kolmogorov(checkerboard(8)) < kolmogorov(noise(16, (768, 1024)))
    assert kolmogorov(noise(16, (768, 1024))) == pytest.approx(1.0, abs=0.01)


def _zlib_9(grey: np.ndarray) -> float:
    """Version 1 of kolmogorov: the zlib level-9 size of the grey bytes over their number."""
    return len(zlib.compress(grey.tobytes(), 9)) / grey.size


def test_kolmogorov_orders_pictures_as_its_zlib_version_did() -> None:
    # Version 2 compresses with zstd level 1 (35x faster than zlib level 9): other values,
    # the same order of complexity on real renders and on varied synthetic images.
    renders = [grey8(rgb) for rgb in rendered_pictures()[:16]]  # the drafts, as the measures see them
    shape = (240, 320)
    synthetic = [landscape_like(seed, shape, grain) for seed in range(3) for grain in (0.0, 2.0, 8.0, 30.0)]
    synthetic += [checkerboard(block, *shape) for block in (1, 8)] + [ramp(*shape), uniform(90, *shape)]
    synthetic += [(noise(levels, shape) % levels * (255 // (levels - 1))).astype(np.uint8) for levels in (2, 4, 16)]
    pictures = renders + synthetic
    old, new = np.array([_zlib_9(p) for p in pictures]), np.array([kolmogorov(p) for p in pictures])
    # Measured: 0.988 on the drafts, 0.99 on all (0.97 over 16 allows a few swaps of near neighbours).
    assert spearmanr(old[:16], new[:16]).statistic >= 0.97
    assert spearmanr(old, new).statistic >= 0.97
    assert MEASURES["kolmogorov"].version.startswith("2-zstd")


def test_colourfulness_is_the_exact_integer_definition() -> None:
    rng = np.random.default_rng(21)
    pictures = [rng.integers(0, 256, shape, dtype=np.uint8)
                for shape in [(1, 1, 3), (1, 65, 3), (13, 7, 3), (7, 3 * COLOUR_BLOCK // 7 + 5, 3), (100, 33, 4)]]
    extreme = np.zeros((300, 400, 3), dtype=np.uint8)
    extreme[::2, :, :2] = 255  # 2·yb = ±510 in alternate rows: the largest squares the sums hold
    extreme[1::2, :, 2] = 255
    pictures += [extreme, *rendered_pictures()[:4]]
    for rgb in pictures:
        assert colourfulness(rgb) == reference_colourfulness(rgb)  # exactly: the sums are exact


def test_measures_are_deterministic() -> None:
    grey = noise(17, (120, 160))
    for measure in MEASURES.values():
        assert measure(grey) == measure(grey.copy())


def test_measures_refuse_what_is_not_an_8_bit_grey_image() -> None:
    with pytest.raises(ValueError):
        gcf(np.zeros((4, 4), dtype=np.float32))
    with pytest.raises(ValueError):
        gcf(np.zeros((4, 4, 3), dtype=np.uint8))


# --- registry, normalisation, combination -------------------------------------------------

def test_registry_every_measure_gives_a_float() -> None:
    grey = noise(18, (30, 40))
    for name, measure in MEASURES.items():
        assert measure.name == name and measure.description and measure.version
        assert isinstance(measure(grey), float)


def test_measure_names_are_measures_then_combinations() -> None:
    assert measure_names() == ["gcf", "kolmogorov", "colourfulness", "fractal", "horizon", "taste",
                               "both"]
    for name in COMBINATIONS:
        assert all(part in MEASURES for part in components(name))
    with pytest.raises(KeyError, match="unknown measure"):
        components("beauty")


def test_normalise_is_min_max_to_0_1() -> None:
    assert list(normalise([2.0, 4.0, 3.0])) == [0.0, 1.0, 0.5]
    assert list(normalise([-1.0, 9.0])) == [0.0, 1.0]


def test_normalise_when_all_are_equal() -> None:
    assert list(normalise([3.5, 3.5, 3.5])) == [TIED_SCORE] * 3
    assert list(normalise([1.0])) == [TIED_SCORE]
    assert TIED_SCORE == 0.5


def test_both_is_the_mean_of_normalised_measures() -> None:
    raw = {"gcf": np.array([10.0, 20.0, 15.0]), "kolmogorov": np.array([0.3, 0.1, 0.5])}
    # gcf -> 0, 1, 0.5; kolmogorov -> 0.5, 0, 1
    assert list(combine(raw, "both")) == pytest.approx([0.25, 0.5, 0.75])


def test_both_with_one_measure_all_equal_lets_the_other_decide() -> None:
    raw = {"gcf": np.array([5.0, 5.0, 5.0]), "kolmogorov": np.array([0.2, 0.9, 0.4])}
    total = combine(raw, "both")
    assert np.argsort(-np.asarray(total)).tolist() == np.argsort(-raw["kolmogorov"]).tolist()
    assert list(total) == pytest.approx([0.25, 0.75, (0.5 + 2 / 7) / 2])


def test_a_single_measure_total_is_its_raw_value() -> None:
    raw = {"gcf": np.array([1.5, 0.5]), "kolmogorov": np.array([0.2, 0.9])}
    assert list(combine(raw, "gcf")) == [1.5, 0.5]
    assert list(combine(raw, "kolmogorov")) == [0.2, 0.9]
    with pytest.raises(KeyError):
        combine({"gcf": np.array([1.0])}, "both")


def test_ranks_best_first_ties_by_id() -> None:
    ids = ["g0001-02", "g0001-00", "g0001-01", "g0001-03"]
    assert list(ranks([0.5, 0.9, 0.5, 0.1], ids)) == [3, 1, 2, 4]


# --- colourfulness, fractal dimension, horizon ----------------------------------------

def _flat_rgb(colour: tuple[int, int, int], shape: tuple[int, int] = (12, 16)) -> np.ndarray:
    pixels = np.empty((*shape, 3), dtype=np.uint8)
    pixels[...] = colour
    return pixels


def test_colourfulness_reference_values() -> None:
    assert colourfulness(_flat_rgb((128, 128, 128))) == 0.0  # any grey
    # one colour: no spread, 0.3 of the mean's length: sqrt(255² + 127.5²) x 0.3
    assert colourfulness(_flat_rgb((255, 0, 0))) == pytest.approx(0.3 * np.hypot(255, 127.5))
    half = _flat_rgb((255, 0, 0))
    half[6:] = (0, 255, 0)  # rg = ±255 (σ 255, mean 0), yb = 127.5 everywhere
    assert colourfulness(half) == pytest.approx(255 + 0.3 * 127.5)


def test_colourfulness_grows_with_saturation() -> None:
    rng = np.random.default_rng(3)
    vivid = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    grey = grey8(vivid)
    dull = ((vivid.astype(np.int32) + grey[:, :, None]) // 2).astype(np.uint8)  # halfway to grey
    assert 0 < colourfulness(dull) < colourfulness(vivid)


def test_colourfulness_of_a_grey_image_through_the_registry_is_zero() -> None:
    assert MEASURES["colourfulness"](np.full((8, 8), 200, dtype=np.uint8)) == 0.0


def test_box_counting_dimension_of_a_line_a_plane_and_nothing() -> None:
    line = np.zeros((256, 256), dtype=bool)
    line[100, :] = True
    assert box_counting_dimension(line) == pytest.approx(1.0)
    assert box_counting_dimension(np.ones((256, 256), dtype=bool)) == pytest.approx(2.0)
    assert box_counting_dimension(np.zeros((64, 64), dtype=bool)) == 0.0
    diagonal = np.eye(256, dtype=bool)
    assert box_counting_dimension(diagonal) == pytest.approx(1.0)


def test_box_counting_dimension_of_a_sierpinski_carpet() -> None:
    carpet = np.ones((1, 1), dtype=bool)
    for _ in range(5):  # 243 x 243
        hole = np.zeros_like(carpet)
        carpet = np.block([[carpet, carpet, carpet], [carpet, hole, carpet], [carpet, carpet, carpet]])
    # log 8 / log 3 = 1.893; boxes of powers of two sit across the carpet's thirds, so roughly
    assert box_counting_dimension(carpet) == pytest.approx(np.log(8) / np.log(3), abs=0.06)


def test_fractal_prefers_a_rough_skyline_to_a_straight_one() -> None:
    rng = np.random.default_rng(5)
    height, width = 240, 320
    straight = np.zeros((height, width), dtype=np.uint8)
    straight[120:] = 200
    # a random-walk skyline (a Brownian profile, D = 1.5) over the same land
    walk = 120 + np.cumsum(rng.choice([-2, -1, 0, 1, 2], width))
    rough = np.zeros((height, width), dtype=np.uint8)
    for column, top in enumerate(np.clip(walk, 10, 230)):
        rough[top:, column] = 200
    assert fractal(straight) == pytest.approx(1 - 0.4, abs=0.02)
    assert fractal(rough) > fractal(straight)
    assert fractal(np.zeros((50, 50), dtype=np.uint8)) == 0.0  # no edges


@pytest.mark.parametrize(("row", "expected"), [(80, 1.0), (160, 1.0), (120, 0.5), (2, 0.0)])
def test_horizon_scores_the_rule_of_thirds(row: int, expected: float) -> None:
    grey = np.full((240, 320), 40, dtype=np.uint8)
    grey[:row] = 220  # bright sky above the horizon
    assert horizon_row(grey) == pytest.approx(row / 240, abs=2 / 240)
    assert horizon(grey) == pytest.approx(expected, abs=0.03)


def test_new_measures_are_registered_with_versions() -> None:
    for name in ("colourfulness", "fractal", "horizon"):
        assert MEASURES[name].version and MEASURES[name].source == "terravolve"
    assert MEASURES["colourfulness"].colour and not MEASURES["fractal"].colour


# --- weighted combinations and plugins ----------------------------------------------

def test_a_weighted_combination_weighs_normalised_measures() -> None:
    raw = {"gcf": [1.0, 2.0, 3.0], "colourfulness": [30.0, 20.0, 10.0]}
    assert components("gcf+0.5*colourfulness") == ("gcf", "colourfulness")
    total = combine(raw, "gcf + 0.5*colourfulness")
    # (1·[0, .5, 1] + 0.5·[1, .5, 0]) / 1.5
    assert total == pytest.approx([1 / 3, 0.5, 2 / 3])
    assert canonical_measure("gcf + 0.5*colourfulness") == "gcf+0.5*colourfulness"
    assert weighted_terms("gcf") is None


@pytest.mark.parametrize("bad", ["gcf+lava", "gcf+gcf", "0*gcf+horizon", "gcf+-1*horizon", "gcf+both", "gcf+"])
def test_a_bad_weighted_combination_is_refused(bad: str) -> None:
    with pytest.raises(KeyError):
        components(bad)


def _install_plugin(folder: Path, entries: str) -> None:
    """A distribution on sys.path that registers measures through the entry-point group."""
    (folder / "my_measures.py").write_text(
        "import numpy as np\n"
        "def brightness(grey):\n    '''Mean grey value.'''\n    return float(np.mean(grey))\n"
        "brightness.version = '7'\n"
        "def redness(rgb):\n    '''Mean red.'''\n    return float(np.mean(rgb[:, :, 0]))\n"
        "redness.colour = True\n", encoding="utf-8")
    info = folder / "my_measures-1.2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-measures\nVersion: 1.2\n", encoding="utf-8")
    (info / "entry_points.txt").write_text(f"[terravolve.measures]\n{entries}", encoding="utf-8")


def test_plugins_register_through_entry_points(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _install_plugin(tmp_path, "brightness = my_measures:brightness\nredness = my_measures:redness\n"
                              "gcf = my_measures:brightness\nmissing = my_measures:no_such_function\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = dict(MEASURES)
    with pytest.warns(UserWarning) as caught:
        load_plugins(registry)
    assert registry["gcf"] is MEASURES["gcf"]  # a taken name is left out
    messages = " ".join(str(w.message) for w in caught)
    assert "'gcf'" in messages and "'missing'" in messages
    bright, red = registry["brightness"], registry["redness"]
    assert (bright.source, bright.version, bright.description) == ("my-measures", "my-measures-7", "Mean grey value.")
    assert red.colour and red.version == "my-measures-1.2"
    picture = np.zeros((4, 4, 3), dtype=np.uint8)
    picture[..., 0] = 200
    assert red.of(grey8(picture), picture) == 200.0
    assert bright(grey8(picture)) == pytest.approx(60.0)  # round(0.299 x 200)
