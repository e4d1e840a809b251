"""Commands of the ranking: rank."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import complete_id, json_option, order_measure_option, root_option, say


def _split_generation(args: tuple[str, ...]) -> tuple[str | None, list[str]]:
    """``[GEN] [ID...]``: the first argument is a generation unless it names a genome; ids may
    be given as picture names (``1-g0003-07.png``, as a file manager completes them)."""
    from terravolve.core.errors import RankingError
    from terravolve.core.paths import id_of_picture_name

    gen_text = None
    if args and id_of_picture_name(args[0]) is None:
        gen_text, args = args[0], args[1:]
    ids = []
    for arg in args:
        gid = id_of_picture_name(arg)
        if gid is None:
            raise RankingError(f"{arg!r} is not a genome id or picture name (like g0003-07)")
        ids.append(gid)
    return gen_text, ids

def _format_score(score: float | None) -> str:
    return "" if score is None else f"{score:.6g}"

@click.command()
@click.argument("args", nargs=-1, metavar="[GEN] [ID...]", shell_complete=complete_id)
@order_measure_option
@json_option
@root_option
def rank(args: tuple[str, ...], measure: str | None, as_json: bool, root: Path) -> None:
    """Show a generation's effective ranking, or rank it by listing ids best first.

    With ids (or picture names: 1-g0003-07.png), writes renders/gen-N/ranking.txt
    (the generation defaults to the ids'). Without, prints rank, id, who decided the place (user, a measure or
    id order) and the measure's score. GEN defaults to the latest generation.
    """
    from terravolve.core.errors import RankingError
    from terravolve.core.paths import Layout, parse_genome_id
    from terravolve.rank.ranking import generation_ranking, write_person_ranking
    from terravolve.rank.taste import taste_learner

    layout = Layout(root)
    gen_text, ids = _split_generation(args)
    if ids:
        generations = {parse_genome_id(gid)[0] for gid in ids}
        generation = layout.resolve_generation(gen_text) if gen_text is not None else min(generations)
        if generations != {generation}:
            raise RankingError(f"ids of generation(s) {', '.join(map(str, sorted(generations)))} "
                               f"cannot rank generation {generation}")
        if generation not in layout.generations():
            raise RankingError(f"{ids[0]} names generation {generation}, which this run does not have",
                               layout.genomes_dir)
        write_person_ranking(layout, generation, ids, measure, learner=taste_learner(layout, generation))
        if as_json:
            click.echo(json.dumps({"generation": generation, "file": str(layout.person_ranking_file(generation)),
                                   "ranked": ids}, indent=2))
        else:
            say(f"wrote {layout.person_ranking_file(generation)} ({len(ids)} ranked)")
        return
    generation = layout.resolve_generation(gen_text)
    ranking = generation_ranking(layout, generation, measure, learner=taste_learner(layout, generation))
    if as_json:
        click.echo(json.dumps(ranking.to_dict(), indent=2))
        return
    click.echo(f"{'rank':>4}  {'id':<10}  {'decided by':<10}  score")
    for entry in ranking.entries:
        click.echo(f"{entry.rank:>4}  {entry.id:<10}  {entry.decided_by:<10}  {_format_score(entry.score)}")


COMMANDS = [rank]
