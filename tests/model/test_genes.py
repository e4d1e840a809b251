"""The 8-bit encoding of paper eq. 7-9."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from terravolve.model.genes import (
    GENE_NAMES,
    GeneSpec,
    decode_gene,
    encode_gene,
    format_value,
    step_value,
    values_agree,
)


def test_twenty_genes() -> None:
    assert len(GENE_NAMES) == 20 and len(set(GENE_NAMES)) == 20


def test_ends_of_the_range() -> None:
    spec = GeneSpec("water_level", -800, 500)
    assert decode_gene(0, spec) == -800
    assert decode_gene(255, spec) == 500
    assert encode_gene(-800, spec) == 0 and encode_gene(500, spec) == 255


def test_encode_clamps_outside_values() -> None:
    spec = GeneSpec("sun_elevation", 0, 90)
    assert encode_gene(-10, spec) == 0 and encode_gene(1000, spec) == 255


bounds = st.tuples(st.floats(-1e5, 1e5), st.floats(1e-3, 1e5)).map(lambda t: (t[0], t[0] + t[1]))


@given(bounds, st.floats(0, 1))
def test_decode_encode_within_half_a_step(b: tuple[float, float], fraction: float) -> None:
    spec = GeneSpec("terrain_height", *b)
    value = spec.minimum + fraction * (spec.maximum - spec.minimum)
    assert abs(decode_gene(encode_gene(value, spec), spec) - value) <= spec.step / 2 + 1e-9 * abs(value)


@given(bounds, st.integers(0, 255))
def test_written_value_agrees_with_its_code(b: tuple[float, float], code: int) -> None:
    spec = GeneSpec("cloud_density", *b)
    assert values_agree(float(format_value(decode_gene(code, spec))), code, spec)
    if code < 255:
        assert not values_agree(decode_gene(code + 1, spec), code, spec)


def test_static_gene_decodes_to_its_value() -> None:
    spec = GeneSpec("sand_r", 194, 194, static=True)
    assert decode_gene(0, spec) == 194 and encode_gene(7, spec) == 0


def test_a_value_is_shown_to_its_gene_s_step() -> None:
    assert step_value(21.176470588235297, GeneSpec("sun_elevation", 0.0, 90.0)) == "21.2"  # a step of 0.35
    assert step_value(128 / 255, GeneSpec("terrain_spikes", 0.0, 1.0)) == "0.502"  # 1/255
    assert step_value(5234.7, GeneSpec("terrain_height", 0.0, 10000.0)) == "5235"  # 39
    assert step_value(-0.01, GeneSpec("water_level", -1.0, 1.0)) == "-0.010"  # 2/255
    assert step_value(0.0001, GeneSpec("water_level", -1.0, 1.0)) == "0.000"  # no "-0.000"
    assert step_value(-0.0001, GeneSpec("water_level", -1.0, 1.0)) == "0.000"
    assert step_value(7.0, GeneSpec("water_level", 7.0, 7.0, static=True)) == "7"
    for spec in (GeneSpec("sun_elevation", 4.0, 32.0), GeneSpec("cloud_density", 0.0, 0.05)):
        for code in (0, 1, 77, 255):  # each code's value is told apart from its neighbours', within half a step
            value = decode_gene(code, spec)
            shown = float(step_value(value, spec))
            assert abs(shown - value) <= spec.step / 2
            neighbour = code + 1 if code < 255 else code - 1
            assert step_value(value, spec) != step_value(decode_gene(neighbour, spec), spec)
