"""Slurm job-array scripts: one ``sbatch`` file renders a generation, one shard per array task.

Every task runs ``terravolve render GEN --shard auto --jobs 1`` on the shared run
folder (absolute paths, the terravolve of this installation), so the shards of
:mod:`terravolve.render.shard` split the work and a resubmitted array renders only
what is missing.
"""

from __future__ import annotations

import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import LayoutError, SettingsError, shown
from terravolve.core.paths import Layout
from terravolve.render.settings import DEFAULT_QUALITY, DEFAULT_SIZE


@dataclass(frozen=True)
class SlurmArray:
    """What the job array asks Slurm for, and how each task renders."""

    generation: int
    tasks: int
    concurrent: int | None = None
    partition: str | None = None
    time: str | None = None
    mem: str | None = None
    size: tuple[int, int] = DEFAULT_SIZE
    quality: str = DEFAULT_QUALITY
    timeout: float | None = None
    #: POV-Ray runs inside the bubblewrap sandbox on the nodes (False: the tasks render with --no-sandbox).
    sandbox: bool = True

    def __post_init__(self) -> None:
        if self.tasks < 1:
            raise LayoutError(f"a job array needs at least one task, not {self.tasks}")
        if self.concurrent is not None and self.concurrent < 1:
            raise LayoutError(f"--concurrent must be at least 1, not {self.concurrent}")


def terravolve_executable() -> Path:
    """The ``terravolve`` command of this installation (the venv's), absolute."""
    beside = Path(sys.executable).parent / "terravolve"
    if beside.is_file():
        return beside.absolute()
    found = shutil.which("terravolve")
    if found is None:
        raise LayoutError("cannot find the terravolve command to put in the script (install terravolve first)")
    return Path(found).absolute()


def render_command(layout: Layout, array: SlurmArray, terravolve: Path) -> list[str]:
    """The command every array task runs."""
    command = [str(terravolve), "render", str(array.generation), "--root", str(layout.root.resolve()),
               "--shard", "auto", "--jobs", "1", "--size", f"{array.size[0]}x{array.size[1]}",
               "--quality", array.quality, "--quiet"]
    if array.timeout is not None:
        command += ["--timeout", f"{array.timeout:g}"]
    if not array.sandbox:
        command.append("--no-sandbox")
    return command


#: How much of a refused value an error line shows.
SHOWN_VALUE = 60


def directive_value(name: str, value: str) -> str:
    """``value`` quoted for an ``#SBATCH --name=value`` line (sbatch reads shell-like quotes).

    Raises:
        SettingsError: it holds a newline or another control character, which would
            end the directive and start a line of its own in the script (exit 3).
    """
    bad = next((char for char in value if ord(char) < 32 or 127 <= ord(char) < 160), None)
    if bad is not None:
        raise SettingsError(f"the Slurm --{name} {shown(value, SHOWN_VALUE)} holds a control character ({bad!r}): "
                            "an sbatch directive must be one line")
    return shlex.quote(value)


def sbatch_script(layout: Layout, array: SlurmArray, terravolve: Path | None = None) -> str:
    """The text of a ready-to-submit job-array script for one generation."""
    terravolve = terravolve or terravolve_executable()
    spec = f"1-{array.tasks}" + (f"%{array.concurrent}" if array.concurrent else "")
    directives = [
        ("job-name", f"terravolve-gen-{array.generation:04d}"),
        ("array", spec),
        ("ntasks", "1"),
        ("cpus-per-task", "1"),
        ("output", str(layout.slurm_log_pattern(array.generation).resolve())),
    ]
    directives += [(name, value) for name, value in
                   (("partition", array.partition), ("time", array.time), ("mem", array.mem)) if value]
    sbatch_lines = [f"#SBATCH --{name}={directive_value(name, value)}" for name, value in directives]
    lines = [
        "#!/bin/bash",
        f"# Written by terravolve cluster slurm: renders generation {array.generation} of",
        # the run's path is checked as part of the output directive above: no line break in it
        f"# {layout.root.resolve()} as {array.tasks} array task(s), one POV-Ray each.",
        "# Submit with `sbatch <this file>`; submitting it again renders only what is missing.",
        *sbatch_lines,
        "",
        "set -euo pipefail",
        # POV-Ray uses the one CPU Slurm gave this task; the shards split the generation.
        "exec " + shlex.join(render_command(layout, array, terravolve)),
        "",
    ]
    return "\n".join(lines)


def write_sbatch_script(layout: Layout, array: SlurmArray, out: Path | None = None) -> Path:
    """Write the script (atomically, executable) and the folder its logs go to; returns its path."""
    layout.resolve_generation(str(array.generation))  # refuses a generation that does not exist
    path = out if out is not None else layout.slurm_script(array.generation)
    atomic.make_dir(layout.render_dir(array.generation))
    atomic.write_text(path, sbatch_script(layout, array))
    path.chmod(path.stat().st_mode | 0o111)
    return path
