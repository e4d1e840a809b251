"""The steering commands: children, cross, sweep, lock and unlock, and share codes (show, init
--from-code, branch --code): the files each writes, and its errors."""

from __future__ import annotations

from pathlib import Path

from terravolve.core.paths import Layout
from terravolve.model.genome_xml import read_genome
from terravolve.model.sharecode import share_code
from terravolve.run.breeding import read_generation
from tests.helpers.cli import invoke
from tests.helpers.runs import root_args, snapshot


def test_children_write_a_generation_of_one_genomes_children(run_of_eight: Layout) -> None:
    result = invoke("children", "g0000-03", "--count", "5", "--strength", "0.2", "--seed", "4", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    children = read_generation(run_of_eight, 1)
    parent = read_genome(run_of_eight.genome_file("g0000-03"))
    assert [c.id for c in children] == [f"g0001-0{i}" for i in range(5)]
    assert all(c.origin.parents == ("g0000-03",) and c.origin.seed == 4 and c.codes != parent.codes for c in children)
    assert {c.origin.operations[-1].param("strength") for c in children} == {"0.2"}
    assert not run_of_eight.bred_ranking_file(0).exists()  # generation 0 was not bred from


def test_an_id_of_no_genome_of_the_run_is_refused(run_of_eight: Layout) -> None:
    before = snapshot(run_of_eight.root)
    for args in (("children", "g0004-01"), ("cross", "g0000-01", "g0007-00"), ("sweep", "g0003-00", "water_level")):
        result = invoke(*args, *root_args(run_of_eight))
        assert result.exit_code == 3, result.output
        assert "in this run" in result.output and len(result.output.strip().splitlines()) == 1
    assert snapshot(run_of_eight.root) == before


def test_cross_writes_the_pairs_children(run_of_eight: Layout) -> None:
    result = invoke("cross", "g0000-01", "g0000-06", "--count", "4", "--mix", "1", "--mutation-rate", "0",
                    *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    b = read_genome(run_of_eight.genome_file("g0000-06"))
    children = read_generation(run_of_eight, 1)
    assert len(children) == 4 and all(c.codes == b.codes for c in children)  # mix 1: every gene from B
    assert all(c.origin.parents == ("g0000-01", "g0000-06") for c in children)
    twice = invoke("cross", "g0000-01", "g0000-01", *root_args(run_of_eight))
    assert twice.exit_code == 3 and "two genomes" in twice.output


def test_sweep_writes_one_row_of_codes(run_of_eight: Layout) -> None:
    result = invoke("sweep", "g0000-02", "water_level", "--steps", "4", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    assert [g.code("water_level") for g in read_generation(run_of_eight, 1)] == [0, 85, 170, 255]
    unknown = invoke("sweep", "g0000-02", "sea_level", *root_args(run_of_eight))
    assert unknown.exit_code == 3 and "no gene 'sea_level'" in unknown.output


def test_pick_keeps_the_pick_in_the_next_generation(run_of_eight: Layout) -> None:
    assert invoke("sweep", "g0000-02", "water_level", "--steps", "4", *root_args(run_of_eight)).exit_code == 0
    result = invoke("pick", "g0001-02", *root_args(run_of_eight))
    assert result.exit_code == 0, result.output
    following = read_generation(run_of_eight, 2)
    assert following[0].origin.kind == "elite" and following[0].origin.parents == ("g0001-02",)
    assert run_of_eight.bred_ranking_file(1).is_file()
    again = invoke("pick", "g0001-03", *root_args(run_of_eight))
    assert again.exit_code == 1 and "bred from" in again.output


def test_locks_are_stored_listed_and_honoured(run_of_eight: Layout) -> None:
    assert invoke("lock", "sun_heading", "water_level", *root_args(run_of_eight)).exit_code == 0
    assert "sun_heading" in run_of_eight.locks_file.read_text()
    listed = invoke("lock", *root_args(run_of_eight))
    assert listed.output.split() == ["sun_heading", "water_level"]
    assert invoke("breed", *root_args(run_of_eight)).exit_code == 0
    assert invoke("children", "g0001-04", "--strength", "1", *root_args(run_of_eight)).exit_code == 0
    parents = {g.id: g for g in read_generation(run_of_eight, 0) + read_generation(run_of_eight, 1)}
    for child in read_generation(run_of_eight, 1) + read_generation(run_of_eight, 2):
        own = parents[child.origin.parents[0]]
        assert child.code("sun_heading") == own.code("sun_heading")
        assert child.code("water_level") == own.code("water_level")
    locked_sweep = invoke("sweep", "g0000-00", "water_level", *root_args(run_of_eight))
    assert locked_sweep.exit_code == 3 and "locked" in locked_sweep.output
    assert invoke("unlock", "water_level", *root_args(run_of_eight)).output.strip() == "locked: sun_heading"
    assert invoke("unlock", "sun_heading", *root_args(run_of_eight)).exit_code == 0
    assert not run_of_eight.locks_file.exists()


def test_lock_errors(run_of_eight: Layout) -> None:
    unknown = invoke("lock", "sun_heading", "sea_level", *root_args(run_of_eight))
    assert unknown.exit_code == 3 and "no gene sea_level" in unknown.output
    genes = [s.name for s in read_genome(run_of_eight.genome_file("g0000-00")).specs if not s.static]
    everything = invoke("lock", *genes, *root_args(run_of_eight))
    assert everything.exit_code == 3 and "every gene that evolves" in everything.output
    assert not run_of_eight.locks_file.exists()
    run_of_eight.locks_file.write_text("genes = [" + ", ".join(f'"{g}"' for g in genes) + "]\n")  # by hand
    for args in (("children", "g0000-01"), ("cross", "g0000-01", "g0000-02")):
        locked = invoke(*args, *root_args(run_of_eight))
        assert locked.exit_code == 3 and "every gene that evolves is locked" in locked.output
    assert run_of_eight.generations() == [0]
    run_of_eight.locks_file.write_text('genes = ["sea_level"]\n')
    damaged = invoke("breed", *root_args(run_of_eight))
    assert damaged.exit_code == 3 and "locks.toml" in damaged.output and "sea_level" in damaged.output


def test_a_share_code_opens_the_same_landscape(run_of_eight: Layout, tmp_path: Path) -> None:
    genome = read_genome(run_of_eight.genome_file("g0000-05"))
    shown = invoke("show", run_of_eight.genome_file("g0000-05"))
    code = next(line for line in shown.output.splitlines() if line.startswith("code  ")).split()[-1]
    assert code == share_code(genome)
    result = invoke("init", "--from-code", code, "--population", "4", "--seed", "2", "--root", tmp_path / "new")
    assert result.exit_code == 0, result.output
    opened = read_genome(Layout(tmp_path / "new").genome_file("g0000-00"))
    assert opened.codes == genome.codes and opened.profile == genome.profile
    assert opened.origin.operations[0].param("code") == code
    branched = invoke("branch", "--code", code, "--to", tmp_path / "branch", *root_args(run_of_eight))
    assert branched.exit_code == 0, branched.output
    assert read_genome(Layout(tmp_path / "branch").genome_file("g0000-00")).codes == genome.codes


def test_a_code_with_one_character_wrong_is_refused(run_of_eight: Layout, tmp_path: Path) -> None:
    code = share_code(read_genome(run_of_eight.genome_file("g0000-05")))
    wrong = code[:9] + ("B" if code[9] != "B" else "C") + code[10:]
    result = invoke("init", "--from-code", wrong, "--root", tmp_path / "new")
    assert result.exit_code == 3
    assert result.output.count("\n") == 1 and "mistyped" in result.output
    assert not (tmp_path / "new" / "genomes").exists()
    branched = invoke("branch", "--code", wrong, "--to", tmp_path / "branch", *root_args(run_of_eight))
    assert branched.exit_code == 3 and not (tmp_path / "branch").exists()


def test_cli_defaults_match_the_library() -> None:
    from terravolve.cli import steering as cli_steering
    from terravolve.ga import steering

    assert (cli_steering.DEFAULT_COUNT, cli_steering.DEFAULT_STRENGTH, cli_steering.DEFAULT_MIX,
            cli_steering.DEFAULT_STEPS) == (steering.DEFAULT_COUNT, steering.DEFAULT_STRENGTH,
                                            steering.DEFAULT_MIX, steering.DEFAULT_STEPS)


def test_json_lists_what_each_lever_wrote(run_of_eight: Layout) -> None:
    import json

    made = invoke("children", "g0000-03", "--count", "3", "--seed", "4", "--json", *root_args(run_of_eight))
    assert made.exit_code == 0, made.output
    data = json.loads(made.output)
    assert data["generation"] == 1 and data["seed"] == 4
    assert data["written"] == [str(run_of_eight.genome_file(f"g0001-0{i}")) for i in range(3)]
    assert all(Path(p).is_file() for p in data["written"])
    swept = json.loads(invoke("sweep", "g0000-01", "water_level", "--steps", "4", "--json",
                              *root_args(run_of_eight)).output)
    assert swept["generation"] == 2 and len(swept["written"]) == 4
    locked = json.loads(invoke("lock", "sun_heading", "--json", *root_args(run_of_eight)).output)
    assert locked == {"locked": ["sun_heading"], "written": [str(run_of_eight.locks_file)]}
    assert json.loads(invoke("lock", "--json", *root_args(run_of_eight)).output) == {"locked": ["sun_heading"]}
    assert json.loads(invoke("unlock", "sun_heading", "--json", *root_args(run_of_eight)).output)["locked"] == []
