"""Commands for render clusters: ``terravolve cluster slurm`` writes a job-array script."""

from __future__ import annotations

from pathlib import Path

import click

from terravolve.cli.options import (
    complete_generation,
    echo_json,
    json_option,
    no_sandbox_option,
    quality_option,
    root_option,
    say,
    size_option,
    timeout_option,
)


@click.group()
def cluster() -> None:
    """Render on a cluster whose nodes share the run folder.

    `terravolve cluster slurm GEN` writes a Slurm job-array script to submit with sbatch. For
    Dask (pip install 'terravolve[cluster]'), start a scheduler and workers (dask worker
    --nthreads 1 --resources povray=1) and give render, next or evolve --backend dask
    --scheduler-file FILE (or --scheduler ADDRESS).
    """

@cluster.command()
@click.argument("generation", required=False, metavar="[GEN]", shell_complete=complete_generation)
@click.option("--tasks", "-n", type=click.IntRange(min=1), default=None,
              help="Array tasks, one shard each (default: one per genome).")
@click.option("--concurrent", "-p", type=click.IntRange(min=1), default=None,
              help="At most this many tasks at once (--array=1-N%P).")
@click.option("--partition", default=None, help="Slurm partition.")
@click.option("--time", "time_limit", default=None, metavar="D-HH:MM:SS",
              help="Slurm time limit per task.")
@click.option("--mem", default=None, metavar="SIZE", help="Slurm memory per task, e.g. 1G.")
@size_option
@quality_option
@timeout_option
@no_sandbox_option
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Where to write the script (default: renders/gen-N/.work/render-array.sbatch).")
@json_option
@root_option
def slurm(generation: str | None, tasks: int | None, concurrent: int | None, partition: str | None,
          time_limit: str | None, mem: str | None, size: tuple[int, int] | None, quality: str | None,
          timeout: float | None, no_sandbox: bool, out: Path | None, as_json: bool, root: Path) -> None:
    """Write an sbatch job-array script that renders a generation (default: the latest).

    Each array task renders its shard (terravolve render --shard auto --jobs 1)
    in the shared run folder; submit it with sbatch, and again to render only
    what is missing. The nodes need bubblewrap for POV-Ray's sandbox, unless
    --no-sandbox (or TERRAVOLVE_NO_SANDBOX=1 at submission) says otherwise.
    """
    from terravolve.core.paths import Layout
    from terravolve.render.slurm import SlurmArray, write_sbatch_script
    from terravolve.run.settings import run_render_settings

    layout = Layout(root)
    number = layout.resolve_generation(generation)
    size, quality = run_render_settings(layout, size, quality)
    array = SlurmArray(number, tasks or len(layout.genome_ids(number)) or 1, concurrent, partition,
                       time_limit, mem, size, quality, timeout, sandbox=not no_sandbox)
    path = write_sbatch_script(layout, array, out)
    if as_json:
        echo_json({"generation": number, "tasks": array.tasks, "written": [str(path)]})
        return
    say(f"{path}: generation {number} in {array.tasks} array task(s); submit with: sbatch {path}")


COMMANDS = [cluster]
