"""The show and validate commands."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.model.genes import GENE_NAMES
from tests.helpers.cli import invoke_process
from tests.helpers.runs import snapshot


def test_show_prints_every_gene(runner: CliRunner, run_root: Path) -> None:
    result = runner.invoke(cli, ["show", str(run_root / "genomes" / "gen-0000" / "g0000-03.xml")])
    assert result.exit_code == 0
    for name in GENE_NAMES:
        assert f"\n{name} " in result.output
    assert "0 .. 90 deg" in result.output and "-800 .. 500 m" in result.output


def test_show_takes_an_id_of_the_run(runner: CliRunner, run_root: Path) -> None:
    by_file = runner.invoke(cli, ["show", str(run_root / "genomes" / "gen-0000" / "g0000-03.xml")])
    by_id = runner.invoke(cli, ["show", "g0000-03", "--root", str(run_root)])
    assert by_id.exit_code == 0, by_id.output
    assert by_id.output == by_file.output and by_id.output.startswith("g0000-03  generation 0")
    missing = runner.invoke(cli, ["show", "g0009-03", "--root", str(run_root)])
    assert missing.exit_code != 0 and "g0009-03.xml" in missing.output


def test_show_of_a_landscape_genome_gives_the_colours_its_hsl_genes_decode_to(runner: CliRunner,
                                                                               tmp_path: Path) -> None:
    from terravolve.model.genome import random_genomes
    from terravolve.model.genome_xml import write_genome
    from terravolve.model.profile import load_profile

    genome = random_genomes(load_profile("landscape"), 0, 1, seed=6)[0]
    result = runner.invoke(cli, ["show", str(write_genome(genome, tmp_path))])
    assert result.exit_code == 0, result.output
    assert "\ngrass_hue " in result.output and "28 .. 110 deg" in result.output
    expected = "  ".join("{} #{:02x}{:02x}{:02x}".format(m, *(round(c) for c in genome.colour(m)))
                         for m in ("sand", "rock", "grass"))
    assert f"\ncolours  {expected}\n" in result.output


def test_show_of_a_bad_genome(runner: CliRunner, tmp_path: Path) -> None:
    path = tmp_path / "g0000-00.xml"
    path.write_text("<genome")
    result = runner.invoke(cli, ["show", str(path)])
    assert result.exit_code == 3
    assert result.output == f"terravolve: error: {path}: malformed XML: unclosed token: line 1, column 0\n"


def test_validate_lists_every_problem(runner: CliRunner, run_root: Path) -> None:
    folder = run_root / "genomes" / "gen-0000"
    assert runner.invoke(cli, ["validate", "--root", str(run_root)]).exit_code == 0
    (folder / "g0000-01.xml").write_text("not xml")
    text = (folder / "g0000-02.xml").read_text()
    (folder / "g0000-02.xml").write_text(text.replace('version="1"', 'version="9"'))
    before = snapshot(run_root)
    result = runner.invoke(cli, ["validate", str(folder), str(folder / "g0000-05.xml")])
    assert result.exit_code == 3
    lines = result.output.strip().splitlines()
    assert len(lines) == 2
    assert "g0000-01.xml: malformed XML" in lines[0] and "g0000-02.xml: genome format version 9" in lines[1]
    assert snapshot(run_root) == before


def test_validate_a_missing_path(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(cli, ["validate", str(tmp_path / "nope.xml")])
    assert result.exit_code == 3 and "no such file" in result.output


def test_show_and_validate_speak_json(tmp_path: Path) -> None:
    import json

    runner = CliRunner()
    root = tmp_path / "run"
    assert runner.invoke(cli, ["init", "--root", str(root), "--population", "2", "--seed", "4"]).exit_code == 0
    genome = root / "genomes" / "gen-0000" / "g0000-01.xml"
    shown = json.loads(runner.invoke(cli, ["show", str(genome), "--json"]).output)
    assert shown["id"] == "g0000-01" and shown["origin"]["kind"] == "random"
    assert [g["name"] for g in shown["genes"]][:2] == ["sun_elevation", "sun_heading"]
    assert all(0 <= g["code"] <= 255 and g["minimum"] <= g["value"] <= g["maximum"] for g in shown["genes"])
    (root / "genomes" / "gen-0000" / "g0000-00.xml").write_text("<genome", encoding="utf-8")
    result = runner.invoke(cli, ["validate", "--root", str(root), "--json"])
    assert result.exit_code == 3
    report = json.loads(result.stdout)
    assert report["valid"] == ["g0000-01"] and report["problems"][0]["path"].endswith("g0000-00.xml")


@pytest.mark.parametrize("command", [["validate", "--root", "{root}"], ["validate", "{genome}"], ["show", "{genome}"],
                                     ["scene", "--root", "{root}"], ["scene", "--root", "{root}", "{genome}"]])
def test_a_fifo_named_like_a_genome_is_refused_at_once(run_root: Path, command: list[str]) -> None:
    genome = run_root / "genomes" / "gen-0000" / "g0000-03.xml"
    genome.unlink()
    os.mkfifo(genome)
    result = invoke_process(*(part.format(genome=genome, root=run_root) for part in command))
    assert result.returncode == 3, result.stderr
    [line] = result.stderr.splitlines()
    assert line == f"terravolve: error: {genome}: is a FIFO, not a regular file"


def test_a_5000_digit_code_is_not_repeated_whole(run_root: Path) -> None:
    genome = run_root / "genomes" / "gen-0000" / "g0000-03.xml"
    text = genome.read_text(encoding="utf-8")
    start = text.index('code="') + len('code="')
    genome.write_text(text[:start] + "9" * 5000 + text[text.index('"', start):], encoding="utf-8")
    for command in (["validate", "--root", str(run_root)], ["show", str(genome)]):
        result = CliRunner().invoke(cli, command)
        assert result.exit_code == 3, result.output
        [line] = result.output.splitlines()
        assert len(line) < 300 and "must be an integer" in line and "(5000 characters)" in line
