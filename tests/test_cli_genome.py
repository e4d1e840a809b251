"""The init, show and validate commands, and the CLI's error handling."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from conftest import snapshot
from terravolve import __version__
from terravolve.cli import cli
from terravolve.genes import GENE_NAMES
from terravolve.genome_xml import read_genome
from terravolve.profile import load_profile


def test_init_same_seed_gives_identical_files(runner: CliRunner, tmp_path: Path) -> None:
    for name in ("a", "b", "c"):
        seed = "8" if name == "c" else "7"
        result = runner.invoke(cli, ["init", "--seed", seed, "--root", str(tmp_path / name)])
        assert result.exit_code == 0, result.output
    a, b, c = (snapshot(tmp_path / n / "genomes" / "gen-0000") for n in "abc")
    assert len(a) == 16 and a == b
    assert a.keys() == c.keys() and a != c


def test_init_values_lie_in_the_profile(runner: CliRunner, tmp_path: Path) -> None:
    for profile in ("experiment1", "experiment2"):
        root = tmp_path / profile
        assert runner.invoke(cli, ["init", "--profile", profile, "--seed", "3", "--population", "24",
                                   "--root", str(root)]).exit_code == 0
        prof = load_profile(profile)
        files = sorted((root / "genomes" / "gen-0000").glob("*.xml"))
        assert [f.stem for f in files] == [f"g0000-{i:02d}" for i in range(24)]
        for file in files:
            genome = read_genome(file)
            for name, value in genome.values.items():
                spec = prof.spec(name)
                assert spec.minimum <= value <= spec.maximum
                if spec.static:
                    assert value == spec.minimum
        settings = (root / "genomes" / "run.toml").read_text()
        assert f'profile = "{profile}"' in settings and "seed = 3" in settings and "population = 24" in settings


def test_init_refuses_to_overwrite(runner: CliRunner, run_root: Path) -> None:
    before = snapshot(run_root)
    result = runner.invoke(cli, ["init", "--seed", "9", "--root", str(run_root)])
    assert result.exit_code == 1
    assert "exists already" in result.output and "--force" in result.output
    assert snapshot(run_root) == before
    assert runner.invoke(cli, ["init", "--seed", "9", "--force", "--root", str(run_root)]).exit_code == 0
    assert snapshot(run_root) != before


def test_init_with_bad_profile_writes_nothing(runner: CliRunner, tmp_path: Path) -> None:
    profile = tmp_path / "bad.toml"
    profile.write_text('[genes]\nsun_elevation = { min = 5, max = 1 }\n')
    result = runner.invoke(cli, ["init", "--profile", str(profile), "--root", str(tmp_path / "run")])
    assert result.exit_code == 3
    assert result.output.count("\n") == 1 and str(profile) in result.output
    assert not (tmp_path / "run").exists()


def test_show_prints_every_gene(runner: CliRunner, run_root: Path) -> None:
    result = runner.invoke(cli, ["show", str(run_root / "genomes" / "gen-0000" / "g0000-03.xml")])
    assert result.exit_code == 0
    for name in GENE_NAMES:
        assert f"\n{name} " in result.output
    assert "0 .. 90 deg" in result.output and "-800 .. 500 m" in result.output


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


def test_version() -> None:
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0 and __version__ in result.output


def test_every_command_has_help(runner: CliRunner) -> None:
    for name, command in cli.commands.items():
        result = runner.invoke(cli, [name, "--help"])
        assert result.exit_code == 0 and "Usage:" in result.output, name
        assert command.help, name


def test_usage_error_exit_code(runner: CliRunner) -> None:
    assert runner.invoke(cli, ["init", "--population", "zero"]).exit_code == 2


def test_help_imports_nothing_heavy() -> None:
    code = ("import sys; from terravolve.cli import cli\n"
            "try:\n    cli(['--help'])\nexcept SystemExit:\n    pass\n"
            "heavy = [m for m in ('OpenImageIO', 'joblib', 'jinja2', 'matplotlib', 'dask', 'distributed')"
            " if m in sys.modules]\nprint('HEAVY', heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "HEAVY []" in out


def test_global_quiet_silences_summaries(runner: CliRunner, tmp_path: Path) -> None:
    root = tmp_path / "run"
    result = runner.invoke(cli, ["-q", "init", "--seed", "1", "--root", str(root)])
    assert result.exit_code == 0 and result.output == ""
    assert runner.invoke(cli, ["-q", "validate", "--root", str(root)]).output == ""
    loud = runner.invoke(cli, ["validate", "--root", str(root)])
    assert loud.output == "16 genome(s) valid\n"
    bad = runner.invoke(cli, ["-q", "show", str(tmp_path / "none.xml")])
    assert bad.exit_code == 3 and "cannot read" in bad.output


def test_every_command_takes_q_after_its_name_too(runner: CliRunner, tmp_path: Path) -> None:
    import click

    def leaves(group: click.Group, path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
        found = []
        for name, command in group.commands.items():
            found += leaves(command, path + (name,)) if isinstance(command, click.Group) else [path + (name,)]
        return found

    for path in leaves(cli):
        assert "-q, --quiet" in runner.invoke(cli, [*path, "--help"]).output, path
    root = tmp_path / "run"
    result = runner.invoke(cli, ["init", "--seed", "1", "--root", str(root), "-q"])
    assert result.exit_code == 0 and result.output == ""
    assert runner.invoke(cli, ["validate", "--root", str(root), "-q"]).output == ""
    assert runner.invoke(cli, ["validate", "--root", str(root)]).output == "16 genome(s) valid\n"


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


def test_a_read_only_run_folder_is_a_one_line_error(tmp_path: Path) -> None:
    import os

    if os.geteuid() == 0:  # root writes anywhere: make the folder a file's child instead
        blocker = tmp_path / "file"
        blocker.write_text("not a folder", encoding="utf-8")
        root = blocker / "run"
    else:
        (tmp_path / "ro").mkdir(mode=0o500)
        root = tmp_path / "ro" / "run"
    result = CliRunner().invoke(cli, ["init", "--root", str(root), "--population", "2"])
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("terravolve: error: ") and "cannot write" in lines[0]
    assert "Traceback" not in result.output
