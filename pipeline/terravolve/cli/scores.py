"""Commands of a generation's scores: score."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import complete_generation, json_option, measure_option, root_option, say

#: How many of the best a score summary names (the paper's hint shows three).
SHOWN_BEST = 3

@click.command()
@click.argument("generation", required=False, shell_complete=complete_generation)
@measure_option
@click.option("--jobs", type=click.IntRange(min=1), default=None,
              help="Pictures measured at once (default: one per core; serial for few pictures).")
@json_option
@root_option
def score(generation: str | None, measure: str, jobs: int | None, as_json: bool, root: Path) -> None:
    """Score a generation's pictures into renders/gen-N/scores.tsv.

    GENERATION is a number or gen-NNNN (default: the latest). Only pictures
    that changed since the last score are measured again.
    """
    from terravolve.core.paths import Layout
    from terravolve.rank.taste import taste_learner
    from terravolve.score.scores import score_generation

    layout = Layout(root)
    number = layout.resolve_generation(generation)
    table = score_generation(layout, number, measure, jobs=jobs, learner=taste_learner(layout, number))
    if as_json:
        click.echo(json.dumps({"file": str(layout.scores_file(number)), **table.to_dict()}, indent=2))
        return
    reused = len(table.ids) - len(table.computed)
    say(f"scored {len(table.ids)} pictures by {measure} ({len(table.computed)} measured, "
               f"{reused} unchanged): {layout.scores_file(number)}")
    for gid in table.ranked_ids()[:SHOWN_BEST]:
        say(f"  {table.rank_of(gid)}  {gid}  {table.total_of(gid):.6f}")


COMMANDS = [score]
