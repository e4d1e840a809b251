"""The person's steering levers: children of one genome, a chosen pair, a one-gene sweep, gene locks."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from terravolve.cli.options import complete_id, echo_json, json_option, root_option, say

# Kept here so --help needs no numpy; a test checks they match ga.steering's.
if TYPE_CHECKING:
    from terravolve.run.steering import Steered

DEFAULT_COUNT = 8
DEFAULT_STRENGTH = 0.1
DEFAULT_MIX = 0.5
DEFAULT_STEPS = 8

count_option = click.option("--count", type=click.IntRange(1, 256), default=DEFAULT_COUNT, show_default=True,
                            help="How many genomes the new generation holds.")
seed_option = click.option("--seed", type=click.IntRange(min=0), default=None,
                           help="Seed of every random choice (default: derived from the run's seed and the "
                                "new generation; recorded in the origins).")


def _written(layout_root: Path, made: Steered, what: str, as_json: bool) -> None:
    """Say what a lever wrote: a line, or with --json the new generation, its seed and its files."""
    from terravolve.core.paths import Layout

    layout = Layout(layout_root)
    if as_json:
        echo_json({"generation": made.generation, "seed": made.seed, "what": what,
                   "written": [str(layout.genome_file(g.id)) for g in made.genomes]})
        return
    say(f"wrote {len(made.genomes)} genomes ({what}) to {layout.generation_dir(made.generation)}; "
        "render and rank them as any generation (terravolve render, score)")


@click.command()
@click.argument("name", metavar="ID", shell_complete=complete_id)
@count_option
@click.option("--strength", type=click.FloatRange(0.0, 1.0, min_open=True), default=DEFAULT_STRENGTH,
              show_default=True,
              help="How far values move: each gene by a normal step of STRENGTH x 128 codes "
                   "(0.1: about 5%% of its range; 1: about half).")
@seed_option
@json_option
@root_option
def children(name: str, count: int, strength: float, seed: int | None, as_json: bool, root: Path) -> None:
    """More like this: a new generation of children of one genome (any generation of the run),
    by mutation only; locked genes stay as they are."""
    from terravolve.core.paths import Layout
    from terravolve.run.steering import more_like

    made = more_like(Layout(root), name, count=count, strength=strength, seed=seed)
    _written(root, made, f"children of {made.genomes[0].origin.parents[0]}, strength {strength:g}, seed {made.seed}",
             as_json)


@click.command()
@click.argument("first", metavar="A", shell_complete=complete_id)
@click.argument("second", metavar="B", shell_complete=complete_id)
@count_option
@click.option("--mix", type=click.FloatRange(0.0, 1.0), default=DEFAULT_MIX, show_default=True,
              help="Each gene's probability of coming from B (0: all A, 1: all B).")
@click.option("--mutation-rate", type=click.FloatRange(0.0, 1.0), default=None,
              help="Per-bit flip probability after the crossover (default: one flip per child on average).")
@seed_option
@json_option
@root_option
def cross(first: str, second: str, count: int, mix: float, mutation_rate: float | None, seed: int | None,
          as_json: bool, root: Path) -> None:
    """Breed a chosen pair: a new generation of children of A and B (whole genes from B with
    probability --mix, the rest from A), then the usual mutation."""
    from terravolve.core.paths import Layout
    from terravolve.run.steering import cross_chosen

    made = cross_chosen(Layout(root), first, second, count=count, mix=mix, mutation_rate=mutation_rate, seed=seed)
    a, b = made.genomes[0].origin.parents
    _written(root, made, f"children of {a} x {b}, mix {mix:g}, seed {made.seed}", as_json)


@click.command()
@click.argument("name", metavar="ID", shell_complete=complete_id)
@click.argument("gene")
@click.option("--steps", type=click.IntRange(2, 256), default=DEFAULT_STEPS, show_default=True,
              help="How many evenly spaced codes, 0 to 255.")
@json_option
@root_option
def sweep(name: str, gene: str, steps: int, as_json: bool, root: Path) -> None:
    """One genome varied along one gene: a new generation of STEPS genomes, the gene's code
    evenly spaced from 0 to 255, in order (one row; rank the one you pick first, then breed on)."""
    from terravolve.core.paths import Layout
    from terravolve.run.steering import sweep_gene

    made = sweep_gene(Layout(root), name, gene, steps=steps)
    _written(root, made, f"{made.genomes[0].origin.parents[0]} swept along {gene}", as_json)


@click.command()
@click.argument("name", metavar="ID", shell_complete=complete_id)
@json_option
@root_option
def pick(name: str, as_json: bool, root: Path) -> None:
    """Pick one genome of a generation (a sweep's row, say): rank it first there and breed the
    next generation keeping it (one elite at least); the rest are bred as `breed` breeds."""
    from terravolve.core.paths import Layout
    from terravolve.run.steering import pick as pick_genome

    made = pick_genome(Layout(root), name)
    _written(root, made, f"{made.genomes[0].origin.parents[0]} kept, seed {made.seed}", as_json)


def _say_locks(locked: tuple[str, ...], locks_file: Path, as_json: bool) -> None:
    if as_json:
        echo_json({"locked": list(locked), "written": [str(locks_file)]})
    else:
        say("locked: " + (" ".join(locked) if locked else "none"))


@click.command()
@click.argument("genes", nargs=-1, metavar="[GENE...]")
@json_option
@root_option
def lock(genes: tuple[str, ...], as_json: bool, root: Path) -> None:
    """Lock genes (genomes/locks.toml): every breeding of the run copies them unchanged (breed,
    next, evolve, children, cross). Without GENE: list the locked genes."""
    from terravolve.core.paths import Layout
    from terravolve.run.locks import lock as lock_genes
    from terravolve.run.locks import read_locks

    layout = Layout(root)
    if not genes:
        locked = read_locks(layout)
        if as_json:
            echo_json({"locked": list(locked)})
        else:
            click.echo("\n".join(locked) + "\n" if locked else "", nl=False)
        return
    _say_locks(lock_genes(layout, genes), layout.locks_file, as_json)


@click.command()
@click.argument("genes", nargs=-1, required=True, metavar="GENE...")
@json_option
@root_option
def unlock(genes: tuple[str, ...], as_json: bool, root: Path) -> None:
    """Unlock genes locked with `terravolve lock`."""
    from terravolve.core.paths import Layout
    from terravolve.run.locks import unlock as unlock_genes

    layout = Layout(root)
    _say_locks(unlock_genes(layout, genes), layout.locks_file, as_json)


COMMANDS = [children, cross, sweep, pick, lock, unlock]
