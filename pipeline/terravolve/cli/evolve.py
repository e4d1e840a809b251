"""Commands that run whole generation steps: next (by hand) and evolve (the autopilot)."""

from __future__ import annotations

from pathlib import Path

import click

from terravolve.cli.options import (
    MeasureChoice,
    RenderRequest,
    echo_json,
    generation_files,
    guard_option,
    json_option,
    render_options,
    render_settings,
    root_option,
)
from terravolve.core.paths import MAX_GENERATION
from terravolve.score import DEFAULT_MEASURE


def _echo(quiet: bool):  # type: ignore[no-untyped-def]
    return (lambda _: None) if quiet else click.echo


@click.command()
@click.option("--generations", "-n", type=click.IntRange(0, MAX_GENERATION), required=True,
              help="How many generations the measure breeds before handing back.")
@click.option("--measure", type=MeasureChoice(), default=DEFAULT_MEASURE, show_default=True,
              help="The measure that ranks each generation.")
@click.option("--restart", is_flag=True, help="Forget an unfinished autopilot run and plan anew.")
@guard_option
@render_options
@json_option
@root_option
def evolve(generations: int, measure: str, restart: bool, guard: bool | None, render: RenderRequest, quiet: bool,
           as_json: bool,
           root: Path) -> None:
    """Let a measure rank and breed N generations, then hand back to you.

    From the latest generation: render, score, rank by the measure (your own
    ranks of that generation, if any, come first), breed; N times. Stops with the
    last generation rendered and scored, ready for you to rank. Interrupted, the
    same command resumes where it stopped, with the same result. Renders at the
    run's size and quality (genomes/run.toml); a generation you ranked is never
    re-rendered. The diversity guard is on unless --no-diversity-guard (or the run's
    diversity_guard = false) says otherwise.
    """
    from terravolve.core.paths import Layout
    from terravolve.run.autopilot import evolve as run_autopilot

    layout = Layout(root)
    settings = render_settings(root, render, same_as_run=True)
    before = set(layout.generations())
    plan = run_autopilot(layout, generations, measure, settings,
                         restart=restart, progress=not (quiet or as_json), echo=_echo(quiet or as_json), guard=guard)
    if as_json:
        made = [generation_files(layout, g) for g in layout.generations() if g not in before or g == plan.target]
        echo_json({"measure": measure, "target": plan.target, "generations": made})
    elif not quiet:
        click.echo(f"autopilot done: generation {plan.target} is rendered and scored in "
                   f"{layout.render_dir(plan.target)}; rank it, or evolve further")


@click.command("next")
@click.option("--measure", type=MeasureChoice(), default=None,
              help="Let this measure decide the genomes you did not rank "
                   "(default: you must rank some; gcf orders the rest as a hint).")
@guard_option
@render_options
@json_option
@root_option
def next_command(measure: str | None, guard: bool | None, render: RenderRequest, quiet: bool, as_json: bool,
                 root: Path) -> None:
    """Breed the next generation from your ranking of the latest, render and score it.

    Renders at the run's size and quality (genomes/run.toml); the generation you
    ranked is never re-rendered.
    """
    from terravolve.core.paths import Layout
    from terravolve.run.autopilot import next_generation

    layout = Layout(root)
    settings = render_settings(root, render, same_as_run=True)
    new = next_generation(layout, measure=measure, render=settings, guard=guard,
                          progress=not (quiet or as_json), echo=_echo(quiet or as_json))
    if as_json:
        echo_json(generation_files(layout, new))
    elif not quiet:
        click.echo(f"generation {new} is ready in {layout.render_dir(new)}")


COMMANDS = [evolve, next_command]
