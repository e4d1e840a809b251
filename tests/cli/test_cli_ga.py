"""The select, crossover, mutate and breed commands: exit codes and files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from terravolve.core.paths import Layout
from terravolve.ga.breed import replay_origin
from terravolve.model.genome_xml import read_genome
from terravolve.rank.ranking import read_bred_ranking
from tests.helpers.cli import invoke
from tests.helpers.runs import make_run, place_pictures, rename, root_args, write_scores


def test_select_prints_the_pairs_breed_draws(run_of_eight: Layout) -> None:
    result = invoke("select", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    pairs = [tuple(line.split("\t")) for line in result.output.splitlines()]
    assert len(pairs) == 4  # experiment1: no elite, 8 children
    assert invoke("breed", *root_args(run_of_eight)).exit_code == 0
    children = [read_genome(p) for p in run_of_eight.genome_files(1)]
    assert [c.origin.parents for c in children[::2]] == pairs


def test_select_pairs_seed_and_out(run_of_eight: Layout, tmp_path: Path) -> None:
    out = tmp_path / "pairs.tsv"
    result = invoke("select", "0", "--pairs", "20", "--seed", "3", "--out", out, *root_args(run_of_eight))
    assert result.exit_code == 0 and "20 pairs" in result.output
    lines = out.read_text().splitlines()
    assert len(lines) == 20 and all(a != b for a, b in (line.split("\t") for line in lines))
    again = invoke("select", "0", "--pairs", "20", "--seed", "3", *root_args(run_of_eight))
    assert again.output.splitlines() == lines


def test_crossover_of_two_files(run_of_eight: Layout, tmp_path: Path) -> None:
    a, b = run_of_eight.genome_file("g0000-01"), run_of_eight.genome_file("g0000-04")
    out = tmp_path / "kids"
    result = invoke("crossover", a, b, "--out", out, "--seed", "5", "--kind", "uniform")
    assert result.exit_code == 0, result.output
    children = [read_genome(out / "g0001-00.xml"), read_genome(out / "g0001-01.xml")]
    parents = {g.id: g for g in (read_genome(a), read_genome(b))}
    assert children[0].origin.parents == ("g0000-01", "g0000-04") and children[0].origin.seed == 5
    for child in children:
        assert (replay_origin(child, parents) == child.code_array()).all()
    # next free ids, and a refusal to overwrite given ids
    assert invoke("crossover", a, b, "--out", out).exit_code == 0
    assert (out / "g0001-03.xml").exists()
    refused = invoke("crossover", a, b, "--out", out, "--ids", "g0001-00,g0001-09")
    assert refused.exit_code == 1 and "exists already" in refused.output
    assert not (out / "g0001-09.xml").exists()


def test_crossover_is_reproducible_and_checks_its_input(run_of_eight: Layout, tmp_path: Path) -> None:
    a, b = run_of_eight.genome_file("g0000-01"), run_of_eight.genome_file("g0000-04")
    for name in ("x", "y"):
        invoke("crossover", a, b, "--out", tmp_path / name, "--seed", "8")
    assert (tmp_path / "x" / "g0001-00.xml").read_bytes() == (tmp_path / "y" / "g0001-00.xml").read_bytes()
    broken = tmp_path / "g0000-09.xml"
    broken.write_text("<genome")
    result = invoke("crossover", a, broken, "--out", tmp_path / "z")
    assert result.exit_code == 3 and "g0000-09.xml" in result.output
    other = make_run(tmp_path / "other", population=2, profile="experiment2")
    result = invoke("crossover", a, other.genome_file("g0000-01"), "--out", tmp_path / "z",
                    "--ids", "g0001-00,g0001-01")
    assert result.exit_code == 3 and "bounds" in result.output
    assert not (tmp_path / "z").exists()


def test_crossover_then_mutate_is_a_breeding_step(run_of_eight: Layout, tmp_path: Path) -> None:
    a, b = run_of_eight.genome_file("g0000-02"), run_of_eight.genome_file("g0000-07")
    scratch, final = tmp_path / "scratch", tmp_path / "gen"
    invoke("crossover", a, b, "--out", scratch, "--seed", "1")
    result = invoke("mutate", scratch / "g0001-00.xml", "--out", final, "--seed", "2", "--rate", "0.1")
    assert result.exit_code == 0, result.output
    child = read_genome(final / "g0001-00.xml")
    assert [op.name for op in child.origin.operations] == ["crossover", "mutation"]
    assert child.origin.operations[1].param("seed") == "2"
    parents = {g.id: g for g in (read_genome(a), read_genome(b))}
    assert (replay_origin(child, parents) == child.code_array()).all()


def test_mutate_refuses_its_input_and_keeps_rate_zero_codes(run_of_eight: Layout, tmp_path: Path) -> None:
    source = run_of_eight.genome_file("g0000-03")
    result = invoke("mutate", source, "--out", run_of_eight.generation_dir(0))
    assert result.exit_code == 1 and "own input" in result.output
    result = invoke("mutate", source, "--out", tmp_path, "--rate", "0", "--id", "g0001-30")
    assert result.exit_code == 0
    mutated = read_genome(tmp_path / "g0001-30.xml")
    assert mutated.codes == read_genome(source).codes and mutated.origin.parents == ("g0000-03",)
    assert invoke("mutate", source, "--out", tmp_path, "--id", "nonsense").exit_code == 3


def test_breed_writes_the_next_generation_and_refuses_to_overwrite(run_of_eight: Layout) -> None:
    pictures = place_pictures(run_of_eight)
    rename(pictures["g0000-05"], "1-")
    write_scores(run_of_eight, 0, {f"g0000-{i:02d}": float(i) for i in range(8)})
    result = invoke("breed", "--elite", "1", "--seed", "4", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    assert "user+gcf" in result.output and "seed 4" in result.output
    children = [read_genome(p) for p in run_of_eight.genome_files(1)]
    assert len(children) == 8 and children[0].origin == children[0].origin.__class__("elite", None, ("g0000-05",))
    decision = read_bred_ranking(run_of_eight, 0)
    assert decision is not None
    assert decision.ids[:2] == ("g0000-05", "g0000-07")
    before = {p.name: p.read_bytes() for p in run_of_eight.genome_files(1)}
    refused = invoke("breed", "0", *root_args(run_of_eight))
    assert refused.exit_code == 1 and "--force" in refused.output
    assert invoke("breed", "0", "--force", "--seed", "4", "--elite", "1", *root_args(run_of_eight)).exit_code == 0
    assert {p.name: p.read_bytes() for p in run_of_eight.genome_files(1)} == before


def test_breed_options_reach_the_origins(run_of_eight: Layout) -> None:
    result = invoke("breed", "--kind", "single-point", "--mutation-rate", "0", "--pressure", "1.2",
                    "--crossover-rate", "1", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    child = read_genome(run_of_eight.genome_files(1)[0])
    selection, crossing, mutation = child.origin.operations
    assert selection.param("pressure") == "1.2" and crossing.param("kind") == "single-point"
    assert mutation.param("bits") == "" and mutation.param("rate") == "0.0"


def test_breed_measure_picks_the_scores_column(run_of_eight: Layout) -> None:
    ids = [f"g0000-{i:02d}" for i in range(8)]
    write_scores(run_of_eight, 0, {g: float(i) for i, g in enumerate(ids)}, "gcf",
                 other={g: float(7 - i) for i, g in enumerate(ids)})
    assert invoke("breed", "--measure", "kolmogorov", *root_args(run_of_eight)).exit_code == 0
    decision = read_bred_ranking(run_of_eight, 0)
    assert decision is not None
    assert decision.ids[0] == "g0000-00" and decision.entries[0].decided_by == "kolmogorov"
    assert decision.entries[0].score is not None and np.isclose(decision.entries[0].score, 7.0)
