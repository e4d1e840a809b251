"""Branching: ``terravolve branch ID… --to NEW_RUN`` and ``init --from GENOME.xml…``."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.ga.breed import derive_seed, replay_origin
from terravolve.model.genome_xml import read_genome
from terravolve.run.branch import BRANCH_STREAM, branch_run, init_from
from terravolve.run.breeding import read_generation
from terravolve.run.settings import init_run, read_settings
from tests.helpers.cli import invoke, invoke_process
from tests.helpers.runs import BRANCH_POPULATION, snapshot


def test_branch_copies_the_chosen_and_breeds_the_rest_from_them(source: Layout, tmp_path: Path) -> None:
    target = tmp_path / "second"
    result = invoke("branch", "g0001-03", "g0000-05", "--to", str(target), "--seed", "4",
                    "--root", str(source.root))
    assert result.exit_code == 0, result.output
    assert "2 chosen, 4 bred from them (seed 4)" in result.output
    new = Layout(target)
    genomes = read_generation(new, 0)
    assert [g.id for g in genomes] == [f"g0000-{i:02d}" for i in range(BRANCH_POPULATION)]
    run = str(source.root.resolve())
    for copy, gid in zip(genomes[:2], ("g0001-03", "g0000-05"), strict=True):
        original = read_genome(source.genome_file(gid))
        assert copy.origin.kind == "branch" and copy.origin.parents == (gid,)
        assert copy.origin.source_run == run and copy.origin.source_file is None
        assert copy.codes == original.codes and copy.specs == original.specs
        assert copy.origin.branched_from() == f"{gid} of run {run}"
    copies = {g.id: g for g in genomes[:2]}
    for child in genomes[2:]:
        assert child.origin.kind == "bred" and set(child.origin.parents) <= set(copies)
        assert child.origin.seed == derive_seed(4, 0, BRANCH_STREAM)
        assert tuple(replay_origin(child, copies).tolist()) == child.codes
    settings = read_settings(new)
    assert (settings.seed, settings.population, settings.profile) == (4, BRANCH_POPULATION, "experiment1")
    assert settings.branched_from == (str(source.genome_file("g0001-03").resolve()),
                                      str(source.genome_file("g0000-05").resolve()))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder left

    again = tmp_path / "third"
    assert invoke("branch", "g0001-03", "g0000-05", "--to", str(again), "--seed", "4", "-q",
                  "--root", str(source.root)).exit_code == 0
    assert snapshot(again) == snapshot(target)  # the same seed, the same run


def test_branch_takes_picture_names_the_run_population_and_its_render_settings(source: Layout, tmp_path: Path) -> None:
    settings = source.settings_file
    settings.write_text(settings.read_text() + 'size = "48x36"\nquality = "draft"\n')
    made = branch_run(source, ["1-g0001-02.png", "g0001-02"], tmp_path / "new")
    assert made.chosen == 1 and len(made.genomes) == BRANCH_POPULATION
    new = read_settings(made.layout)
    assert (new.size, new.quality) == ((48, 36), "draft")
    assert made.genomes[0].origin.parents == ("g0001-02",)


@pytest.mark.povray
def test_a_branch_evolves_with_next_and_shows_where_it_came_from(source: Layout, tmp_path: Path) -> None:
    from terravolve.report.gallery import render_gallery
    from terravolve.report.gather import gather_generation
    from terravolve.studio.views import genome_page

    target = tmp_path / "branch"
    assert invoke("branch", "g0001-04", "g0000-00", "--to", str(target), "--population", "3",
                  "--seed", "2", "-q", "--root", str(source.root)).exit_code == 0
    result = invoke("next", "--measure", "gcf", "--size", "48x36", "-q", "--root", str(target))
    assert result.exit_code == 0, result.output
    new = Layout(target)
    assert new.generations() == [0, 1] and len(new.pictures_by_id(1)) == 3
    assert all(set(g.origin.parents) <= set(new.genome_ids(0)) for g in read_generation(new, 1))

    page = render_gallery(new, [gather_generation(new, n) for n in new.generations()])
    link = "../../../first%20run/renders/report/index.html#g0001-04"
    assert f'branched from <a href="{link}">g0001-04</a>' in page
    assert "<code title=\"" + str(source.root.resolve()) + "\">first run</code>" in page

    view = genome_page(new, "g0000-00")
    assert view.branched == f"g0001-04 of run {source.root.resolve()}"
    assert view.parents == []  # its parent is in the other run, never looked up in this one
    bred = [g.id for n in (0, 1) for g in read_generation(new, n)
            if g.origin.kind != "branch" and "g0000-00" in g.origin.parents]
    assert view.children == sorted(bred) and bred
    # g0000-01 copies the other run's g0000-00: it is no child of this run's g0000-00
    assert "g0000-01" not in view.children


def test_branch_refuses_bad_input_and_writes_nothing(source: Layout, tmp_path: Path) -> None:
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine\n")
    (tmp_path / "link").symlink_to(tmp_path / "elsewhere")
    (tmp_path / "a file").write_text("")
    before = snapshot(tmp_path)
    cases = [
        (["g0007-01"], tmp_path / "new", 3, "no genome g0007-01 in this run"),
        (["not-an-id"], tmp_path / "new", 3, "is not a genome id"),
        (["g0001-01"], full, 2, "exists and is not empty"),
        (["g0001-01"], source.root / "renders" / "branch", 2, "is inside the run it branches from"),
        (["g0001-01"], source.root, 2, "exists and is not empty"),
        (["g0001-01"], tmp_path / "link", 2, "is a symbolic link"),
        (["g0001-01"], tmp_path / "a file", 2, "exists and is not a folder"),
        (["g0001-01", "g0001-02", "g0001-03"], tmp_path / "new", 3, "a population of 2 is fewer than the 3"),
    ]
    for names, target, code, message in cases:
        result = invoke("branch", *names, "--to", str(target), "--population", "2", "--root", str(source.root))
        assert result.exit_code == code, (names, target, result.output)
        assert message in result.output and len(result.output.splitlines()) == 1, result.output
        assert snapshot(tmp_path) == before
        assert not (tmp_path / "new").exists()


def test_init_from_seeds_a_run_with_genome_files(source: Layout, tmp_path: Path) -> None:
    loose = tmp_path / "mine"
    loose.mkdir()
    hand = loose / "g0042-00.xml"  # a genome kept outside any run, hand-edited
    text = source.genome_file("g0000-02").read_text().replace('id="g0000-02" generation="0"',
                                                                'id="g0042-00" generation="42"')
    hand.write_text(text)
    root = tmp_path / "seeded"
    result = invoke("init", "--root", str(root), "--from", str(source.genome_file("g0001-05")),
                    "--from", str(hand), "--population", "5", "--seed", "3")
    assert result.exit_code == 0, result.output
    assert "2 from the given files, 3 bred from them (seed 3)" in result.output
    genomes = read_generation(Layout(root), 0)
    assert len(genomes) == 5
    first, second = genomes[0], genomes[1]
    assert (first.origin.parents, first.origin.source_run) == (("g0001-05",), str(source.root.resolve()))
    assert (second.origin.parents, second.origin.source_file) == (("g0042-00",), str(hand.resolve()))
    assert second.origin.source_run is None and second.codes == read_genome(source.genome_file("g0000-02")).codes
    assert all(set(g.origin.parents) <= {"g0000-00", "g0000-01"} for g in genomes[2:])
    assert read_settings(Layout(root)).branched_from == (str(source.genome_file("g0001-05").resolve()),
                                                         str(hand.resolve()))
    # fewer files than --population's default: 16 genomes
    made = init_from(tmp_path / "sixteen", [hand])
    assert len(made.genomes) == 16 and made.chosen == 1


def test_init_from_refuses_other_profiles_and_links_and_writes_nothing(source: Layout, tmp_path: Path) -> None:
    other = Layout(tmp_path / "other")
    init_run(other.root, "experiment2", 3, 1)
    ours, theirs = source.genome_file("g0000-01"), other.genome_file("g0000-02")
    (tmp_path / "g0000-03.xml").symlink_to(source.genome_file("g0000-03"))
    root = tmp_path / "new"
    root.mkdir()
    cases: list[tuple[list[str | Path], int, str]] = [
        (["--from", ours, "--from", theirs], 3, f"{theirs}: is of profile 'experiment2', not 'experiment1'"),
        (["--profile", "experiment1", "--from", theirs], 3, f"{theirs}: is of profile 'experiment2'"),
        (["--from", tmp_path / "g0000-03.xml"], 3, "g0000-03.xml: is a symbolic link"),
        (["--from", tmp_path / "missing.xml"], 3, "missing.xml: cannot read"),
        (["--from", ours, "--from", ours, "--population", "2", "--seed", "1"], 0, ""),  # the same file once
    ]
    for args, code, message in cases:
        result = invoke("init", "--root", root, *args)
        assert result.exit_code == code, (args, result.output)
        if code:
            assert message in result.output and len(result.output.splitlines()) == 1, result.output
            assert list(root.iterdir()) == []
    assert len(list((root / "genomes" / "gen-0000").iterdir())) == 2


def test_init_from_a_fifo_is_refused_at_once(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "g0000-04.xml")
    result = invoke_process("init", "--root", tmp_path / "new", "--from", tmp_path / "g0000-04.xml")
    assert result.returncode == 3 and "g0000-04.xml: is a FIFO, not a regular file" in result.stderr
    assert not (tmp_path / "new").exists()


def test_init_from_refuses_a_genome_of_another_profile_file(source: Layout, tmp_path: Path) -> None:
    profile = tmp_path / "experiment1.toml"  # the same name, other bounds
    shipped = Path(__file__).resolve().parents[2] / "genomes" / "profiles" / "experiment1.toml"
    text = re.sub(r"(?m)^sun_elevation .*$", "sun_elevation = { min = 0, max = 80 }", shipped.read_text())
    profile.write_text(text)
    assert "max = 80" in text
    result = invoke("init", "--root", str(tmp_path / "new"), "--profile", str(profile),
                    "--from", str(source.genome_file("g0000-01")))
    assert result.exit_code == 3
    assert "does not match its profile: gene sun_elevation has bounds 0..90 in this file but 0..80" in result.output
    assert not (tmp_path / "new").exists()


def test_init_from_a_genome_of_the_run_itself_is_refused(source: Layout) -> None:
    result = invoke("init", "--root", str(source.root), "--force", "--from", str(source.genome_file("g0000-01")))
    assert result.exit_code == 1 and "is a genome of this run" in result.output
