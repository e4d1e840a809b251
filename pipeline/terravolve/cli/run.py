"""Commands on a run: init."""

from __future__ import annotations

from pathlib import Path

import click


from terravolve.cli.options import new_root_option, say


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


COMMANDS = [init]
