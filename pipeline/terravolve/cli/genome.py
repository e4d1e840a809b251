"""Commands on genome files: show, validate."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import json_option, root_option, say


@click.command()
@click.argument("genome", type=click.Path(dir_okay=False, path_type=Path))
@json_option
@root_option
def show(genome: Path, as_json: bool, root: Path) -> None:
    """Print a genome's genes: name, code, value and range.

    GENOME is a genome file, or the id of one of the run's genomes (g0007-04).
    """
    from terravolve.core.paths import Layout, is_genome_id
    from terravolve.model.genes import display_value as format_value
    from terravolve.model.genes import step_value
    from terravolve.model.genome_xml import read_genome
    from terravolve.model.sharecode import share_code_or_none

    if not genome.exists() and genome.parent == Path() and is_genome_id(genome.name):
        genome = Layout(root).genome_file(genome.name)
    g = read_genome(genome)
    shared = share_code_or_none(g)
    if as_json:
        click.echo(json.dumps({**g.to_dict(), "share_code": shared}, indent=2))
        return
    branched = g.origin.branched_from()
    click.echo(f"{g.id}  generation {g.generation}  profile {g.profile}  origin {g.origin.kind}"
               + (f" from {branched}" if branched else
                  f" of {' x '.join(g.origin.parents)}" if g.origin.parents else ""))
    click.echo(f"code  {shared}" if shared else f"code  none (profile {g.profile} is not a shipped one)")
    width = max(len(name) for name in ("gene", *g.gene_names))
    click.echo(f"{'gene':<{width}} {'code':>4} {'value':>10}  range")
    for spec, code in zip(g.specs, g.codes, strict=True):
        value = step_value(g.values[spec.name], spec)
        span = "static" if spec.static else f"{format_value(spec.minimum)} .. {format_value(spec.maximum)}"
        unit = f" {spec.unit}" if spec.unit not in ("", "rgb") else ""
        click.echo(f"{spec.name:<{width}} {code:>4} {value:>10}  {span}{unit}")
    if g.hsl_colours:  # the sRGB colours the HSL genes decode to (what the scene uses)
        shown = "  ".join("{} #{:02x}{:02x}{:02x}".format(m, *(round(c) for c in g.colour(m)))
                          for m in g.hsl_colours)
        click.echo(f"colours  {shown}")

@click.command()
@click.argument("paths", nargs=-1, type=click.Path(path_type=Path))
@json_option
@root_option
def validate(paths: tuple[Path, ...], as_json: bool, root: Path) -> None:
    """Check genome files or generation folders (default: every generation)."""
    from terravolve.core.errors import MultipleErrors
    from terravolve.core.paths import Layout
    from terravolve.model.validate import validate_paths

    targets = list(paths) or [Layout(root).generation_dir(g) for g in Layout(root).generations()]
    if not targets:
        raise click.UsageError("nothing to validate: give genome files or folders")
    genomes, problems = validate_paths(targets)
    if as_json:  # then the exit code and the error lines as without --json
        click.echo(json.dumps({"valid": [g.id for g in genomes],
                               "problems": [{"path": None if p.path is None else str(p.path),
                                             "message": p.message} for p in problems]}, indent=2))
    if problems:
        raise MultipleErrors(problems)
    if not as_json:
        say(f"{len(genomes)} genome(s) valid")


COMMANDS = [show, validate]
