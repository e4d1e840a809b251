"""Genome files: canonical writing, round trips, and every refused input."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.core.errors import GenomeError
from terravolve.model.genome import Genome, Operation, Origin
from terravolve.model.genome_xml import genome_to_xml, parse_genome, read_genome
from terravolve.model.profile import load_profile

PROFILES = {name: load_profile(name) for name in ("experiment1", "experiment2", "explorer", "landscape")}


@st.composite
def genomes(draw: st.DrawFn) -> Genome:
    profile = PROFILES[draw(st.sampled_from(sorted(PROFILES)))]
    generation = draw(st.integers(0, 9999))
    index = draw(st.integers(0, 999))
    codes = tuple(0 if s.static else draw(st.integers(0, 255)) for s in profile.specs)
    kind = draw(st.sampled_from(["random", "bred", "elite", "branch"]))
    parents = tuple(f"g{max(generation - 1, 0):04d}-{draw(st.integers(0, 99)):02d}"
                    for _ in range({"bred": 2, "branch": 1}.get(kind, 0)))
    ops = (Operation("crossover", (("kind", "per-gene"), ("cuts", "1,2,3"))),) if kind == "bred" else ()
    source = "/" + draw(st.text(st.characters(min_codepoint=32, max_codepoint=0xD7FF, exclude_characters="\x7f"), max_size=30))
    run, file = (source, None) if draw(st.booleans()) else (None, source)
    origin = Origin(kind, draw(st.none() | st.integers(0, 2**32)), parents, ops,
                    *((run, file) if kind == "branch" else (None, None)))
    return Genome(f"g{generation:04d}-{index:02d}", generation, profile.name, profile.specs, codes, origin)


@settings(max_examples=150)
@given(genomes())
def test_write_read_write_is_byte_identical(genome: Genome) -> None:
    data = genome_to_xml(genome)
    again = parse_genome(data, Path(f"{genome.id}.xml"))
    assert again == genome
    assert genome_to_xml(again) == data


def good_file(run_root: Path) -> Path:
    return run_root / "genomes" / "gen-0000" / "g0000-03.xml"


def test_reads_what_init_wrote(run_root: Path) -> None:
    genome = read_genome(good_file(run_root))
    assert genome.id == "g0000-03" and genome.profile == "experiment1"
    assert genome.origin == Origin("random", seed=7)


def test_hand_edited_genome_whose_code_and_value_agree(run_root: Path, tmp_path: Path) -> None:
    text = good_file(run_root).read_text()
    edited = text.replace('name="sun_elevation" code="68" value="24"', 'name="sun_elevation" code="85" value="30"')
    assert edited != text
    path = tmp_path / "g0000-03.xml"
    path.write_text(edited)
    assert read_genome(path).code("sun_elevation") == 85


GENE = 'name="sun_elevation" code="68" value="24" min="0" max="90"'


def assert_refused_edit(text: str, edit: Callable[[str], str], path: Path, message: str) -> None:
    """``edit(text)`` written to ``path`` is refused on one line that names the file and ``message``."""
    bad = edit(text)
    assert bad != text
    path.write_text(bad)
    with pytest.raises(GenomeError) as info:
        read_genome(path)
    assert message in str(info.value)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("</genome>", ""), "malformed XML"),
    (lambda t: t.replace("<genome ", '<!DOCTYPE genome [<!ENTITY x "y">]>\n<genome '), "refused"),
    (lambda t: t.replace("<genome ", '<!DOCTYPE genome SYSTEM "file:///etc/passwd">\n<genome '), "refused"),
    (lambda t: t.replace('version="1"', 'version="4"'), "version 4 is newer"),
    (lambda t: t.replace('version="1"', 'version="0"'), "version 0 is unknown"),
    (lambda t: t.replace('version="1"', 'version="one"'), "version must be an integer"),
    (lambda t: t.replace(f"<gene {GENE} />", ""), "missing gene(s): sun_elevation"),
    (lambda t: t.replace(f"<gene {GENE} />", f"<gene {GENE} /><gene {GENE} />"), "appears twice"),
    (lambda t: t.replace('name="sun_elevation"', 'name="moon_phase"'), "unknown gene 'moon_phase'"),
    (lambda t: t.replace('code="68" value="24"', 'code="256" value="24"'), "outside 0..255"),
    (lambda t: t.replace('code="68" value="24"', 'code="-1" value="24"'), "outside 0..255"),
    (lambda t: t.replace('code="68" value="24"', 'code="6.5" value="24"'), "must be an integer"),
    (lambda t: t.replace('code="68" value="24"', 'code="68" value="25"'), "disagrees with code 68"),
    (lambda t: t.replace('id="g0000-03"', 'id="g0000-04"'), "does not match the file name"),
    (lambda t: t.replace('id="g0000-03"', 'id="../etc"'), "does not match g<4 digits>"),
    (lambda t: t.replace('generation="0"', 'generation="5"'), "disagrees with id"),
])
def test_bad_genome_is_refused(run_root: Path, tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    assert_refused_edit(good_file(run_root).read_text(), edit, tmp_path / "g0000-03.xml", message)


def test_billion_laughs_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "g0000-00.xml"
    path.write_text('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
                    '<!ENTITY lol2 "&lol;&lol;&lol;">]><genome>&lol2;</genome>')
    with pytest.raises(GenomeError, match="refused"):
        read_genome(path)


BRANCH = '<origin kind="branch" run="/runs/first">\n    <parent id="g0003-07" />\n  </origin>'


def test_a_branch_origin_names_its_parent_and_the_run_or_file_it_is_in(run_root: Path, tmp_path: Path) -> None:
    text = good_file(run_root).read_text()
    path = tmp_path / "g0000-03.xml"
    path.write_text(text.replace('<origin kind="random" seed="7" />', BRANCH))
    origin = read_genome(path).origin
    assert (origin.kind, origin.parents, origin.source_run, origin.source_file) == (
        "branch", ("g0003-07",), "/runs/first", None)
    assert origin.branched_from() == "g0003-07 of run /runs/first"
    path.write_text(text.replace('<origin kind="random" seed="7" />', BRANCH.replace("run=", "file=")))
    assert read_genome(path).origin.branched_from() == "g0003-07 of file /runs/first"


@pytest.mark.parametrize("origin, message", [
    ('<origin kind="random" seed="7" run="/runs/first" />', "origin kind 'random' takes no 'run'"),
    ('<origin kind="bred" file="/x.xml"><parent id="g0000-01" /></origin>', "takes no 'file'"),
    ('<origin kind="branch"><parent id="g0003-07" /></origin>', "names one parent and either its run or its file"),
    ('<origin kind="branch" run="/a" file="/b"><parent id="g0003-07" /></origin>', "either its run or its file"),
    ('<origin kind="branch" run="/a"><parent id="g0003-07" /><parent id="g0003-08" /></origin>', "one parent"),
    ('<origin kind="branch" run="runs/first"><parent id="g0003-07" /></origin>', "is not an absolute path"),
    ('<origin kind="branch" run="/a&#10;b"><parent id="g0003-07" /></origin>', "is not an absolute path"),
    ('<origin kind="branch" run="/a" place="/b"><parent id="g0003-07" /></origin>', "unknown attribute 'place'"),
])
def test_a_bad_branch_origin_is_refused(run_root: Path, tmp_path: Path, origin: str, message: str) -> None:
    path = tmp_path / "g0000-03.xml"
    path.write_text(good_file(run_root).read_text().replace('<origin kind="random" seed="7" />', origin))
    with pytest.raises(GenomeError) as info:
        read_genome(path)
    assert message in str(info.value) and "\n" not in str(info.value)


# -- version 2: a profile's extra genes ---------------------------------------------------------

def explorer_file(tmp_path: Path) -> Path:
    from terravolve.model.genome import random_genomes
    from terravolve.model.genome_xml import write_genome

    return write_genome(random_genomes(PROFILES["explorer"], 0, 1, seed=5)[0], tmp_path)


def test_a_genome_with_extra_genes_is_version_2_and_reads_back(tmp_path: Path) -> None:
    path = explorer_file(tmp_path)
    text = path.read_text()
    assert '<genome version="2"' in text
    genome = read_genome(path)
    assert genome.extra_genes == ("terrain_seed", "terrain_octaves", "terrain_roughness", "ridge_sharpness",
                                  "camera_heading", "camera_height")
    assert genome.gene_names == PROFILES["explorer"].gene_names and len(genome.codes) == 26
    assert genome_to_xml(genome) == path.read_bytes()


def test_a_genome_of_the_paper_s_genes_is_still_version_1(run_root: Path) -> None:
    genome = read_genome(good_file(run_root))
    assert genome.extra_genes == ()
    assert genome_to_xml(genome).startswith(b"<?xml version='1.0' encoding='utf-8'?>\n<genome version=\"1\"")


def test_a_version_2_file_may_hold_only_the_paper_s_genes(run_root: Path, tmp_path: Path) -> None:
    path = tmp_path / "g0000-03.xml"
    path.write_text(good_file(run_root).read_text().replace('version="1"', 'version="2"'))
    assert read_genome(path) == read_genome(good_file(run_root))


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('version="2"', 'version="1"'), "gene terrain_seed is an extra gene: it needs genome "
                                                          "format version 2, and this file is version 1"),
    (lambda t: t.replace('version="2"', 'version="4"'), "version 4 is newer than this terravolve reads"),
    (lambda t: t.replace('name="terrain_seed"', 'name="terrain_colour"'), "unknown gene 'terrain_colour'"),
    (lambda t: t.replace('name="camera_height"', 'name="terrain_seed"'), "'terrain_seed' appears twice"),
])
def test_bad_version_2_genome_is_refused(tmp_path: Path, edit: Callable[[str], str], message: str) -> None:
    path = explorer_file(tmp_path)
    assert_refused_edit(path.read_text(), edit, path, message)


def test_validate_refuses_an_unknown_gene_with_exit_3(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from terravolve.cli import cli

    path = explorer_file(tmp_path)
    path.write_text(path.read_text().replace('name="ridge_sharpness"', 'name="ridge_colour"'))
    result = CliRunner().invoke(cli, ["validate", str(path)])
    assert result.exit_code == 3
    [line] = result.output.strip().splitlines()
    assert str(path) in line and "unknown gene 'ridge_colour'" in line
