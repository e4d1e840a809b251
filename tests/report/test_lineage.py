"""The lineage tree: a bred genome's ancestry names both parents and the cut; descendants; the SVG
parses and has one node per genome of the family; the command's text, JSON and errors."""

from __future__ import annotations

import json
from pathlib import Path

import defusedxml.ElementTree as SafeET
import numpy as np
import pytest

from terravolve.core.errors import GenomeError, LayoutError
from terravolve.core.paths import Layout
from terravolve.ga.diversity import guard_diversity
from terravolve.model.genome import Genome, Operation, Origin
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.rank.ranking import effective_ranking
from terravolve.report.lineage import ANCESTRY, ancestry, descendants, describe, format_tree, lineage_svg
from terravolve.run.breeding import breed, resolve_breed_settings
from tests.helpers.cli import invoke
from tests.helpers.runs import make_run, place_pictures

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def bred_run(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """A run of 6 genomes bred for three generations (elite 1), real 48x36 pictures in each."""
    layout = make_run(tmp_path_factory.mktemp("lineage") / "run", population=6, seed=21)
    for number in range(3):
        breed(layout, number, effective_ranking(layout, number), resolve_breed_settings(layout, number, elite=1))
    for number in range(4):
        place_pictures(layout, number, grey_step=30)
    return layout


def _bred_child(layout: Layout, generation: int) -> Genome:
    return next(g for g in (read_genome(p) for p in layout.genome_files(generation)) if g.origin.kind == "bred")


def test_the_ancestry_of_a_bred_genome_names_both_parents_and_the_cut(bred_run: Layout) -> None:
    child = _bred_child(bred_run, 3)
    family = ancestry(bred_run, child.id)
    step = family.steps[child.id]
    assert step.parents == child.origin.parents and len(step.parents) == 2
    assert {(child.id, p) for p in child.origin.parents} <= set(family.edges)
    cuts = dict(next(op for op in child.origin.operations if op.name == "crossover").params)["cuts"]
    assert step.crossover == f"per-gene cuts {cuts}"
    flipped = next(op for op in child.origin.operations if op.name == "mutation").param("bits") or ""
    assert set(step.mutated) == {item.split(":")[0] for item in flipped.split(",") if item}
    # back to generation 0, every genome reached through its parents' own records
    assert min(s.generation for s in family.steps.values()) == 0
    for gid, parent in family.edges:
        assert parent in read_genome(bred_run.genome_file(gid)).origin.parents
    text = format_tree(family)
    assert text.splitlines()[0].startswith(f"{child.id}  bred; of {' x '.join(child.origin.parents)}")
    assert f"A: {child.origin.parents[0]}" in text and f"B: {child.origin.parents[1]}" in text


def test_descendants_are_every_later_genome_bred_from_it(bred_run: Layout) -> None:
    family = descendants(bred_run, "g0000-00")
    later = [read_genome(p) for n in (1, 2, 3) for p in bred_run.genome_files(n)]
    expected = {"g0000-00"}
    for genome in later:  # in generation order
        if set(genome.origin.parents) & expected:
            expected.add(genome.id)
    assert set(family.steps) == expected and len(expected) > 1
    assert all(child in expected and parent in expected for child, parent in family.edges)


def test_the_svg_parses_and_has_one_node_per_genome_of_the_family(bred_run: Layout) -> None:
    child = _bred_child(bred_run, 3)
    family = ancestry(bred_run, child.id)
    svg = lineage_svg(family, link=lambda g: f"/genome/{g}", image=lambda g: f"/thumbnail/{g}")
    root = SafeET.fromstring(svg)
    nodes = root.findall(f".//{SVG}g[@class='node']")
    assert sorted(n.get("data-id") for n in nodes) == sorted(family.steps)
    for node in nodes:
        gid = node.get("data-id")
        link = node.find(f"{SVG}a")
        assert link is not None and link.get("href") == f"/genome/{gid}"
        image = link.find(f"{SVG}image")
        assert image is not None and image.get("href") == f"/thumbnail/{gid}"
    lines = root.findall(f".//{SVG}line")
    assert sorted((ln.get("data-child"), ln.get("data-parent")) for ln in lines) == sorted(family.edges)


def test_an_svg_node_names_are_escaped(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=2, seed=3)
    genome = read_genome(layout.genome_file("g0000-01"))
    odd = genome.derive(genome.id, genome.codes, Origin("random", 1, (), (Operation("x<y", (("a", '"&'),)),)))
    write_genome(odd, layout.generation_dir(0))
    svg = lineage_svg(ancestry(layout, "g0000-01"), link=lambda g: g, image=lambda g: None)
    assert SafeET.fromstring(svg) is not None and "x&lt;y" in svg


def test_origins_of_other_kinds_read_generally(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=2, seed=3)
    genome = read_genome(layout.genome_file("g0000-00"))
    lever = genome.derive("g0001-00", genome.codes, Origin(
        "bred", 5, ("g0000-00",), (Operation("sweep", (("gene", "water_level"), ("step", "3"))),)))
    layout.generation_dir(1).mkdir()
    write_genome(lever, layout.generation_dir(1))
    step = describe(read_genome(layout.genome_file("g0001-00")))
    assert step.parents == ("g0000-00",) and step.others == ("sweep gene=water_level step=3",)
    assert set(ancestry(layout, "g0001-00").steps) == {"g0001-00", "g0000-00"}


def test_an_immigrant_shows_what_it_replaced(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=3)
    genomes = [read_genome(p) for p in layout.genome_files(0)]
    copies = [genomes[0].derive(g.id, genomes[0].codes, g.origin) for g in genomes]
    guarded = guard_diversity(copies, np.random.default_rng(1), 1)
    immigrant = next(g for g in guarded.genomes if g.id in guarded.replaced)
    assert "immigrant (replaced a near-copy of" in describe(immigrant).summary


def test_unknown_ids_are_refused(bred_run: Layout) -> None:
    with pytest.raises(LayoutError, match="no genome g0009-00"):
        ancestry(bred_run, "g0009-00")
    with pytest.raises(GenomeError, match="not a genome id"):
        descendants(bred_run, "../x")


def test_the_command_prints_the_tree_json_and_an_svg(bred_run: Layout, tmp_path: Path) -> None:
    child = _bred_child(bred_run, 3)
    svg = tmp_path / "tree.svg"
    result = invoke("lineage", child.id, "--root", bred_run.root, "--svg", svg)
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[0].startswith(child.id)
    root = SafeET.fromstring(svg.read_text(encoding="utf-8"))
    images = root.findall(f".//{SVG}image")
    assert images and all((svg.parent / str(i.get("href"))).resolve().is_file() for i in images)
    as_json = json.loads(invoke("lineage", child.id, "--root", bred_run.root, "--json").output)
    assert as_json["direction"] == ANCESTRY and as_json["root"] == child.id
    assert {g["id"] for g in as_json["genomes"]} == set(ancestry(bred_run, child.id).steps)
    down = invoke("lineage", "g0000-00", "--descendants", "--root", bred_run.root)
    assert down.exit_code == 0 and "g0001-" in down.output


def test_the_command_refuses_an_id_of_no_genome(bred_run: Layout) -> None:
    result = invoke("lineage", "g0042-00", "--root", bred_run.root)
    assert result.exit_code == 1 and "no genome g0042-00" in result.output
    bad = invoke("lineage", "nonsense", "--root", bred_run.root)
    assert bad.exit_code == 3 and "not a genome id" in bad.output


def test_the_levers_origins_read_in_the_tree(tmp_path: Path) -> None:
    from terravolve.ga.steering import children_of, cross_pair, sweep

    layout = make_run(tmp_path / "run", population=2, seed=3)
    a, b = (read_genome(p) for p in layout.genome_files(0))
    rng = np.random.default_rng(4)
    made = [*children_of(a, 1, 1, rng), *cross_pair(a, b, 1, 1, rng, first_index=1),
            *sweep(a, "water_level", 1, 3, first_index=2)]
    layout.generation_dir(1).mkdir()
    for genome in made:
        write_genome(genome, layout.generation_dir(1))
    child, crossed, swept = (describe(read_genome(layout.genome_file(g.id))) for g in made[:3])
    assert child.parents == (a.id,) and child.others[0].startswith("more like this (strength 0.1")
    assert crossed.parents == (a.id, b.id) and crossed.crossover == "mix 0.5 from B"
    assert swept.mutated in ((), ("water_level",)) and swept.others == ("sweep of water_level (code 0)",)
    family = descendants(layout, a.id)
    assert set(family.steps) == {a.id, *(g.id for g in made)}
