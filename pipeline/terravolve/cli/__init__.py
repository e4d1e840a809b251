"""The ``terravolve`` command: one thin subcommand per stage, one error handler."""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
from typing import Any

import click

from terravolve import __version__
from terravolve.core.errors import TerravolveError, error_lines, short_line


def os_error_line(exc: OSError) -> str:
    """``PATH: cannot write: CAUSE`` (or read) for an OSError, short and on one line."""
    cause = exc.strerror or type(exc).__name__
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    text = f"{' -> '.join(names)}: {cause}" if names else str(exc) or cause
    text = " ".join(text.split())
    return short_line(text, 300)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the command's main thread: it ends the command as an interrupt does
    (its clean-up runs: render workers and POV-Rays stopped, previews removed), with 143."""


def _terminated(signum: int, frame: object) -> None:
    raise Terminated


def _interrupt_on_sigterm() -> Any:
    """Make SIGTERM an interrupt for the command's time; the handler it replaced (None off the
    main thread, where no handler can be set)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _terminated)


class TerravolveGroup(click.Group):
    """Maps the library's errors to the exit codes of docs/architecture.md and one-line messages.

    A command's module is imported when the command is asked for (COMMAND_HOMES), so a
    command pays only for its own imports; ``--help`` and completion list them all.
    """

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(all_commands())

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands:
            if cmd_name in COMMAND_HOMES:
                _register(COMMAND_HOMES[cmd_name])
            else:
                all_commands()  # a command missing from COMMAND_HOMES is slower, never lost
        return self.commands.get(cmd_name)

    def invoke(self, ctx: click.Context) -> Any:
        previous = _interrupt_on_sigterm()
        try:
            return super().invoke(ctx)
        except TerravolveError as exc:
            if ctx.meta.get("terravolve.debug"):
                raise
            for line in error_lines(exc):
                click.echo(short_line(line), err=True)
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt as exc:
            terminated = isinstance(exc, Terminated)
            click.echo(f"terravolve: {'terminated' if terminated else 'interrupted'}", err=True)
            ctx.exit(128 + signal.SIGTERM if terminated else 130)
        except BrokenPipeError:
            # the reader went away (`terravolve rank | head -1`): stop quietly, as git and ls do;
            # what is still buffered goes nowhere, so that leaving does not raise again
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            ctx.exit(0)
        except OSError as exc:
            # The safety net: a write path without its own WriteError (a full disk, a
            # read-only folder) still ends on one line naming the file and the cause.
            if ctx.meta.get("terravolve.debug"):
                raise
            click.echo(f"terravolve: error: {os_error_line(exc)}", err=True)
            ctx.exit(1)
        finally:
            # the render workers (joblib's reusable loky pool) end with the command; a command
            # that never loaded the backends started none
            backends = sys.modules.get("terravolve.render.backends")
            if backends is not None:
                backends.shutdown_local_workers()
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)


@click.group(cls=TerravolveGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="terravolve")
@click.option("--debug", is_flag=True, help="Show a traceback on errors.")
@click.option("-q", "--quiet", is_flag=True,
              help="Print errors only: no summaries, no progress bars (any command).")
@click.pass_context
def cli(ctx: click.Context, debug: bool, quiet: bool) -> None:
    """Evolve POV-Ray fractal landscapes with a genetic algorithm.

    A run folder holds genomes/ (one XML file per landscape, one folder per
    generation) and renders/ (their pictures). Rank pictures by renaming or
    tagging them, or let a measure rank them, and breed the next generation.
    """
    ctx.meta["terravolve.debug"] = debug
    ctx.meta["terravolve.quiet"] = quiet


#: Each command's name and the module of terravolve.cli whose COMMANDS list holds it
#: (test_cli checks the two agree): a command imports its own module only.
COMMAND_HOMES = {
    "init": "run", "branch": "run", "settings": "run",
    "show": "genome", "validate": "genome",
    "score": "scores",
    "gcf": "measures", "complexity": "measures", "measures": "measures",
    "rank": "ranking",
    "select": "ga", "crossover": "ga", "mutate": "ga", "breed": "ga",
    "children": "steering", "cross": "steering", "sweep": "steering", "lock": "steering", "unlock": "steering",
    "pick": "steering",
    "report": "report", "history": "report", "lineage": "report",
    "scene": "render", "render": "render",
    "export": "export", "keep": "export",
    "evolve": "evolve", "next": "evolve",
    "cluster": "slurm",
    "studio": "studio",
    "doctor": "doctor",
    "completion": "shell",
}
#: Modules of terravolve.cli whose COMMANDS list joins the group (one per stage family).
COMMAND_MODULES = tuple(dict.fromkeys(COMMAND_HOMES.values()))


def _set_quiet(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    if value:
        ctx.meta["terravolve.quiet"] = True  # meta is shared by the whole context tree


def _accept_quiet(command: click.Command) -> None:
    """Give a command without a -q of its own the global one: ``terravolve init -q`` works too."""
    if isinstance(command, click.Group):
        for sub in command.commands.values():
            _accept_quiet(sub)
    elif not any(param.name == "quiet" for param in command.params):
        command.params.append(click.Option(["-q", "--quiet"], is_flag=True, expose_value=False,
                                           callback=_set_quiet, help="No summary lines (as terravolve -q)."))


_registered: set[str] = set()


def _register(name: str) -> None:
    """Add the commands of the module ``terravolve.cli.<name>`` to the group (once)."""
    if name in _registered:
        return
    _registered.add(name)
    module = importlib.import_module(f"{__name__}.{name}")
    for command in module.COMMANDS:
        _accept_quiet(command)
        cli.add_command(command)


def all_commands() -> dict[str, click.Command]:
    """Every command of the group by name (importing every command module)."""
    for name in COMMAND_MODULES:
        _register(name)
    return dict(cli.commands)


#: Every option may be given in the environment: TERRAVOLVE_<COMMAND>_<OPTION>, say
#: TERRAVOLVE_RENDER_JOBS=4 or TERRAVOLVE_EXPORT_SIZE=3840x2160 (the command line wins).
ENV_PREFIX = "TERRAVOLVE"


def main() -> None:
    cli(prog_name="terravolve", auto_envvar_prefix=ENV_PREFIX)


if __name__ == "__main__":  # pragma: no cover
    main()
