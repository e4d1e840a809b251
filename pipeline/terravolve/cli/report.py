"""Commands that look back over a run: report (plot, contact sheets, gallery) and history."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from terravolve.cli.options import (
    LazyChoice,
    complete_id,
    globally_quiet,
    json_option,
    root_option,
    verbosity_options,
)


def _raw_measure_names() -> list[str]:
    from terravolve.score.measures import MEASURES

    return list(MEASURES)


F = TypeVar("F", bound=Callable[..., Any])


def with_verbosity(command: F) -> F:
    """Add the shared -v / -q options."""
    for option in reversed(verbosity_options):
        command = option(command)
    return command


@click.command()
@root_option
@click.option("--measure", "measures", multiple=True, type=LazyChoice(_raw_measure_names),
              help="A raw measure to plot (repeatable; default: those the run was scored by).")
@json_option
@with_verbosity
def report(root: Path, measures: tuple[str, ...], as_json: bool, verbose: int, quiet: bool) -> None:
    """Write renders/report/: fitness plot, contact sheets and a gallery page.

    fitness.png plots best, mean and worst of the measure per generation,
    marking generations ranked by a person; gen-NNNN.png shows a generation's
    pictures best first, labelled; index.html (open it in a browser) shows
    every generation, the lineage of the best, and how to rank. Only what
    changed is redrawn.
    """
    from terravolve.core.paths import Layout
    from terravolve.report.build import write_report

    layout = Layout(root)
    paths = write_report(layout, list(measures) or None)
    if as_json:
        click.echo(json.dumps({"folder": str(paths.folder), "gallery": str(paths.index),
                               "written": [str(p) for p in paths.written],
                               "up_to_date": [str(p) for p in paths.files if p not in paths.written]}, indent=2))
        return
    if quiet or globally_quiet():
        return
    click.echo(f"report: {paths.folder} ({len(paths.written)} of {len(paths.files)} files written, "
               "the rest up to date)")
    click.echo(f"  gallery        {paths.index}")
    click.echo(f"  fitness plot   {paths.fitness}")
    if paths.sheets:
        latest = max(paths.sheets)
        click.echo(f"  contact sheet  {paths.sheets[latest]} (generation {latest})")
    click.echo(f"  history        {paths.history}")
    if verbose:
        for _, sheet in sorted(paths.sheets.items()):
            mark = "written" if sheet in paths.written else "up to date"
            click.echo(f"    {sheet.name}  {mark}")
    click.echo(f"open {paths.index.resolve().as_uri()} in a browser")


@click.command()
@root_option
@json_option
def history(root: Path, as_json: bool) -> None:
    """Print the run history: per generation, best / mean / worst of the measure it was
    scored by, who ranked it, and how many pictures were rendered new (--json, and
    renders/report/history.tsv after `terravolve report`, hold every measure's).

    "new" is unknown ("?") where rendering left no renders/gen-N/renders.tsv.
    Then, for every generation you ranked, how far each measure agrees with
    your order (Kendall's tau, -1..1), and the taste model learned from your
    other rankings ("agreement" in --json; null where you ranked nothing).
    """
    from terravolve.core.errors import LayoutError, TerravolveError
    from terravolve.core.paths import Layout
    from terravolve.rank.taste import agreement, format_agreement
    from terravolve.report.history import format_history_table, run_history

    layout = Layout(root)
    stats = run_history(layout)
    if not stats:
        raise LayoutError("no generation yet (run `terravolve init` first)", layout.genomes_dir)
    try:
        agreed = {a.generation: a for a in agreement(layout)}
    except TerravolveError:  # e.g. a ranking that contradicts itself: `rank` says what; the table stands
        agreed = {}
    if as_json:
        click.echo(json.dumps([{**s.to_dict(), "agreement": agreed[s.generation].to_dict()
                                if s.generation in agreed else None} for s in stats], indent=2))
    else:
        click.echo(format_history_table(stats), nl=False)
        if agreed:
            click.echo(format_agreement(list(agreed.values())))


@click.command()
@click.argument("gid", metavar="ID", shell_complete=complete_id)
@click.option("--descendants", is_flag=True, help="The genome's descendants instead of its ancestors.")
@click.option("--svg", "svg", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also draw the tree as an SVG file (each node the picture's thumbnail, linked to it).")
@root_option
@json_option
def lineage(gid: str, descendants: bool, svg: Path | None, root: Path, as_json: bool) -> None:
    """Print the family tree of genome ID: its ancestors (parents, the crossover's cut, the genes
    mutated, back to generation 0), or with --descendants every genome bred from it.

    Read from the genomes' recorded origins. In an ancestry the first parent is A (the genome
    keeps its bits outside the crossover's cut), the second B.
    """
    import os

    from terravolve.core import atomic
    from terravolve.core.paths import Layout, parse_genome_id
    from terravolve.report.lineage import ancestry, family_dict, format_tree, lineage_svg
    from terravolve.report.lineage import descendants as descent

    layout = Layout(root)
    family = descent(layout, gid) if descendants else ancestry(layout, gid)
    if svg is not None:
        folder = svg.resolve().parent
        pictures: dict[str, Path] = {}
        for number in {parse_genome_id(g)[0] for g in family.steps}:
            pictures.update(layout.pictures_by_id(number))

        def address(g: str) -> str:
            found = pictures.get(g)
            return "" if found is None else os.path.relpath(found.resolve(), folder)

        atomic.write_text(svg, lineage_svg(family, link=address, image=lambda g: address(g) or None,
                                           has_picture=lambda g: g in pictures))
    if as_json:
        click.echo(json.dumps(family_dict(family), indent=2))
    else:
        click.echo(format_tree(family), nl=False)
    if svg is not None and not (as_json or globally_quiet()):
        click.echo(f"wrote {svg}", err=True)


COMMANDS = [report, history, lineage]
