"""The completion command: the shell code that completes terravolve's commands, options,
profiles, generations, ids and measures."""

from __future__ import annotations

import click
from click.shell_completion import get_completion_class


@click.command()
@click.argument("shell", type=click.Choice(["bash", "zsh", "fish"]))
@click.pass_context
def completion(ctx: click.Context, shell: str) -> None:
    """Print the completion code for SHELL; load it with, for bash,
    `eval "$(terravolve completion bash)"` (in ~/.bashrc to keep it)."""
    root = ctx.find_root()
    completer = get_completion_class(shell)
    assert completer is not None  # click knows the three shells offered
    program = root.info_name or "terravolve"
    code = completer(root.command, {}, program, f"_{program.upper().replace('-', '_')}_COMPLETE").source()
    click.echo(code)


COMMANDS = [completion]
