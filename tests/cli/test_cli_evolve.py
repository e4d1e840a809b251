"""The evolve and next commands: their options, summaries and -q (whole runs: tests/run/test_evolve.py)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from tests.helpers.cli import invoke
from tests.helpers.runs import snapshot

TINY = ["--size", "48x36"]


@pytest.mark.parametrize("args, message", [
    (["evolve"], "Missing option '--generations'"),
    (["evolve", "-n", "-1"], "-1 is not in the range 0<=x<=9999"),
    (["evolve", "-n", "1", "--measure", "beauty"], "'beauty' is not one of"),
    (["next", "--measure", "beauty"], "'beauty' is not one of"),
    (["next", "--size", "48"], "is not a size like 320x240"),
])
def test_bad_options_are_usage_errors_that_write_nothing(init_root: Path, args: list[str], message: str) -> None:
    before = snapshot(init_root)
    result = invoke(*args, "--root", str(init_root))
    assert result.exit_code == 2
    assert message in result.output
    assert snapshot(init_root) == before


@pytest.mark.povray
def test_evolve_zero_generations_renders_and_scores_the_latest_then_hands_back(init_root: Path) -> None:
    result = invoke("evolve", "-n", "0", *TINY, "--root", str(init_root))
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[-2].startswith("generation 0: best g0000-0") and " gcf " in lines[-2]
    assert lines[-1] == ("autopilot done: generation 0 is rendered and scored in "
                         f"{init_root / 'renders' / 'gen-0000'}; rank it, or evolve further")
    assert sorted(p.name for p in (init_root / "renders" / "gen-0000").glob("*.png")) == [
        "g0000-00.png", "g0000-01.png", "g0000-02.png"]
    assert (init_root / "renders" / "gen-0000" / "scores.tsv").is_file()
    assert not (init_root / "genomes" / "gen-0001").exists()
    state = tomllib.loads((init_root / "renders" / "autopilot.toml").read_text(encoding="utf-8"))
    assert state == {"start": 0, "target": 0, "measure": "gcf", "finished": True, "size": "48x36",
                     "quality": "draft"}
    quiet = invoke("evolve", "-n", "0", *TINY, "-q", "--root", str(init_root))
    assert quiet.exit_code == 0 and quiet.output == ""


@pytest.mark.povray
def test_restart_forgets_an_unfinished_autopilot_of_another_measure(init_root: Path) -> None:
    state = init_root / "renders" / "autopilot.toml"
    state.parent.mkdir(parents=True)
    state.write_text('start = 0\ntarget = 3\nmeasure = "both"\n', encoding="utf-8")
    result = invoke("evolve", "-n", "0", "--measure", "kolmogorov", "--restart", *TINY, "-q", "--root", str(init_root))
    assert result.exit_code == 0, result.output
    assert tomllib.loads(state.read_text(encoding="utf-8"))["measure"] == "kolmogorov"
    assert "# measure: kolmogorov" in (init_root / "renders" / "gen-0000" / "scores.tsv").read_text(encoding="utf-8")


@pytest.mark.povray
def test_next_says_where_the_new_generation_is(init_root: Path) -> None:
    result = invoke("next", "--measure", "gcf", *TINY, "--root", str(init_root))
    assert result.exit_code == 0, result.output
    assert result.output.splitlines()[-1] == f"generation 1 is ready in {init_root / 'renders' / 'gen-0001'}"
    assert len(list((init_root / "renders" / "gen-0001").glob("*.png"))) == 3
    quiet = invoke("next", "--measure", "gcf", *TINY, "-q", "--root", str(init_root))
    assert quiet.exit_code == 0 and quiet.output == ""
    assert (init_root / "genomes" / "gen-0002").is_dir()
