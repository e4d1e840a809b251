"""Tests of terravolve.render.shard and ``render --shard``: disjoint covering shards, concurrent array tasks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from terravolve.cli import cli
from terravolve.core.paths import Layout, genome_id, private_outputs
from terravolve.render.manifest import RenderStatus, read_render_manifest
from terravolve.render.shard import Shard, parse_shard, partition, read_shard_manifest, select
from terravolve.run.settings import init_run

TERRAVOLVE = str(Path(sys.executable).parent / "terravolve")


def test_parse_shard() -> None:
    assert parse_shard("2/8") == Shard(2, 8)
    assert parse_shard("auto", {"SLURM_ARRAY_TASK_ID": "7", "SLURM_ARRAY_TASK_MIN": "5",
                                "SLURM_ARRAY_TASK_COUNT": "4"}) == Shard(3, 4)
    for bad in ("0/3", "4/3", "1", "a/b", "1/0"):
        with pytest.raises(ValueError):
            parse_shard(bad)
    with pytest.raises(ValueError, match="SLURM_ARRAY_TASK_ID"):
        parse_shard("auto", {})


def test_shard_auto_in_an_array_with_a_step() -> None:
    def array(task: int) -> dict[str, str]:  # --array=1-9:2: tasks 1, 3, 5, 7, 9
        return {"SLURM_ARRAY_TASK_ID": str(task), "SLURM_ARRAY_TASK_MIN": "1",
                "SLURM_ARRAY_TASK_COUNT": "5", "SLURM_ARRAY_TASK_STEP": "2"}

    assert [parse_shard("auto", array(task)) for task in (1, 3, 5, 7, 9)] == [Shard(k, 5) for k in range(1, 6)]
    for task in (2, 11):  # not in the array's step, or past its end
        with pytest.raises(ValueError, match="give --shard K/N"):
            parse_shard("auto", array(task))


@given(st.integers(1, 20), st.lists(st.booleans(), min_size=0, max_size=60))
def test_shards_of_pending_renders_are_disjoint_and_cover(count: int, pending_flags: list[bool]) -> None:
    ids = [genome_id(3, i) for i in range(len(pending_flags))]
    pending = {gid for gid, flag in zip(ids, pending_flags, strict=True) if flag}
    picks = [set(select(ids, Shard(k, count))) & pending for k in range(1, count + 1)]
    assert set().union(*picks) == pending
    assert sum(len(p) for p in picks) == len(pending)
    sizes = [len(part) for part in partition(ids, count)]
    assert max(sizes) - min(sizes) <= 1


def _array_task(root: Path, task: int, count: int, size: str = "32x24") -> subprocess.Popen[bytes]:
    env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_MIN="1",
               SLURM_ARRAY_TASK_COUNT=str(count))
    return subprocess.Popen([TERRAVOLVE, "render", "0", "--root", str(root), "--shard", "auto",
                             "--jobs", "1", "--size", size, "-q"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _complete_pngs(layout: Layout) -> None:
    """Every picture under a final name is a whole PNG (ends with its IEND chunk)."""
    for picture in layout.all_pictures(0):
        data = picture.read_bytes()
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), picture


@pytest.mark.povray
def test_concurrent_array_tasks_render_each_picture_once(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 6, 3)
    tasks = [_array_task(layout.root, k, 3) for k in (1, 2, 3)]
    outputs = [task.communicate(timeout=120)[0] for task in tasks]
    assert [task.returncode for task in tasks] == [0, 0, 0], outputs
    rows = [row for k in (1, 2, 3) for row in read_shard_manifest(layout.shard_manifest(0, k, 3))]
    done = [row.id for row in rows if row.status == RenderStatus.RENDERED]
    assert sorted(done) == layout.genome_ids(0)  # each exactly once
    assert sum(row.attempts for row in rows) == 6  # POV-Ray ran six times in all
    assert len(layout.all_pictures(0)) == 6
    _complete_pngs(layout)
    manifest = read_render_manifest(layout, 0)
    assert manifest is not None and [e.status for e in manifest] == ["rendered"] * 6


@pytest.mark.povray
def test_a_killed_shard_rerun_renders_only_what_it_missed(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 6, 4)
    mine = [gid for gid in select(layout.genome_ids(0), Shard(1, 2))]
    task = _array_task(layout.root, 1, 2, size="160x120")
    first = layout.picture_file(mine[0])
    deadline = time.monotonic() + 60
    while not first.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    task.send_signal(signal.SIGKILL)
    task.wait()
    assert not layout.shard_manifest(0, 1, 2).exists()
    _complete_pngs(layout)
    finished = {p.stem for p in layout.all_pictures(0)}
    assert mine[0] in finished and not set(mine) <= finished
    rerun = _array_task(layout.root, 1, 2, size="160x120")
    output = rerun.communicate(timeout=120)[0]
    assert rerun.returncode == 0, output
    rows = {row.id: row.status for row in read_shard_manifest(layout.shard_manifest(0, 1, 2))}
    assert rows == {gid: (RenderStatus.CACHED if gid in finished else RenderStatus.RENDERED) for gid in mine}
    assert {p.stem for p in layout.all_pictures(0)} == set(mine)  # shard 2's part is not touched
    # the private folder of the render the kill cut short is gone with the rerun
    assert not private_outputs(layout.work_dir(0))
    assert sorted(p.name for p in layout.render_dir(0).iterdir()) == sorted([".work", *(f"{gid}.png" for gid in mine)])
    _complete_pngs(layout)
    assert read_render_manifest(layout, 0) is None  # shard 2 has not run yet


@pytest.mark.povray
def test_a_failing_shard_exits_4_naming_its_id(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 2)
    runner = CliRunner()
    bad = select(layout.genome_ids(0), Shard(2, 2))[0]
    layout.picture_file(bad).mkdir(parents=True)  # a folder in the way of its picture
    result = runner.invoke(cli, ["render", "--root", str(layout.root), "--size", "32x24",
                                 "--shard", "2/2", "--jobs", "1"])
    assert result.exit_code == 4 and f"{bad}: failed" in result.output
    rows = {row.id: row.status for row in read_shard_manifest(layout.shard_manifest(0, 2, 2))}
    assert rows[bad] == "failed" and list(rows.values()).count(RenderStatus.RENDERED) == 1
