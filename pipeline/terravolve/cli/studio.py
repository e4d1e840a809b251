"""The studio command: rank, compare and breed in the browser."""

from __future__ import annotations

from pathlib import Path

import click

from terravolve.cli.options import RenderRequest, render_options, render_settings, root_option


@click.command()
@click.option("--port", type=click.IntRange(0, 65535), default=8765, show_default=True,
              help="The port to listen on (0: any free one). Without --port, a busy 8765 (another "
                   "studio) makes it take the next free port; a busy port given is an error.")
@click.option("--host", default=None, metavar="ADDRESS",
              help="Listen on this address instead of 127.0.0.1 (anybody who can reach it and has "
                   "the token can rank and breed).")
@click.option("--no-browser", is_flag=True, help="Print the address only; do not open a browser.")
@render_options
@root_option
@click.pass_context
def studio(ctx: click.Context, port: int, host: str | None, no_browser: bool, render: RenderRequest, quiet: bool, root: Path) -> None:
    """Open the run in the browser: rank the latest generation, see genes, breed.

    Serves the run folder on 127.0.0.1 with a random token in the address it
    prints (and opens, unless --no-browser). The render options are those of
    `terravolve next`, used when the studio breeds. Ctrl+C stops it.
    """
    from terravolve.core.paths import Layout
    from terravolve.studio.server import LOOPBACK, is_loopback, serve

    if host is not None and not is_loopback(host):
        click.echo(f"terravolve: warning: the studio listens on {host}: anybody who can reach it "
                   "and has the token can rank and breed this run", err=True)
    # the run's size and quality, as for `next`: the studio breeds as `next` does
    settings = render_settings(root, render, same_as_run=True)
    asked = ctx.get_parameter_source("port") not in (None, click.core.ParameterSource.DEFAULT)
    serve(Layout(root), host=host or LOOPBACK, port=port, open_browser=not no_browser, render=settings,
          echo=click.echo, quiet=quiet, any_port=not asked, warn=lambda line: click.echo(line, err=True))


COMMANDS = [studio]
