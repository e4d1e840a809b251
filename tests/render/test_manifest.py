"""Tests of terravolve.render.manifest: render statuses and renders/gen-N/renders.tsv."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from terravolve.core.errors import LayoutError
from terravolve.core.paths import Layout
from terravolve.render.manifest import (
    MANIFEST_STATUSES,
    ManifestEntry,
    RenderCounts,
    RenderStatus,
    count_renders,
    format_render_manifest,
    read_render_manifest,
    write_render_manifest,
)


@pytest.mark.parametrize("status, ok, recorded", [
    (RenderStatus.RENDERED, True, RenderStatus.RENDERED), (RenderStatus.CACHED, True, RenderStatus.CACHED),
    (RenderStatus.COPIED, True, RenderStatus.COPIED), (RenderStatus.FAILED, False, RenderStatus.FAILED),
    (RenderStatus.TIMEOUT, False, RenderStatus.FAILED)])
def test_status_ok_and_recorded(status: RenderStatus, ok: bool, recorded: RenderStatus) -> None:
    assert status.ok is ok
    assert status.recorded is recorded


def test_the_manifest_holds_every_status_but_timeout() -> None:
    assert MANIFEST_STATUSES == ("rendered", "cached", "copied", "failed")
    # a StrEnum equals its text (which mypy, seeing an enum and a str, calls a comparison that cannot be true)
    assert RenderStatus("cached") is RenderStatus.CACHED and RenderStatus.CACHED == "cached"  # type: ignore[comparison-overlap]


def test_write_then_read_gives_the_rows_in_id_order(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    assert read_render_manifest(layout, 0) is None  # no render stage yet: unknown, not empty
    rows = [ManifestEntry("g0000-02", RenderStatus.COPIED), ManifestEntry("g0000-00", RenderStatus.RENDERED, 4.25),
            ManifestEntry("g0000-01", RenderStatus.FAILED, 0.5)]
    write_render_manifest(layout, 0, rows)
    path = layout.render_manifest(0)
    assert path.read_text(encoding="utf-8") == ("# terravolve renders, format 2\n"
                                                "id\tstatus\tseconds\tquality\ng0000-00\trendered\t4.25\t\n"
                                                "g0000-01\tfailed\t0.5\t\ng0000-02\tcopied\t0.0\t\n")
    assert read_render_manifest(layout, 0) == sorted(rows, key=lambda r: r.id)
    old = path.stat().st_mtime_ns - 10**9
    os.utime(path, ns=(old, old))
    write_render_manifest(layout, 0, reversed(rows))  # the same table: the file is left alone
    assert path.stat().st_mtime_ns == old


def test_a_timeout_must_be_recorded_as_a_failure() -> None:
    with pytest.raises(ValueError, match="timeout"):
        format_render_manifest([ManifestEntry("g0000-00", RenderStatus.TIMEOUT)])
    text = format_render_manifest([ManifestEntry("g0000-00", RenderStatus.TIMEOUT.recorded, 1.0)])
    assert text.splitlines()[2] == "g0000-00\tfailed\t1.0\t"


def test_comments_blank_lines_and_missing_or_odd_seconds_are_read(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    path = layout.render_manifest(3)
    path.parent.mkdir(parents=True)
    path.write_text("# written by hand\nid\tstatus\tseconds\n\ng0003-00\tcached\t\ng0003-01\trendered\tnan\n"
                    "g0003-02\trendered\t2\n", encoding="utf-8")
    rows = read_render_manifest(layout, 3)
    assert rows == [ManifestEntry("g0003-00", RenderStatus.CACHED, 0.0),
                    ManifestEntry("g0003-01", RenderStatus.RENDERED, 0.0),
                    ManifestEntry("g0003-02", RenderStatus.RENDERED, 2.0)]
    assert all(isinstance(r.status, RenderStatus) and math.isfinite(r.seconds) for r in rows or [])


@pytest.mark.parametrize("text, message", [
    ("id\tstatus\n", "missing column(s) seconds"),
    ("name\tseconds\n", "missing column(s) id, status"),
    ("id\tstatus\tseconds\ng0000-00\trendered\t1\nnot-an-id\trendered\t1\n", "row 2: want a genome id"),
    ("id\tstatus\tseconds\ng0000-00\ttimeout\t1\n", "not 'g0000-00' 'timeout'"),
    ("id\tstatus\tseconds\ng0000-00\trendered\tsoon\n", "row 1: seconds 'soon' is not a number"),
    (b"id\tstatus\tseconds\n\xff\xfe\n", "cannot read")])
def test_a_damaged_manifest_is_an_error_naming_it(tmp_path: Path, text: str | bytes, message: str) -> None:
    layout = Layout(tmp_path)
    path = layout.render_manifest(0)
    path.parent.mkdir(parents=True)
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    with pytest.raises(LayoutError) as caught:
        read_render_manifest(layout, 0)
    assert caught.value.path == path and message in caught.value.message


def test_count_renders() -> None:
    rows = [ManifestEntry("g0000-00", RenderStatus.RENDERED, 2.5), ManifestEntry("g0000-01", RenderStatus.RENDERED, 1.5),
            ManifestEntry("g0000-02", RenderStatus.CACHED), ManifestEntry("g0000-03", RenderStatus.COPIED, 0.25),
            ManifestEntry("g0000-04", RenderStatus.FAILED, 1.0)]
    counts = count_renders(rows)
    assert counts == RenderCounts(rendered=2, cached=1, copied=1, failed=1, seconds=5.25)
    assert counts.reused == 2
    assert count_renders([]) == RenderCounts()
