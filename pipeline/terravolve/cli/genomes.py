"""Commands on genome files: init, show, validate."""

from __future__ import annotations

from pathlib import Path

import click

import json

from terravolve.cli.options import json_option, new_root_option, root_option, say


@click.command()
@click.option("--profile", default="experiment1", show_default=True,
              help="A profile name (genomes/profiles/NAME.toml) or the path of a profile file.")
@click.option("--population", type=click.IntRange(min=2), default=16, show_default=True,
              help="Genomes per generation.")
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of the random generation (default: a fresh one, recorded in run.toml).")
@click.option("--force", is_flag=True, help="Replace an existing generation 0.")
@new_root_option
def init(profile: str, population: int, seed: int | None, force: bool, root: Path) -> None:
    """Write a random generation 0 (genomes/gen-0000/) and the run's settings."""
    from terravolve.run import init_run

    layout, prof, settings = init_run(root, profile, population, seed, force)
    say(f"wrote {population} genomes of profile {prof.name} (seed {settings.seed}) "
               f"to {layout.generation_dir(0)}")


@click.command()
@click.argument("genome", type=click.Path(dir_okay=False, path_type=Path))
@json_option
def show(genome: Path, as_json: bool) -> None:
    """Print a genome's genes: name, code, value and range."""
    from terravolve.genome_xml import read_genome

    def format_value(v: float) -> str:
        return f"{v:.6g}"

    g = read_genome(genome)
    if as_json:
        click.echo(json.dumps(g.to_dict(), indent=2))
        return
    click.echo(f"{g.id}  generation {g.generation}  profile {g.profile}  origin {g.origin.kind}"
               + (f" of {' x '.join(g.origin.parents)}" if g.origin.parents else ""))
    click.echo(f"{'gene':<16} {'code':>4} {'value':>10}  range")
    for spec, code in zip(g.specs, g.codes):
        value = format_value(g.values[spec.name])
        span = "static" if spec.static else f"{format_value(spec.minimum)} .. {format_value(spec.maximum)}"
        unit = f" {spec.unit}" if spec.unit not in ("", "rgb") else ""
        click.echo(f"{spec.name:<16} {code:>4} {value:>10}  {span}{unit}")


@click.command()
@click.argument("paths", nargs=-1, type=click.Path(path_type=Path))
@json_option
@root_option
def validate(paths: tuple[Path, ...], as_json: bool, root: Path) -> None:
    """Check genome files or generation folders (default: every generation)."""
    from terravolve.errors import MultipleErrors
    from terravolve.paths import Layout
    from terravolve.validate import validate_paths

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


COMMANDS = [init, show, validate]
