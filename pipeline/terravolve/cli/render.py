"""Commands that make pictures: scene (genomes → POV-Ray scenes) and render (scenes → PNGs)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from terravolve.cli.options import (
    RenderRequest,
    complete_generation,
    json_option,
    render_options,
    render_settings,
    root_option,
    say,
)
from terravolve.render.settings import DEFAULT_QUALITY, QUALITY_NAMES

if TYPE_CHECKING:
    from terravolve.render.shard import Shard

@click.command()
@click.argument("targets", nargs=-1, type=click.Path(path_type=Path), metavar="[GEN | GENOME.xml...]")
@click.option("--quality", type=click.Choice(QUALITY_NAMES), default=DEFAULT_QUALITY.value, show_default=True,
              help="The quality the scenes are for (a scene is the same at every quality: only the "
         "anti-aliasing of its render differs).")
@json_option
@root_option
def scene(targets: tuple[Path, ...], quality: str, as_json: bool, root: Path) -> None:
    """Write POV-Ray scenes renders/gen-N/.work/<id>.pov (default: the latest generation)."""
    from terravolve.core.paths import Layout
    from terravolve.model.genome_xml import read_genome
    from terravolve.render.slopes import write_bounded_scenes

    layout = Layout(root)
    files = [t for t in targets if t.suffix == ".xml"]
    if files and len(files) != len(targets):
        raise click.UsageError("give either one generation or genome files, not both")
    if len(targets) > 1 and not files:
        raise click.UsageError("give one generation at most")
    if files:
        paths = write_bounded_scenes(layout, [read_genome(f) for f in files], quality)
    else:
        generation = layout.resolve_generation(str(targets[0]) if targets else None)
        paths = write_bounded_scenes(layout, generation, quality)
    if as_json:
        click.echo(json.dumps({"written": [str(p) for p in paths]}, indent=2))
        return
    folders = ", ".join(sorted({str(p.parent) for p in paths}))
    say(f"{len(paths)} scene(s) in {folders}")


def _shard(ctx: click.Context, param: click.Parameter, value: str | None) -> Shard | None:
    from terravolve.render.shard import parse_shard

    if value is None:
        return None
    try:
        return parse_shard(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None


@click.command()
@click.argument("generation", required=False, metavar="[GEN]", shell_complete=complete_generation)
@render_options
@click.option("--shard", metavar="K/N|auto", default=None, callback=_shard,
              help="Render only part K of N (1-based) of the generation, for job arrays; "
                   "auto: this Slurm array task's part (SLURM_ARRAY_TASK_ID, _MIN, _STEP, _COUNT).")
@json_option
@root_option
def render(generation: str | None, render: RenderRequest, quiet: bool, shard: Shard | None,
           as_json: bool, root: Path) -> None:
    """Render every genome of a generation to renders/gen-N/<id>.png (default: the latest).

    Pictures that are up to date are skipped; identical scenes render once. A
    failed or timed-out render is reported by id after all others are tried
    (exit code 4); run the command again to render only what is missing. With
    --shard, many processes (a job array) share a generation's renders, each
    writing renders/gen-N/.work/shard-KK-of-NN.tsv. Size and quality default to the
    run's (genomes/run.toml; the first render records them); a picture rendered
    anew keeps its name and its tags and rating (extended attributes). Pictures larger
    than 160x120 that do not exist yet first show as renders/gen-N/<id>.preview.png, a
    fifth-size draft, each removed when its picture is written.
    """
    from terravolve.core.paths import Layout
    from terravolve.render.generation import render_generation
    from terravolve.render.manifest import RenderStatus
    from terravolve.run.settings import record_render_settings

    settings = render_settings(root, render)
    layout = Layout(root)
    number = layout.resolve_generation(generation)
    summary = render_generation(layout, number, settings=settings, progress=not (quiet or as_json), shard=shard,
                                preview=True)
    record_render_settings(layout, settings.size, settings.quality)
    if as_json:
        click.echo(json.dumps({"generation": number, "shard": None if shard is None else str(shard),
                               "folder": str(layout.render_dir(number)), **summary.to_dict()}, indent=2))
    elif not quiet:
        part = f" shard {shard}" if shard else ""
        click.echo(f"generation {number}{part}: {summary.count(RenderStatus.RENDERED)} rendered, "
                   f"{summary.count(RenderStatus.CACHED)} up to date, {len(summary.failed)} failed "
                   f"({layout.render_dir(number)})")
    summary.raise_for_failures()


COMMANDS = [scene, render]
