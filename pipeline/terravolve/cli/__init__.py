"""The ``terravolve`` command: one thin subcommand per stage, one error handler."""

from __future__ import annotations

import importlib
import os
import sys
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


class TerravolveGroup(click.Group):
    """Maps the library's errors to the exit codes of docs/architecture.md and one-line messages."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except TerravolveError as exc:
            if ctx.meta.get("terravolve.debug"):
                raise
            for line in error_lines(exc):
                click.echo(short_line(line), err=True)
            ctx.exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("terravolve: interrupted", err=True)
            ctx.exit(130)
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
            # the render workers (joblib's reusable loky pool) end with the command
            from terravolve.render.backends import shutdown_local_workers

            shutdown_local_workers()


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


#: Modules of terravolve.cli whose COMMANDS list joins the group (one per stage family).
COMMAND_MODULES = (
    "run",
    "genome",
    "scores",
    "measures",
    "ranking",
    "ga",
    "steering",
    "report",
    "render",
    "export",
    "evolve",
    "slurm",
    "studio",
    "doctor",
    "shell",
)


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


def _register() -> None:
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        for command in module.COMMANDS:
            _accept_quiet(command)
            cli.add_command(command)


_register()


#: Every option may be given in the environment: TERRAVOLVE_<COMMAND>_<OPTION>, say
#: TERRAVOLVE_RENDER_JOBS=4 or TERRAVOLVE_EXPORT_SIZE=3840x2160 (the command line wins).
ENV_PREFIX = "TERRAVOLVE"


def main() -> None:
    cli(prog_name="terravolve", auto_envvar_prefix=ENV_PREFIX)


if __name__ == "__main__":  # pragma: no cover
    main()
