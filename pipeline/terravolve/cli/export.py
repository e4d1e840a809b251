"""Commands for the pictures a person keeps: export (render chosen genomes large) and keep (favourites)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import (
    RenderRequest,
    complete_id,
    export_options,
    export_settings,
    json_option,
    root_option,
    say,
)


@click.command()
@click.argument("ids", nargs=-1, required=True, metavar="ID...", shell_complete=complete_id)
@click.option("--heightmap", is_flag=True,
              help="Export each genome's height map instead: exports/<id>-WxH-heightmap.png (16-bit "
                   "grey, top-down), its .pgw world file and its .json sidecar (metres per pixel, area, "
                   "heights, water level, Unreal/Blender/Gaea/World Machine import scales).")
@click.option("--geotiff", is_flag=True, help="With --heightmap: also the heights in metres as a float32 GeoTIFF (.tif).")
@click.option("--r16", is_flag=True, help="With --heightmap: also the greys as raw 16-bit little-endian (.r16).")
@click.option("--flyover", type=click.FloatRange(min=0, min_open=True), default=None, metavar="SECONDS",
              help="Export a fly-over of SECONDS instead: frames rendered in parallel, encoded to "
                   "exports/<id>-WxH-QUALITY-flyover-Ss-Ffps.mp4 (H.264).")
@click.option("--fps", type=click.FloatRange(0.1, 120), default=None, metavar="N",
              help="Frames per second of a fly-over  [default: 24].")
@export_options
@json_option
@root_option
def export(ids: tuple[str, ...], heightmap: bool, geotiff: bool, r16: bool, flyover: float | None, fps: float | None,
           render: RenderRequest, quiet: bool, as_json: bool, root: Path) -> None:
    """Render chosen genomes (ids of any generation) into exports/<id>-WxH-QUALITY.png.

    Rendered as every picture is: sandboxed, cached (an export that is up to
    date is not rendered again), with a progress bar. The run's own size and
    quality are left as they are. Fewer pictures than --jobs share the cores out
    (one export renders on every core). --heightmap and --flyover export those instead
    of the picture (both may be given). An id that names no genome of the run is exit 3;
    a failed render is reported by id after the others are done (exit 4).
    """
    from terravolve.core.paths import Layout
    from terravolve.export.picture import export_pictures
    from terravolve.render.job import RenderSummary
    from terravolve.render.manifest import RenderStatus

    if fps is not None and flyover is None:
        raise click.UsageError("--fps needs --flyover SECONDS")
    if (geotiff or r16) and not heightmap:
        raise click.UsageError(f"--{'geotiff' if geotiff else 'r16'} needs --heightmap")
    settings = export_settings(render)
    if settings.timeout is None:  # an export is large: a runaway render stops, some hours on
        from dataclasses import replace

        from terravolve.render.settings import default_export_timeout

        settings = replace(settings, timeout=default_export_timeout(settings.size, settings.quality))
    layout = Layout(root)
    progress = not (quiet or as_json)
    summary = RenderSummary()
    #: what was made, by kind (JSON's "files" are the pictures, as before), then by id
    files: dict[str, dict[str, str]] = {}

    def add(kind: str, part: RenderSummary, made: dict[str, Path]) -> None:
        summary.records.extend(part.records)
        files[kind] = {gid: str(path) for gid, path in made.items()}

    if heightmap:
        from terravolve.export.heightmap import export_heightmaps

        extra = [name for name, asked in (("geotiff", geotiff), ("r16", r16)) if asked]
        part, maps = export_heightmaps(layout, ids, settings, progress=progress, extra=extra)
        add("heightmaps", part, {m.id: m.path for m in maps})
        add("sidecars", RenderSummary(), {m.id: m.sidecar for m in maps})
        add("world_files", RenderSummary(), {m.id: m.world_file for m in maps if m.world_file is not None})
        for index, name in enumerate(extra):
            add({"geotiff": "geotiffs", "r16": "raw16"}[name], RenderSummary(), {m.id: m.extras[index] for m in maps})
    if flyover is not None:
        from terravolve.export.flyover import DEFAULT_FPS, export_flyovers

        part, movies = export_flyovers(layout, ids, settings, flyover, fps=fps or DEFAULT_FPS, progress=progress)
        add("flyovers", part, {m.id: m.path for m in movies})
    if not heightmap and flyover is None:
        part, exports = export_pictures(layout, ids, settings, progress=progress)
        add("files", part, {e.id: e.path for e in exports})
    if as_json:
        click.echo(json.dumps({"folder": str(layout.exports_dir), **summary.to_dict(), **files}, indent=2))
    elif not quiet:
        for made in files.values():  # the pictures, height maps, sidecars, fly-overs
            for path in made.values():
                click.echo(path)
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
    from terravolve.core.paths import Layout
    from terravolve.rank.favourites import keep as keep_ids
    from terravolve.rank.favourites import read_favourites, unkeep

    layout = Layout(root)
    if not ids:
        if remove:
            raise click.UsageError("--remove needs the ids to take off")
        kept = read_favourites(layout)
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
