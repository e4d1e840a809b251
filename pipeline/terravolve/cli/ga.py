"""Commands of the genetic algorithm: select, crossover, mutate, breed."""

from __future__ import annotations

from pathlib import Path

import click

from terravolve.cli.options import (
    complete_generation,
    echo_json,
    generation_files,
    guard_option,
    json_option,
    order_measure_option,
    root_option,
    say,
)

# Kept here so the choices need no import of numpy at start-up; a test checks they
# match crossover.CROSSOVERS.
CROSSOVER_KINDS = ("per-gene", "single-point", "uniform")

pressure_option = click.option(
    "--pressure", type=click.FloatRange(1.0, 2.0), default=None,
    help="Selection pressure of the rank-based wheel, 1 (fair) to 2 (default: 1.8).")

seed_option = click.option("--seed", type=click.IntRange(min=0), default=None,
                           help="Seed of every random choice (default: derived from the run's seed).")

@click.command()
@click.argument("generation", required=False, metavar="[GEN]", shell_complete=complete_generation)
@click.option("--pairs", type=click.IntRange(min=1), default=None,
              help="How many pairs (default: as many as breed needs).")
@click.option("--elite", type=click.IntRange(min=0), default=None,
              help="Elites breed would keep, for the default --pairs (default: the run's, else 1).")
@seed_option
@pressure_option
@order_measure_option
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the pairs to this file instead of printing them.")
@root_option
def select(generation: str | None, pairs: int | None, elite: int | None, seed: int | None,
           pressure: float | None, measure: str | None, out: Path | None, root: Path) -> None:
    """Draw parent pairs from the rank-based roulette wheel: one pair a line, two ids.

    With the default seed and --pairs, these are the pairs `terravolve breed` draws.
    """
    from terravolve.core import atomic
    from terravolve.core.paths import Layout
    from terravolve.run.breeding import select_parents

    layout = Layout(root)
    number = layout.resolve_generation(generation)
    chosen = select_parents(layout, number, pairs=pairs, elite=elite, seed=seed, pressure=pressure,
                            measure=measure)
    text = "".join(f"{a}\t{b}\n" for a, b in chosen)
    if out is None:
        click.echo(text, nl=False)
    else:
        atomic.write_text(out, text)
        say(f"wrote {len(chosen)} pairs to {out}")

children_ids_option = click.option(
    "--ids", default=None, metavar="ID,ID",
    help="The children's ids (default: the next free ones of their generation in DIR).")

out_option = click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path),
                          metavar="DIR", help="The folder to write to.")

force_option = click.option("--force", is_flag=True, help="Replace existing output files.")

@click.command()
@click.argument("first", type=click.Path(dir_okay=False, path_type=Path), metavar="A.xml")
@click.argument("second", type=click.Path(dir_okay=False, path_type=Path), metavar="B.xml")
@out_option
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of the cut points (default: a fresh one, recorded in the children).")
@click.option("--kind", type=click.Choice(CROSSOVER_KINDS), default="per-gene", show_default=True,
              help="Cut points per gene (the paper's), one over the chromosome, or per bit.")
@click.option("--rate", type=click.FloatRange(0.0, 1.0), default=1.0, show_default=True,
              help="Probability of crossing at all (else the children are copies).")
@children_ids_option
@force_option
@json_option
def crossover(first: Path, second: Path, out: Path, seed: int | None, kind: str, rate: float,
              ids: str | None, force: bool, as_json: bool) -> None:
    """Cross two genome files into two children written to DIR.

    The children belong to the generation after the later parent's.
    """
    from terravolve.run.breeding import cross_files

    pair = None
    if ids is not None:
        parts = [p.strip() for p in ids.split(",")]
        if len(parts) != 2:
            raise click.BadParameter("give two ids separated by a comma", param_hint="--ids")
        pair = (parts[0], parts[1])
    written = cross_files(first, second, out, seed=seed, kind=kind, rate=rate, ids=pair, force=force)
    if as_json:
        echo_json({"written": [str(path) for path in written]})
        return
    for path in written:
        say(f"wrote {path}")

