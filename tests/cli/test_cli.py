"""The terravolve group: its commands, --version, -q, and the one error handler."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from terravolve import __version__
from terravolve.cli import COMMAND_HOMES, COMMAND_MODULES, all_commands, cli
from tests.helpers.cli import invoke


def test_version() -> None:
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0 and __version__ in result.output


def test_every_command_has_help(runner: CliRunner) -> None:
    for name, command in all_commands().items():
        result = runner.invoke(cli, [name, "--help"])
        assert result.exit_code == 0 and "Usage:" in result.output, name
        assert command.help, name


def test_every_command_is_found_in_its_home_module() -> None:
    import importlib

    homes = {command.name: module for module in COMMAND_MODULES
             for command in importlib.import_module(f"terravolve.cli.{module}").COMMANDS}
    assert homes == COMMAND_HOMES


def test_help_lists_the_commands() -> None:
    result = invoke("--help")
    for name in ("rank", "select", "crossover", "mutate", "breed"):
        assert f"  {name} " in result.output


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
        commands = all_commands() if group is cli else group.commands
        for name, command in commands.items():
            found += leaves(command, path + (name,)) if isinstance(command, click.Group) else [path + (name,)]
        return found

    for path in leaves(cli):
        assert "-q, --quiet" in runner.invoke(cli, [*path, "--help"]).output, path
    root = tmp_path / "run"
    result = runner.invoke(cli, ["init", "--seed", "1", "--root", str(root), "-q"])
    assert result.exit_code == 0 and result.output == ""
    assert runner.invoke(cli, ["validate", "--root", str(root), "-q"]).output == ""
    assert runner.invoke(cli, ["validate", "--root", str(root)]).output == "16 genome(s) valid\n"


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


def test_an_error_is_one_line_per_problem_and_debug_shows_the_error_itself(tmp_path: Path) -> None:
    from terravolve.core.errors import GenomeError

    missing, broken = tmp_path / "none.xml", tmp_path / "g0000-00.xml"
    broken.write_text("<genome", encoding="utf-8")
    result = CliRunner().invoke(cli, ["validate", str(missing), str(broken)])
    assert result.exit_code == 3
    assert result.output.splitlines() == [f"terravolve: error: {missing}: no such file or folder",
                                          f"terravolve: error: {broken}: malformed XML: unclosed token: "
                                          "line 1, column 0"]
    debug = CliRunner().invoke(cli, ["--debug", "show", str(missing)])
    assert isinstance(debug.exception, GenomeError) and debug.exception.path == missing
    assert "terravolve: error" not in debug.output


#: What the fast commands must not import: pictures, plots, models, pools, clusters, templates.
HEAVY = ("OpenImageIO", "matplotlib", "sklearn", "scipy", "dask", "distributed", "joblib", "loky", "jinja2",
         "tqdm", "starlette", "uvicorn", "imageio_ffmpeg")


def _imported(args: list[str], also: tuple[str, ...] = ()) -> tuple[int, list[str]]:
    """Exit code and the HEAVY modules (and numpy, and ``also``) a ``terravolve ARGS`` process imported."""
    code = ("import json, sys\nfrom terravolve.__main__ import main\n"
            f"sys.argv = ['terravolve', *{args!r}]\n"
            "try:\n    main()\n    status = 0\nexcept SystemExit as exc:\n    status = exc.code or 0\n"
            f"print(json.dumps([status, [m for m in {(*HEAVY, 'numpy', *also)!r} if m in sys.modules]]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    status, heavy = json.loads(out.strip().splitlines()[-1])
    return int(status), list(heavy)


def test_the_fast_commands_import_nothing_heavy(run_root: Path) -> None:
    genome = next((run_root / "genomes" / "gen-0000").glob("*.xml"))
    root = ["--root", str(run_root)]
    for args, also_not in ((["--version"], ("numpy",)), (["show", str(genome)], ("numpy",)),
                           (["keep", *root], ("numpy",)), (["validate", *root], ("numpy",)),
                           (["rank", *root], ()), (["history", *root], ())):
        status, heavy = _imported(args)
        assert status == 0, args
        assert [m for m in heavy if m in HEAVY or m in also_not] == [], args


def test_rank_and_history_of_a_scored_ranked_run_import_no_numpy(tmp_path: Path) -> None:
    """What a person runs between renders: the scores table is read, the diversity taken from its
    cache, the measures' names known without numpy, zstd's compressor or importlib.metadata."""
    from terravolve.rank.ranking import write_person_ranking
    from terravolve.score.scores import score_generation
    from tests.helpers.runs import make_run, place_pictures

    layout = make_run(tmp_path / "run", population=6)
    place_pictures(layout, grey_step=30)
    score_generation(layout, 0, "both")
    ids = layout.genome_ids(0)
    write_person_ranking(layout, 0, [ids[3], ids[1]])
    root = ["--root", str(layout.root)]
    assert _imported(["history", *root])[0] == 0  # measures the diversity once, into its cache
    light = ("numpy", "importlib.metadata", "defusedxml")
    for args in (["rank", *root], ["rank", "0", *root], ["history", *root], ["history", "--json", *root]):
        status, heavy = _imported(args, also=light)
        assert status == 0, args
        assert heavy == [], args
