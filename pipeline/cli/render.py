"""Commands that make pictures: scene (genomes → POV-Ray scenes) and render (scenes → PNGs)."""

from __future__ import annotations

from pathlib import Path

import click

from .options import root_option

QUALITY_NAMES = ("draft", "final")  # pipeline.scene.QUALITIES; kept here so --help stays instant
BACKEND_NAMES = ("loky", "serial")  # pipeline.backends.BACKENDS (a test checks they agree)


def parse_size(text: str) -> tuple[int, int]:
    """``320x240`` → (320, 240)."""
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit() or int(width) < 1 or int(height) < 1:
        raise click.BadParameter(f"{text!r} is not a size like 320x240")
    return int(width), int(height)


@click.command()
@click.argument("targets", nargs=-1, type=click.Path(path_type=Path), metavar="[GEN | GENOME.xml...]")
@click.option("--quality", type=click.Choice(QUALITY_NAMES), default="draft", show_default=True,
              help="Sampling the scenes are written for.")
@root_option
def scene(targets: tuple[Path, ...], quality: str, root: Path) -> None:
    """Write POV-Ray scenes renders/gen-N/<id>.pov (default: the latest generation)."""
    from ..genome_xml import read_genome
    from ..paths import Layout
    from ..scene import write_scenes

    layout = Layout(root)
    files = [t for t in targets if t.suffix == ".xml"]
    if files and len(files) != len(targets):
        raise click.UsageError("give either one generation or genome files, not both")
    if len(targets) > 1 and not files:
        raise click.UsageError("give one generation at most")
    if files:
        paths = write_scenes(layout, [read_genome(f) for f in files], quality)
    else:
        generation = layout.resolve_generation(str(targets[0]) if targets else None)
        paths = write_scenes(layout, generation, quality)
    folders = ", ".join(sorted({str(p.parent) for p in paths}))
    click.echo(f"{len(paths)} scene(s) in {folders}")


@click.command()
@click.argument("generation", required=False, metavar="[GEN]")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="POV-Rays at once, one thread each (default: one per core, plus one).")
@click.option("--size", default="320x240", show_default=True, help="Picture size, WIDTHxHEIGHT.")
@click.option("--quality", type=click.Choice(QUALITY_NAMES), default="draft", show_default=True,
              help="draft for evolving (fast), final for pictures to keep (anti-aliased).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Seconds one picture may take before POV-Ray is killed (default: no limit).")
@click.option("--backend", type=click.Choice(BACKEND_NAMES), default="loky", show_default=True,
              help="How the renders run in parallel.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary; errors only.")
@root_option
def render(generation: str | None, jobs: int | None, size: str, quality: str, timeout: float | None,
           backend: str, quiet: bool, root: Path) -> None:
    """Render every genome of a generation to renders/gen-N/<id>.png (default: the latest).

    Pictures that are up to date are skipped; identical scenes render once. A
    failed or timed-out render is reported by id after all others are tried
    (exit code 4); run the command again to render only what is missing.
    """
    from ..paths import Layout
    from ..render import render_generation

    layout = Layout(root)
    number = layout.resolve_generation(generation)
    summary = render_generation(layout, number, jobs=jobs, size=parse_size(size), quality=quality,
                                timeout=timeout, backend=backend, progress=not quiet)
    if not quiet:
        click.echo(f"generation {number}: {summary.count('done')} rendered, "
                   f"{summary.count('skipped')} up to date, {len(summary.failed)} failed "
                   f"({layout.render_dir(number)})")
    summary.raise_for_failures()


COMMANDS = [scene, render]
