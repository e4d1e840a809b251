"""Shards: a generation's renders split K of N ways, for job arrays on a shared folder.

Shard K of N (1-based) takes every N-th scene of the generation's full list,
scenes that render alike counted once, so the split never depends on what is
already rendered: shards started at different times, or a resubmitted array,
agree on who renders what, and each skips what is done. ``--shard auto`` reads
Slurm's job-array variables. Each shard writes its own manifest
(``renders/gen-N/.work/shard-KK-of-NN.tsv``); once every id is in one of them, the
generation's ``renders.tsv`` is written from them.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from terravolve.core import tables
from terravolve.core.errors import InputError, LayoutError
from terravolve.core.paths import Layout, is_genome_id
from terravolve.render.manifest import RenderStatus

T = TypeVar("T")

SLURM_TASK_ID = "SLURM_ARRAY_TASK_ID"
SLURM_TASK_MIN = "SLURM_ARRAY_TASK_MIN"
SLURM_TASK_COUNT = "SLURM_ARRAY_TASK_COUNT"
SLURM_TASK_STEP = "SLURM_ARRAY_TASK_STEP"
SHARD_COLUMNS = ("id", "status", "seconds", "attempts")


@dataclass(frozen=True)
class Shard:
    """Shard ``index`` of ``count``, 1-based."""

    index: int
    count: int

    def __post_init__(self) -> None:
        if self.count < 1 or not 1 <= self.index <= self.count:
            raise ValueError(f"shard {self.index}/{self.count}: want 1 <= K <= N")

    def __str__(self) -> str:
        return f"{self.index}/{self.count}"


def parse_shard(text: str, env: Mapping[str, str] | None = None) -> Shard:
    """``K/N`` (1-based), or ``auto`` from Slurm's job-array variables.

    Raises:
        ValueError: not K/N with 1 <= K <= N, or ``auto`` outside a job array.
    """
    if text.strip().lower() == "auto":
        return shard_from_slurm(os.environ if env is None else env)
    index, sep, count = text.partition("/")
    if not sep or not index.strip().isdigit() or not count.strip().isdigit():
        raise ValueError(f"{text!r} is not a shard like 2/8 or auto")
    return Shard(int(index), int(count))


def shard_from_slurm(env: Mapping[str, str]) -> Shard:
    """The shard of this Slurm array task: its rank in the array (first id, step), of the task count.

    An array with a step (``--array=1-9:2``) ranks 1, 3, 5, 7, 9 as shards 1 to 5;
    an array whose ids follow no step (``--array=1,4,10``) has no rank to go by.
    """
    missing = [name for name in (SLURM_TASK_ID, SLURM_TASK_MIN, SLURM_TASK_COUNT) if name not in env]
    if missing:
        raise ValueError(f"--shard auto needs a Slurm job array ({', '.join(missing)} not set)")
    try:
        task, first, count = (int(env[name]) for name in (SLURM_TASK_ID, SLURM_TASK_MIN, SLURM_TASK_COUNT))
        step = int(env.get(SLURM_TASK_STEP, "1"))
    except ValueError:
        raise ValueError("--shard auto: the SLURM_ARRAY_* variables are not numbers") from None
    offset = task - first
    if step < 1 or offset < 0 or offset % step or offset // step >= count:
        raise ValueError(f"--shard auto: array task {task} (first {first}, step {step}, {count} tasks) has no "
                         "rank in a regular array; give --shard K/N")
    return Shard(offset // step + 1, count)


def partition(items: Sequence[T], count: int) -> list[list[T]]:
    """``count`` disjoint slices covering ``items``: item i goes to slice i mod count."""
    return [list(items[start::count]) for start in range(count)]


def select(items: Sequence[T], shard: Shard) -> list[T]:
    """This shard's slice of ``items`` (give the same full, ordered list to every shard)."""
    return partition(items, shard.count)[shard.index - 1]


@dataclass(frozen=True)
class ShardRow:
    """One render of a shard: id, status (a RenderRecord's), seconds, POV-Ray attempts."""

    id: str
    status: RenderStatus
    seconds: float
    attempts: int = 1


def format_shard_manifest(shard: Shard, generation: int, rows: Iterable[ShardRow]) -> str:
    return tables.format_table(
        SHARD_COLUMNS, [(row.id, row.status, repr(float(row.seconds)), str(row.attempts))
                        for row in sorted(rows, key=lambda r: r.id)],
        [f"# shard {shard} of generation {generation}, written by terravolve render"])


def write_shard_manifest(layout: Layout, generation: int, shard: Shard, rows: Iterable[ShardRow]) -> Path:
    """Write (atomically) what this shard did; other shards write files of their own."""
    path = layout.shard_manifest(generation, shard.index, shard.count)
    tables.write_table(path, format_shard_manifest(shard, generation, rows), always=True)
    return path


def read_shard_manifest(path: Path) -> list[ShardRow]:
    """The rows of one shard manifest.

    Raises:
        LayoutError: unreadable (missing too) or malformed.
        InputError: it is not a regular file (a FIFO, a folder).
    """
    table = tables.read_table(path, tables.cannot_read(LayoutError), required=True)
    if table is None or table.header != SHARD_COLUMNS:
        raise LayoutError(f"want columns {', '.join(SHARD_COLUMNS)}", path)
    rows = []
    for number, row in enumerate(table.records(), start=1):
        gid, status = row["id"], row["status"]
        if not is_genome_id(gid) or status not in tuple(RenderStatus):
            raise LayoutError(f"row {number}: want a genome id and a render status", path)
        try:
            rows.append(ShardRow(gid, RenderStatus(status), float(row["seconds"] or 0), int(row["attempts"] or 1)))
        except ValueError:
            raise LayoutError(f"row {number}: seconds and attempts must be numbers", path) from None
    return rows


def read_shard_manifests(layout: Layout, generation: int, count: int) -> dict[str, ShardRow]:
    """Every row the ``count`` shards wrote so far, by id (a damaged manifest counts as absent)."""
    rows: dict[str, ShardRow] = {}
    for path in layout.shard_manifests(generation, count):
        try:
            for row in read_shard_manifest(path):
                rows[row.id] = row
        except (LayoutError, InputError):
            continue
    return rows
