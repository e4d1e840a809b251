"""Share codes: a genome as a short text, read back exactly; a character typed wrong is refused."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.core.errors import GenomeError
from terravolve.model.genome import random_genomes
from terravolve.model.profile import load_profile
from terravolve.model.sharecode import (
    ALPHABET,
    PROFILE_NUMBERS,
    encode_share_code,
    genome_from_share_code,
    read_share_code,
    share_code,
)

SIZES = {name: len(load_profile(name, Path(".")).specs) for name in PROFILE_NUMBERS}


@st.composite
def shared(draw: st.DrawFn) -> tuple[str, tuple[int, ...]]:
    profile = draw(st.sampled_from(sorted(PROFILE_NUMBERS)))
    codes = draw(st.lists(st.integers(0, 255), min_size=SIZES[profile], max_size=SIZES[profile]))
    return profile, tuple(codes)


@given(shared())
def test_round_trip(item: tuple[str, tuple[int, ...]]) -> None:
    profile, codes = item
    text = encode_share_code(profile, codes)
    read = read_share_code(text)
    assert (read.profile, read.codes) == (profile, codes)
    assert read_share_code(text.lower().replace("-", " ")).codes == codes  # case and separators do not matter
    assert len(text.replace("-", "")) <= 2 + 48


@settings(max_examples=300)
@given(shared(), st.data())
def test_any_single_character_wrong_is_refused(item: tuple[str, tuple[int, ...]], data: st.DataObject) -> None:
    text = encode_share_code(*item)
    position = data.draw(st.sampled_from([i for i, c in enumerate(text) if c != "-"]))
    wrong = data.draw(st.sampled_from(sorted((ALPHABET | set("0189o")) - {text[position].upper(), text[position].lower()})))
    mistyped = text[:position] + wrong + text[position + 1:]
    with pytest.raises(GenomeError):
        read_share_code(mistyped)


def test_a_genome_opens_with_its_genes() -> None:
    genome = random_genomes(load_profile("explorer", Path(".")), 0, 1, seed=5)[0]
    text = share_code(genome)
    opened = genome_from_share_code(text, "g0000-03")
    assert opened.codes == genome.codes and opened.profile == "explorer" and opened.id == "g0000-03"
    assert opened.origin.operations[0].param("code") == text


def test_messages_say_what_is_wrong() -> None:
    text = share_code(random_genomes(load_profile("landscape", Path(".")), 0, 1, seed=1)[0])
    with pytest.raises(GenomeError, match="mistyped"):
        read_share_code(text[:-1] + ("A" if text[-1] != "A" else "Q"))
    with pytest.raises(GenomeError, match="not a genome code"):
        read_share_code("hello")
    with pytest.raises(GenomeError, match="missing"):
        read_share_code(text[:-1])
