"""Commands on a run: init, branch."""

from __future__ import annotations

from pathlib import Path

import click

from terravolve.cli.options import (
    complete_id,
    complete_profile,
    echo_json,
    generation_files,
    json_option,
    new_root_option,
    quality_option,
    root_option,
    say,
    size_option,
)
from terravolve.run import MAX_SEED

mutation_rate_option = click.option(
    "--mutation-rate", type=click.FloatRange(0.0, 1.0), default=None,
    help="Per-bit flip probability of the children bred from the chosen genomes "
         "(default: one flip per child on average).")


@click.command()
@click.option("--profile", default=None, shell_complete=complete_profile,
              help="A profile name (genomes/profiles/NAME.toml) or the path of a profile file  "
                   "[default: landscape; with --from, the one the genomes name].")
@click.option("--population", type=click.IntRange(min=2), default=None,
              help="Genomes per generation  [default: 16, or as many as --from names if more].")
@click.option("--seed", type=click.IntRange(0, MAX_SEED), default=None,
              help="Seed of the random generation (default: a fresh one, recorded in run.toml).")
@click.option("--from", "sources", multiple=True, metavar="GENOME.xml",
              type=click.Path(dir_okay=True, path_type=Path),
              help="Start from this genome file (of any run, or written by hand; repeat it, best first): "
                   "generation 0 holds copies of them and children bred from them.")
@click.option("--from-code", "codes", multiple=True, metavar="CODE",
              help="Start from the genome of this share code (`terravolve show` prints one: tv-…; repeat it), "
                   "as from a file.")
@mutation_rate_option
@click.option("--force", is_flag=True, help="Replace an existing generation 0.")
@json_option
@new_root_option
def init(profile: str | None, population: int | None, seed: int | None, sources: tuple[Path, ...],
         codes: tuple[str, ...], mutation_rate: float | None, force: bool, as_json: bool, root: Path) -> None:
    """Write generation 0 (genomes/gen-0000/) and the run's settings: random, or from
    genome files (--from) or share codes (--from-code)."""
    if not sources and not codes:
        from terravolve.run.settings import DEFAULT_POPULATION, DEFAULT_PROFILE, init_run

        if mutation_rate is not None:
            raise click.UsageError("--mutation-rate needs --from (a random generation has no parents)")
        count = DEFAULT_POPULATION if population is None else population
        layout, prof, settings = init_run(root, profile or DEFAULT_PROFILE, count, seed, force=force)
        if as_json:
            echo_json({"settings": str(layout.settings_file), "profile": prof.name, "seed": settings.seed,
                       **generation_files(layout, 0)})
            return
        say(f"wrote {count} genomes of profile {prof.name} (seed {settings.seed}) "
            f"to {layout.generation_dir(0)}")
        return
    from terravolve.run.branch import init_from

    made = init_from(root, sources, profile_name=profile, population=population, seed=seed,
                     mutation_rate=mutation_rate, force=force, codes=codes)
    if as_json:
        echo_json({"settings": str(made.layout.settings_file), "profile": made.settings.profile,
                   "seed": made.settings.seed, "chosen": made.chosen, **generation_files(made.layout, 0)})
        return
    say(f"wrote {len(made.genomes)} genomes of profile {made.settings.profile} to "
        f"{made.layout.generation_dir(0)}: {made.chosen} from the given {'codes' if not sources else 'files'}, "
        f"{len(made.genomes) - made.chosen} bred from them (seed {made.settings.seed})")


@click.command()
@click.argument("names", nargs=-1, metavar="ID...", shell_complete=complete_id)
@click.option("--to", "target", required=True, metavar="NEW_RUN",
              type=click.Path(file_okay=True, path_type=Path),
              help="The new run's folder (missing or empty, outside this run).")
@click.option("--population", type=click.IntRange(min=2), default=None,
              help="Genomes per generation of the new run  [default: this run's].")
@click.option("--seed", type=click.IntRange(0, MAX_SEED), default=None,
              help="Seed of the new run (default: a fresh one, recorded in its run.toml).")
@click.option("--code", "codes", multiple=True, metavar="CODE",
              help="Start from the genome of this share code too (of this run's profile; repeat it).")
@mutation_rate_option
@json_option
@root_option
def branch(names: tuple[str, ...], target: Path, population: int | None, seed: int | None,
           codes: tuple[str, ...], mutation_rate: float | None, as_json: bool, root: Path) -> None:
    """Start a new run from genomes of any generation of this one (ids, or picture names
    like 1-g0003-07.png; best first).

    Its generation 0 holds copies of them (each naming the genome and run it
    came from) and children bred from them as `breed` breeds; render, rank and
    `next` it as any run. Its render size and quality are this run's.
    """
    from terravolve.core.errors import LayoutError, UsageError
    from terravolve.core.paths import Layout
    from terravolve.run.branch import branch_run, check_new_run_folder

    if not names and not codes:
        raise click.UsageError("name at least one genome (ID...) or share code (--code)")
    layout = Layout(root)
    try:
        check_new_run_folder(target, layout)
    except LayoutError as exc:  # the folder asked for cannot be one: a usage error (exit 2)
        raise UsageError(f"--to {exc.path}: {exc.message}") from None
    made = branch_run(layout, names, target, population=population, seed=seed, mutation_rate=mutation_rate,
                      codes=codes)
    if as_json:
        echo_json({"run": str(made.layout.root), "settings": str(made.layout.settings_file),
                   "seed": made.settings.seed, "chosen": made.chosen, **generation_files(made.layout, 0)})
        return
    say(f"branched {len(made.genomes)} genomes into {made.layout.generation_dir(0)}: "
        f"{made.chosen} chosen, {len(made.genomes) - made.chosen} bred from them "
        f"(seed {made.settings.seed})")


@click.command()
@size_option
@quality_option
@json_option
@root_option
def settings(size: tuple[int, int] | None, quality: str | None, as_json: bool, root: Path) -> None:
    """Show the run's settings (genomes/run.toml), or change the size and quality every later
    render uses (render, next, evolve, the studio).

    A change that would render again a generation you ranked (the latest, its pictures at
    other settings) is refused (exit 3): breed it first. `terravolve render` then renders
    the latest generation at the new settings.
    """
    from terravolve.core.paths import Layout
    from terravolve.render.settings import format_size
    from terravolve.run.autopilot import change_render_settings
    from terravolve.run.settings import read_settings, run_render_settings

    layout = Layout(root)
    changed = change_render_settings(layout, size, quality) if size or quality else False
    run = read_settings(layout)
    shown_size, shown_quality = run_render_settings(layout, None, None)
    if as_json:
        echo_json({"settings": str(layout.settings_file), "changed": changed, "written": [str(layout.settings_file)]
                   if changed else [], "profile": run.profile, "seed": run.seed, "population": run.population,
                   "size": format_size(shown_size), "quality": shown_quality})
        return
    if changed:
        say(f"wrote {layout.settings_file}: renders at {format_size(shown_size)} {shown_quality} from now on")
        return
    recorded = "" if run.size and run.quality else " (none recorded yet: the first render's)"
    click.echo(f"profile     {run.profile}\nseed        {run.seed}\npopulation  {run.population}\n"
               f"size        {format_size(shown_size)}\nquality     {shown_quality}{recorded}")


COMMANDS = [init, branch, settings]
