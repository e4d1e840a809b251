"""The 8-bit encoding of paper eq. 7-9."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from terravolve.model.genes import GENE_NAMES, GeneSpec, decode_gene, encode_gene, format_value, values_agree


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