@click.command()
@click.argument("source", type=click.Path(dir_okay=False, path_type=Path), metavar="X.xml")
@out_option
@click.option("--seed", type=click.IntRange(min=0), default=None,
              help="Seed of the flips (default: a fresh one, recorded in the genome).")
@click.option("--rate", type=click.FloatRange(0.0, 1.0), default=None,
              help="Per-bit flip probability (default: one flip per genome on average).")
@click.option("--id", "gid", default=None, metavar="ID",
              help="The mutated genome's id (default: the input's).")
@force_option
@json_option
def mutate(source: Path, out: Path, seed: int | None, rate: float | None, gid: str | None,
           force: bool, as_json: bool) -> None:
    """Flip random bits of a genome file's evolved genes; write it to DIR."""
    from terravolve.run.breeding import mutate_file

    written = mutate_file(source, out, seed=seed, rate=rate, gid=gid, force=force)
    if as_json:
        echo_json({"written": [str(written)]})
        return
    say(f"wrote {written}")

@click.command()
@click.argument("generation", required=False, metavar="[GEN]", shell_complete=complete_generation)
@click.option("--elite", type=click.IntRange(min=0), default=None,
              help="Copy the K best unchanged (default: the run's setting, else 1).")
@seed_option
@click.option("--force", is_flag=True, help="Replace an existing next generation.")
@order_measure_option
@click.option("--kind", type=click.Choice(CROSSOVER_KINDS), default="per-gene", show_default=True,
              help="Crossover kind.")
@click.option("--crossover-rate", type=click.FloatRange(0.0, 1.0), default=1.0, show_default=True,
              help="Probability a pair is crossed at all.")
@click.option("--mutation-rate", type=click.FloatRange(0.0, 1.0), default=None,
              help="Per-bit flip probability (default: one flip per child on average).")
@pressure_option
@guard_option
@json_option
@root_option
def breed(generation: str | None, elite: int | None, seed: int | None, force: bool,
          measure: str | None, kind: str, crossover_rate: float, mutation_rate: float | None,
          pressure: float | None, guard: bool | None, as_json: bool, root: Path) -> None:
    """Breed generation GEN+1 from GEN's effective ranking (GEN: the latest).

    The person's ranked pictures come first, then the measure's order from
    scores.tsv, then id order. Records the ranking used in renders/gen-N/ranking.tsv.
    """
    from terravolve.core.paths import Layout
    from terravolve.ga.diversity import is_immigrant
    from terravolve.run.autopilot import breed_next
    from terravolve.run.breeding import resolve_breed_settings

    layout = Layout(root)
    number = layout.resolve_generation(generation)
    settings = resolve_breed_settings(layout, number, seed=seed, elite=elite, pressure=pressure,
                                      crossover_kind=kind, crossover_rate=crossover_rate,
                                      mutation_rate=mutation_rate, guard=guard)
    bred = breed_next(layout, number, measure=measure, settings=settings, force=force)
    users = len(bred.ranking.person_ranked)
    if as_json:
        echo_json({"from": number, "decided_by": str(bred.ranking.decider), "seed": bred.settings.seed,
                   **generation_files(layout, number + 1)})
        return
    say(f"bred {len(bred.genomes)} genomes ({bred.settings.elite} elite) into "
        f"{layout.generation_dir(number + 1)} from generation {number} ranked by "
        f"{bred.ranking.decider}{f' ({users} by the person)' if users else ''}; seed {bred.settings.seed}")
    immigrants = [g.id for g in bred.genomes if is_immigrant(g)]
    if immigrants:
        say(f"diversity guard: {len(immigrants)} near-duplicates replaced by random immigrants "
            f"({', '.join(immigrants)})")


COMMANDS = [select, crossover, mutate, breed]
