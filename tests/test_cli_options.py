"""Tests of terravolve.cli.options: the options and completions several commands share."""

from __future__ import annotations

from pathlib import Path

import pytest

from cli_helpers import invoke
from cli_helpers import run  # noqa: F401 (a fixture: a run of 3 genomes)
from terravolve.render.backends import BACKENDS


def test_cli_choices_follow_the_registries() -> None:
    from terravolve.cli.options import BACKEND_NAMES, QUALITY_NAMES
    from terravolve.render.scene import QUALITIES

    assert set(BACKEND_NAMES) == set(BACKENDS)
    assert set(QUALITY_NAMES) == set(QUALITIES)


@pytest.mark.povray
def test_commands_find_the_run_from_a_folder_inside_it(run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = run / "renders" / "gen-0000"
    assert invoke("render", "--root", str(run), "--size", "32x24", "-q").exit_code == 0
    monkeypatch.chdir(folder)
    ranked = invoke("rank", "1-g0000-02.png", "g0000-00")
    assert ranked.exit_code == 0, ranked.output
    assert (folder / "ranking.txt").read_text(encoding="utf-8").split("\n")[-3:-1] == ["g0000-02", "g0000-00"]
    shown = invoke("rank")
    assert shown.exit_code == 0 and shown.output.splitlines()[1].split()[:3] == ["1", "g0000-02", "user"]
    import json

    listed = json.loads(invoke("rank", "--json").output)
    assert [e["id"] for e in listed["ranking"]][:2] == ["g0000-02", "g0000-00"]
    assert listed["ranking"][0]["decided_by"] == "user" and len(listed["ranking"]) == 3
    assert invoke("rank", "0", "not-a-picture.png").exit_code == 3
    monkeypatch.chdir(run / "genomes")
    assert invoke("validate").output.strip() == "3 genome(s) valid"


def test_generation_and_id_arguments_complete_from_the_run(run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from click.shell_completion import ShellComplete

    from terravolve.cli import cli

    monkeypatch.chdir(run / "genomes")
    def complete(args: list[str], incomplete: str) -> list[str]:
        return [c.value for c in ShellComplete(cli, {}, "terravolve", "_TERRAVOLVE_COMPLETE")
                .get_completions(args, incomplete)]

    assert complete(["render"], "") == ["0"]
    assert complete(["rank"], "g0000-0") == ["g0000-00", "g0000-01", "g0000-02"]
    assert complete(["score", "--root", str(run)], "") == ["0"]
