"""The generated job array submitted to a real Slurm (single node: tests/slurm_single_node.sh)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.render.manifest import RenderStatus, read_render_manifest
from terravolve.render.shard import read_shard_manifest
from terravolve.run.settings import init_run


def _slurm_answers() -> bool:
    if shutil.which("sbatch") is None:
        return False
    return subprocess.run(["sinfo", "-h"], capture_output=True, timeout=20).returncode == 0


pytestmark = [pytest.mark.slurm, pytest.mark.povray, pytest.mark.skipif(
    not _slurm_answers(), reason="no Slurm here (as root: tests/slurm_single_node.sh starts one)")]


def test_sbatch_renders_the_generation_and_a_resubmission_renders_nothing(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 6, 3)
    result = CliRunner().invoke(cli, ["cluster", "slurm", "--root", str(layout.root), "--tasks", "3",
                                      "--concurrent", "2", "--size", "32x24"])
    assert result.exit_code == 0, result.output
    script = layout.slurm_script(0)
    for submission in ("first", "again"):
        done = subprocess.run(["sbatch", "--wait", str(script)], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, (submission, done.stdout, done.stderr)
        rows = [row for k in (1, 2, 3) for row in read_shard_manifest(layout.shard_manifest(0, k, 3))]
        want = RenderStatus.RENDERED if submission == "first" else RenderStatus.CACHED
        assert sorted(row.id for row in rows if row.status == want) == layout.genome_ids(0)
    assert len(layout.all_pictures(0)) == 6
    manifest = read_render_manifest(layout, 0)
    assert manifest is not None and [e.status for e in manifest] == ["rendered"] * 6
    assert len(list(layout.work_dir(0).glob("slurm-*_*.out"))) >= 3
