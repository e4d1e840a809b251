"""The init command: a run's first generation and settings."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.model.genome_xml import read_genome
from terravolve.model.profile import load_profile
from tests.helpers.runs import snapshot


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


def test_an_experiment1_run_stays_experiment1_under_the_landscape_default(tmp_path: Path) -> None:
    """The default profile is landscape now; a run of experiment1 keeps the profile it recorded:
    its next generation is bred with experiment1's genes, in version 1 files as before."""
    from terravolve.model.genes import GENE_NAMES
    from tests.helpers.cli import invoke
    from tests.helpers.runs import make_run, root_args, write_scores

    layout = make_run(tmp_path / "old", population=8, profile="experiment1", seed=11)
    before = {p.name: p.read_bytes() for p in layout.genome_files(0)}
    write_scores(layout, 0, {f"g0000-{i:02d}": float(i) for i in range(8)})
    result = invoke("breed", "--seed", "4", *root_args(layout))
    assert result.exit_code == 0, result.output
    assert {p.name: p.read_bytes() for p in layout.genome_files(0)} == before
    children = layout.genome_files(1)
    assert len(children) == 8
    for path in children:
        genome = read_genome(path)
        assert genome.profile == "experiment1" and genome.gene_names == GENE_NAMES
        assert genome.specs == load_profile("experiment1").specs
        assert path.read_bytes().startswith(b"<?xml version='1.0' encoding='utf-8'?>\n<genome version=\"1\"")
    assert 'profile = "experiment1"' in (layout.root / "genomes" / "run.toml").read_text()
