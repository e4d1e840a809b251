"""Tests of the one id parser, the one id-list reader (terravolve.core.paths) and the one
extended-attribute reader (terravolve.core.atomic.user_attribute)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from terravolve.core import atomic
from terravolve.core.errors import GenomeError
from terravolve.core.paths import (
    EXPORT_PICTURE,
    ID_PATTERN,
    ID_TEXT,
    format_id_lines,
    genome_id_of,
    id_lines,
    parse_genome_id,
)


@pytest.mark.parametrize("argument", ["g0003-07", "g0003-07.png", "1-g0003-07.png", "1-g0003-07",
                                      "renders/gen-0003/2_g0003-07.png"])
def test_an_argument_names_an_id_plain_or_as_a_picture_name(argument: str) -> None:
    assert genome_id_of(argument) == "g0003-07"


@pytest.mark.parametrize("argument", ["", "g3-7", "gen-0003", "1-holiday.png", "g0003-07.xml"])
def test_an_argument_that_names_no_id_is_the_same_error_as_a_bad_id(argument: str) -> None:
    with pytest.raises(GenomeError) as caught:
        genome_id_of(argument)
    with pytest.raises(GenomeError) as parsed:
        parse_genome_id(argument)
    assert str(caught.value) == str(parsed.value) == f"{argument!r} is not a genome id (like g0003-07)"
    assert caught.value.exit_code == 3


def test_the_patterns_that_find_an_id_are_built_from_the_one_pattern() -> None:
    assert ID_PATTERN.pattern == ID_TEXT
    match = EXPORT_PICTURE.fullmatch("g0003-107-1920x1080-final.png")
    assert match is not None and match["id"] == "g0003-107" and match["quality"] == "final"


def test_id_lines_skip_comments_and_blanks_and_set_apart_what_is_no_id() -> None:
    text = "# kept\n\ng0000-01  # the lake\n  g0000-03\nholiday\ng0000-01\n#g0000-09\n"
    ids, bad = id_lines(text)
    assert ids == [(3, "g0000-01"), (4, "g0000-03"), (6, "g0000-01")]
    assert bad == [(5, "holiday")]
    assert id_lines("") == ([], [])


def test_format_id_lines_then_read_gives_the_ids_back() -> None:
    text = format_id_lines("# header\n", ["g0000-02", "g0000-00"])
    assert text == "# header\ng0000-02\ng0000-00\n"
    assert id_lines(text) == ([(2, "g0000-02"), (3, "g0000-00")], [])


def test_user_attribute_reads_the_file_itself_never_through_a_link(tmp_path: Path) -> None:
    picture = tmp_path / "g0000-00.png"
    picture.write_bytes(b"png")
    try:
        os.setxattr(picture, "user.xdg.tags", b"rank1")
    except OSError:
        pytest.skip("no extended attributes on this filesystem")
    link = tmp_path / "1-g0000-00.png"
    link.symlink_to(picture)
    assert atomic.user_attribute(picture, "user.xdg.tags") == b"rank1"
    assert atomic.user_attribute(link, "user.xdg.tags") is None
    assert atomic.user_attribute(picture, "user.baloo.rating") is None
    assert atomic.user_attribute(tmp_path / "missing.png", "user.xdg.tags") is None
    assert atomic.user_attributes(picture) == {"user.xdg.tags": b"rank1"}
    assert atomic.user_attributes(link) == {}
