"""Commands for the pictures a person keeps: export (render chosen genomes large) and keep (favourites)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import backend_options, complete_id, export_options, json_option, root_option, say


@click.command()
@click.argument("ids", nargs=-1, required=True, metavar="ID...", shell_complete=complete_id)
@export_options
@json_option
@root_option
def export(ids: tuple[str, ...], jobs: int | None, size: tuple[int, int], quality: str,
           timeout: float | None, no_sandbox: bool, backend: str, scheduler: str | None,
           scheduler_file: Path | None, worker_wait: float | None, quiet: bool, as_json: bool,
           root: Path) -> None:
    """Render chosen genomes (ids of any generation) into exports/<id>-WxH-QUALITY.png.

    Rendered as every picture is: sandboxed, cached (an export that is up to
    date is not rendered again), with a progress bar. The run's own size and
    quality are left as they are. Fewer pictures than --jobs share the cores out
    (one export renders on every core). An id that names no genome of the run is exit 3;
    a failed render is reported by id after the others are done (exit 4).
    """
    from terravolve.paths import Layout
    from terravolve.render.export import export_pictures
    from terravolve.render.manifest import RenderStatus
    from terravolve.render.settings import RenderSettings

    settings = RenderSettings(size, quality, jobs, timeout, backend,
                              backend_options(backend, scheduler, scheduler_file, worker_wait),
                              sandbox=not no_sandbox)
    layout = Layout(root)
    summary, exports = export_pictures(layout, ids, settings, progress=not (quiet or as_json))
    if as_json:
        click.echo(json.dumps({"folder": str(layout.exports_dir), **summary.to_dict(),
                               "files": {e.id: str(e.path) for e in exports}}, indent=2))
    elif not quiet:
        for item in exports:
            click.echo(str(item.path))
        click.echo(f"{summary.count(RenderStatus.RENDERED)} rendered, {summary.count(RenderStatus.CACHED)} "
                   f"up to date, {len(summary.failed)} failed ({layout.exports_dir})", err=True)
    summary.raise_for_failures()


@click.command()
@click.argument("ids", nargs=-1, metavar="[ID...]", shell_complete=complete_id)
@click.option("--remove", is_flag=True, help="Take the ids off the favourites.")
@json_option
@root_option
def keep(ids: tuple[str, ...], remove: bool, as_json: bool, root: Path) -> None:
    """Mark genomes as favourites (renders/keep.txt); without ids, list them.

    The gallery (terravolve report) and the studio mark the favourites.
    """
    from terravolve.keepers import keep as keep_ids, read_keepers, unkeep
    from terravolve.paths import Layout

    layout = Layout(root)
    if not ids:
        if remove:
            raise click.UsageError("--remove needs the ids to take off")
        kept = read_keepers(layout)
        if as_json:
            click.echo(json.dumps({"file": str(layout.keep_file), "kept": kept}, indent=2))
        else:
            for gid in kept:
                click.echo(gid)
            if not kept:
                say("no favourites yet (terravolve keep ID marks one)")
        return
    if remove:
        changed, kept = unkeep(layout, ids)
        verb = "removed"
    else:
        changed, kept = keep_ids(layout, ids)
        verb = "kept"
    if as_json:
        click.echo(json.dumps({"file": str(layout.keep_file), verb: changed, "kept": kept}, indent=2))
    else:
        say(f"{verb} {', '.join(changed) if changed else 'nothing new'}; "
            f"{len(kept)} favourite(s) in {layout.keep_file}")


COMMANDS = [export, keep]
