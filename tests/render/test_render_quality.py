"""The render records each picture's quality in renders.tsv (format 2), where the studio reads it."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.errors import LayoutError
from terravolve.core.paths import Layout
from terravolve.render.generation import merge_shard_manifests, record_manifest
from terravolve.render.job import RenderRecord, RenderSummary
from terravolve.render.manifest import (
    MANIFEST_VERSION,
    ManifestEntry,
    RenderStatus,
    read_render_manifest,
    write_render_manifest,
)
from terravolve.render.shard import Shard, ShardRow, write_shard_manifest
from terravolve.run.settings import init_run


def _record(gid: str, status: RenderStatus, seconds: float = 0.0) -> RenderRecord:
    return RenderRecord(gid, status, seconds, Path(f"{gid}.log"))


def test_every_picture_made_has_the_quality_a_failure_none(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    summary = RenderSummary([_record("g0000-00", RenderStatus.RENDERED, 2.0), _record("g0000-01", RenderStatus.COPIED),
                             _record("g0000-02", RenderStatus.TIMEOUT, 9.0)])
    record_manifest(layout, 0, summary, quality="final")
    assert layout.render_manifest(0).read_text(encoding="utf-8") == (
        f"# terravolve renders, format {MANIFEST_VERSION}\nid\tstatus\tseconds\tquality\n"
        "g0000-00\trendered\t2.0\tfinal\ng0000-01\tcopied\t0.0\tfinal\ng0000-02\tfailed\t9.0\t\n")
    assert MANIFEST_VERSION == 2


def test_a_picture_up_to_date_keeps_its_earlier_row_and_gains_the_quality(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    path = layout.render_manifest(0)
    path.parent.mkdir(parents=True)
    path.write_text("id\tstatus\tseconds\ng0000-00\trendered\t4.5\n", encoding="utf-8")  # format 1
    assert read_render_manifest(layout, 0) == [ManifestEntry("g0000-00", RenderStatus.RENDERED, 4.5, None)]
    record_manifest(layout, 0, RenderSummary([_record("g0000-00", RenderStatus.CACHED)]), quality="draft")
    assert read_render_manifest(layout, 0) == [ManifestEntry("g0000-00", RenderStatus.RENDERED, 4.5, "draft")]


def test_a_fifo_where_the_manifest_should_be_is_written_over(tmp_path: Path) -> None:
    import os

    layout = Layout(tmp_path)
    layout.render_manifest(0).parent.mkdir(parents=True)
    os.mkfifo(layout.render_manifest(0))
    record_manifest(layout, 0, RenderSummary([_record("g0000-00", RenderStatus.RENDERED, 1.0)]), quality="draft")
    assert read_render_manifest(layout, 0) == [ManifestEntry("g0000-00", RenderStatus.RENDERED, 1.0, "draft")]


def test_an_unknown_quality_is_a_damaged_manifest(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    write_render_manifest(layout, 0, [ManifestEntry("g0000-00", RenderStatus.RENDERED, 1.0, "draft")])
    path = layout.render_manifest(0)
    path.write_text(path.read_text(encoding="utf-8").replace("draft", "<b>"), encoding="utf-8")
    with pytest.raises(LayoutError, match=r"row 1: quality '<b>' is none of draft, final"):
        read_render_manifest(layout, 0)


def test_the_shards_manifest_carries_the_quality_they_rendered_in(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 1)
    write_shard_manifest(layout, 0, Shard(1, 2), [ShardRow("g0000-00", RenderStatus.RENDERED, 1.0)])
    assert merge_shard_manifests(layout, 0, 2, quality="draft") is False
    write_shard_manifest(layout, 0, Shard(2, 2), [ShardRow("g0000-01", RenderStatus.FAILED, 1.0)])
    assert merge_shard_manifests(layout, 0, 2, quality="draft") is True
    assert read_render_manifest(layout, 0) == [ManifestEntry("g0000-00", RenderStatus.RENDERED, 1.0, "draft"),
                                               ManifestEntry("g0000-01", RenderStatus.FAILED, 1.0, None)]
