"""Tests of terravolve.cli.options: the options and completions several commands share."""

from __future__ import annotations

from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from terravolve.cli.options import (
    LazyChoice,
    RenderRequest,
    backend_options,
    globally_quiet,
    parse_size,
    render_options,
    render_settings,
    root_option,
    say,
)
from terravolve.render.backends import BACKENDS, BackendOptions
from terravolve.render.settings import RenderSettings
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke


def test_cli_choices_follow_the_registries() -> None:
    from terravolve.cli.options import BACKEND_NAMES
    from terravolve.render.scene import PRESETS
    from terravolve.render.settings import QUALITY_NAMES  # the --quality choices of cli.options

    assert set(BACKEND_NAMES) == set(BACKENDS)
    assert set(QUALITY_NAMES) == set(PRESETS)


@pytest.mark.povray
def test_commands_find_the_run_from_a_folder_inside_it(init_root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = init_root / "renders" / "gen-0000"
    assert invoke("render", "--root", str(init_root), "--size", "32x24", "-q").exit_code == 0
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
    monkeypatch.chdir(init_root / "genomes")
    assert invoke("validate").output.strip() == "3 genome(s) valid"


def test_generation_and_id_arguments_complete_from_the_run(init_root: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from click.shell_completion import ShellComplete

    from terravolve.cli import cli

    monkeypatch.chdir(init_root / "genomes")
    def complete(args: list[str], incomplete: str) -> list[str]:
        return [c.value for c in ShellComplete(cli, {}, "terravolve", "_TERRAVOLVE_COMPLETE")
                .get_completions(args, incomplete)]

    assert complete(["render"], "") == ["0"]
    assert complete(["rank"], "g0000-0") == ["g0000-00", "g0000-01", "g0000-02"]
    assert complete(["score", "--root", str(init_root)], "") == ["0"]


def test_root_option_finds_the_run_or_stays_here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    @click.command()
    @root_option
    def where(root: Path) -> None:
        click.echo(str(root))

    def root_seen(*args: str) -> str:
        result = CliRunner().invoke(where, list(args), catch_exceptions=False)
        assert result.exit_code == 0, result.output
        return result.output.strip()

    init_run(tmp_path / "run", "experiment1", 2, 1)
    inside = tmp_path / "run" / "genomes" / "gen-0000"
    monkeypatch.chdir(inside)
    assert root_seen() == str(tmp_path / "run")
    assert root_seen("--run", "elsewhere") == "elsewhere" == root_seen("--root", "elsewhere")
    outside = tmp_path / "no run"
    outside.mkdir()
    monkeypatch.chdir(outside)
    assert root_seen() == "."  # not in a run: the current folder, as given


@pytest.mark.parametrize("text, size", [("320x240", (320, 240)), ("48X36", (48, 36)), ("1x1", (1, 1))])
def test_parse_size(text: str, size: tuple[int, int]) -> None:
    assert parse_size(text) == size


@pytest.mark.parametrize("text", ["320", "0x240", "320x0", "-1x2", "3.5x2", "x", "320x240x2", ""])
def test_parse_size_refuses(text: str) -> None:
    with pytest.raises(click.BadParameter, match="is not a size like 320x240"):
        parse_size(text)


def _settings_command() -> click.Command:
    @click.command()
    @render_options
    @root_option
    def render(render: RenderRequest, quiet: bool, root: Path) -> None:
        settings = render_settings(root, render)
        click.echo(repr(settings))

    return render


def test_the_render_options_defaults_are_the_render_settings_defaults(tmp_path: Path) -> None:
    result = CliRunner().invoke(_settings_command(), ["--root", str(tmp_path)], catch_exceptions=False)
    assert result.output == repr(RenderSettings()) + "\n"


def test_size_and_quality_default_to_the_runs(tmp_path: Path) -> None:
    init_run(tmp_path, "experiment1", 3, 1)
    with (tmp_path / "genomes" / "run.toml").open("a", encoding="utf-8") as handle:
        handle.write('size = "80x60"\nquality = "final"\n')
    command = _settings_command()
    result = CliRunner().invoke(command, ["--root", str(tmp_path)], catch_exceptions=False)
    assert result.output == repr(RenderSettings((80, 60), "final")) + "\n"
    result = CliRunner().invoke(command, ["--root", str(tmp_path), "--size", "48x36"], catch_exceptions=False)
    assert result.output == repr(RenderSettings((48, 36), "final")) + "\n"


def test_backend_options_need_the_dask_backend(tmp_path: Path) -> None:
    with pytest.raises(click.UsageError, match="not both"):
        backend_options("dask", "tcp://127.0.0.1:8786", tmp_path / "scheduler.json")
    with pytest.raises(click.UsageError, match="need --backend dask"):
        backend_options("loky", "tcp://127.0.0.1:8786", None)
    with pytest.raises(click.UsageError, match="--worker-wait needs --backend dask"):
        backend_options("serial", None, None, 5.0)
    assert backend_options("loky", None, None) == BackendOptions()
    options = backend_options("dask", None, Path("scheduler.json"), 7.5)
    assert options.scheduler_file == Path("scheduler.json").resolve() and options.scheduler_file.is_absolute()
    assert options.worker_wait == 7.5 and options.scheduler is None
    assert backend_options("dask", "tcp://10.0.0.1:8786", None).worker_wait == BackendOptions().worker_wait


def test_lazy_choice_loads_its_names_once_when_first_needed() -> None:
    calls = []

    def load() -> list[str]:
        calls.append(1)
        return ["gcf", "kolmogorov"]

    choice = LazyChoice(load)
    assert calls == []
    assert choice.choices == ("gcf", "kolmogorov") and choice.choices == ("gcf", "kolmogorov")
    assert calls == [1]
    assert choice.convert("gcf", None, None) == "gcf"
    with pytest.raises(click.BadParameter):
        choice.convert("beauty", None, None)


def test_say_prints_unless_globally_quiet(capsys: pytest.CaptureFixture[str]) -> None:
    say("outside any command")
    assert capsys.readouterr().out == "outside any command\n" and not globally_quiet()

    @click.group()
    @click.option("-q", "quiet", is_flag=True)
    @click.pass_context
    def group(ctx: click.Context, quiet: bool) -> None:
        ctx.meta["terravolve.quiet"] = quiet

    @group.command()
    def talk() -> None:
        say(f"said (quiet: {globally_quiet()})")

    assert CliRunner().invoke(group, ["talk"]).output == "said (quiet: False)\n"
    assert CliRunner().invoke(group, ["-q", "talk"]).output == ""


def test_ids_of_an_older_generation_complete_from_their_prefix(init_root: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from click.shell_completion import ShellComplete

    from terravolve.cli import cli

    assert invoke("breed", "--root", str(init_root), "-q").exit_code == 0
    monkeypatch.chdir(init_root)

    def complete(args: list[str], incomplete: str) -> list[str]:
        return [c.value for c in ShellComplete(cli, {}, "terravolve", "_TERRAVOLVE_COMPLETE")
                .get_completions(args, incomplete)]

    assert complete(["rank"], "") == ["g0001-00", "g0001-01", "g0001-02", "0", "1"]  # the latest first
    assert complete(["rank"], "g0000-0") == ["g0000-00", "g0000-01", "g0000-02"]
    assert complete(["rank"], "g0007-") == []
    assert complete(["select"], "1") == ["1"]
