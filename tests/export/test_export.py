"""Tests of exports (terravolve.export.picture), favourites (terravolve.rank.favourites), and how the
gallery and the studio show them; no POV-Ray (test_cli_export renders a real export)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from starlette.testclient import TestClient

from terravolve.core.errors import DamagedFileError, GenomeError
from terravolve.core.paths import Layout
from terravolve.export.picture import list_exports, plan_exports
from terravolve.rank.favourites import keep, read_favourites, unkeep
from terravolve.render.settings import RenderSettings
from terravolve.report.build import write_report


def test_an_export_job_is_named_by_id_size_and_quality_and_keyed_apart(small: Layout) -> None:
    [job] = plan_exports(small, ["g0000-02"], RenderSettings((1920, 1080), "final"))
    assert job.output == small.root.resolve() / "exports" / "g0000-02-1920x1080-final.png"
    assert job.key_file.parent == job.scene.parent == small.root.resolve() / "exports" / ".work"
    assert (job.size, job.quality, job.sandbox) == ((1920, 1080), "final", True)
    [draft] = plan_exports(small, ["g0000-02"], RenderSettings((1920, 1080), "draft"))
    assert draft.key != job.key and draft.key_file != job.key_file


def test_an_unknown_id_names_it(small: Layout) -> None:
    with pytest.raises(GenomeError, match="g0003-01") as caught:
        plan_exports(small, ["g0000-00", "g0003-01"], RenderSettings((64, 48), "final"))
    assert caught.value.exit_code == 3


def test_keepers_are_written_read_and_removed(small: Layout) -> None:
    assert read_favourites(small) == []
    assert keep(small, ["g0000-01", "g0000-00", "g0000-01"]) == (["g0000-01", "g0000-00"],
                                                                  ["g0000-01", "g0000-00"])
    assert keep(small, ["g0000-00"]) == ([], ["g0000-01", "g0000-00"])
    assert read_favourites(small) == ["g0000-01", "g0000-00"]
    assert unkeep(small, ["g0000-01", "g0000-02"]) == (["g0000-01"], ["g0000-00"])
    assert small.keep_file.read_text(encoding="utf-8").splitlines()[1:] == ["g0000-00"]
    assert not list(small.keep_file.parent.glob(".keep.txt.*"))  # written by a rename, nothing left
    small.keep_file.write_text("# mine\ng0000-02  # the lake\n\ng0000-00\n", encoding="utf-8")
    assert read_favourites(small) == ["g0000-02", "g0000-00"]


def test_a_damaged_keep_file_is_exit_3_naming_the_line(small: Layout) -> None:
    small.keep_file.parent.mkdir(parents=True, exist_ok=True)
    small.keep_file.write_text("g0000-00\n../etc\n", encoding="utf-8")
    with pytest.raises(DamagedFileError, match="line 2") as caught:
        read_favourites(small)
    assert caught.value.exit_code == 3


def _fake_export(layout: Layout, gid: str) -> Path:
    """An exported picture without POV-Ray: the genome's own picture under an export's name."""
    target = layout.export_file(gid, (640, 480), "final")
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(layout.pictures_by_id(2)[gid], target)
    return target


def test_the_gallery_marks_favourites_and_links_exports(own_run: Layout) -> None:
    keep(own_run, ["g0002-03"])
    exported = _fake_export(own_run, "g0002-05")
    (own_run.exports_dir / "notes.png").write_bytes(b"")  # not an export's name: not listed
    assert [e.path for e in list_exports(own_run)] == [exported]
    write_report(own_run)
    html = own_run.gallery_page.read_text(encoding="utf-8")
    figure = html.split('id="g0002-03"', 1)[1].split("</figure>", 1)[0]
    assert "data-kept" in figure and "♥ kept" in figure
    other = html.split('id="g0002-04"', 1)[1].split("</figure>", 1)[0]
    assert "data-kept" not in other
    assert 'href="../../exports/g0002-05-640x480-final.png"' in html
    assert "notes.png" not in html
    # the link resolves from the page's folder
    assert (own_run.report_dir / "../../exports/g0002-05-640x480-final.png").resolve() == exported.resolve()


def test_the_gallery_shows_a_damaged_keep_file_as_a_problem(own_run: Layout) -> None:
    own_run.keep_file.write_text("nonsense\n", encoding="utf-8")
    write_report(own_run)
    assert "is not a genome id" in own_run.gallery_page.read_text(encoding="utf-8")


def test_the_studio_marks_favourites_on_their_cards(own_run: Layout) -> None:
    from terravolve.studio.app import create_app

    keep(own_run, ["g0002-07"])
    with TestClient(create_app(own_run, "t"), base_url="http://127.0.0.1") as client:
        page = client.get("/generation/2?token=t").text
    card = page.split('id="card-g0002-07"', 1)[1].split("</li>", 1)[0]
    assert "data-kept" in card and "♥ kept" in card
    assert "data-kept" not in page.split('id="card-g0002-08"', 1)[1].split("</li>", 1)[0]


def test_fewer_exports_than_cores_share_the_cores_out() -> None:
    from terravolve.export.picture import local_threads

    assert local_threads(RenderSettings((64, 48), "final", jobs=4), 1) == 4
    assert local_threads(RenderSettings((64, 48), "final", jobs=4), 3) == 1
    assert local_threads(RenderSettings((64, 48), "final", jobs=4, backend="dask"), 1) == 1


def test_a_picture_is_cut_into_bands_only_when_cores_would_be_shared() -> None:
    from terravolve.export.picture import band_count

    # four bands for each core the picture would share, so that rows that cost more than
    # others (mountains against sky and water) do not leave a core waiting
    assert band_count(RenderSettings((1920, 1080), "final", jobs=2), 1, 1080) == 8
    assert band_count(RenderSettings((1920, 1080), "final", jobs=4), 1, 1080) == 16
    assert band_count(RenderSettings((1920, 1080), "final", jobs=4), 2, 1080) == 8
    assert band_count(RenderSettings((64, 64), "final", jobs=2), 1, 64) == 2  # 32 rows a band at least
    assert band_count(RenderSettings((64, 64), "final", jobs=4), 1, 64) == 2
    assert band_count(RenderSettings((64, 48), "final", jobs=2), 1, 48) == 1
    assert band_count(RenderSettings((64, 64), "final", jobs=2), 2, 64) == 1
    assert band_count(RenderSettings((64, 64), "final", jobs=2, backend="dask"), 1, 64) == 1


def test_band_jobs_cover_every_row_once_and_are_keyed_apart(small: Layout) -> None:
    from terravolve.export.picture import band_jobs

    [job] = plan_exports(small, ["g0000-02"], RenderSettings((64, 100), "draft"))
    bands = band_jobs(small, job, 3)
    assert [b.rows for b in bands] == [(1, 33), (34, 67), (68, 100)]
    assert len({b.key for b in bands} | {job.key}) == 4
    assert len({b.output for b in bands}) == 3 and all(b.output.parent == job.key_file.parent for b in bands)


@pytest.mark.povray
def test_an_export_in_bands_is_the_picture_one_povray_renders(small: Layout) -> None:
    """Two bands of rows, rendered at once and joined, make the same picture as one POV-Ray
    (draft: no anti-aliasing, so every pixel is traced alike); the bands' light is removed."""
    import numpy as np

    from terravolve.core.images import read_rgb8
    from terravolve.export.picture import export_pictures
    from terravolve.render.generation import run_jobs
    from terravolve.render.job import RenderRecord

    settings = RenderSettings((48, 64), "draft", jobs=2)
    records: list[RenderRecord] = []
    summary, [export] = export_pictures(small, ["g0000-01"], settings, progress=False,
                                        on_record=records.append)
    assert summary.failed == [] and [r.id for r in records] == ["g0000-01"]
    assert records[0].status == "rendered" and records[0].attempts == 2
    assert not list(small.export_work_dir.glob("*.band-*.hdr"))
    banded = read_rgb8(export.path)
    [whole] = plan_exports(small, ["g0000-01"], RenderSettings((48, 64), "draft"))
    alone = whole.output.with_name("alone.png")
    from dataclasses import replace
    assert run_jobs([replace(whole, output=alone, key_file=alone.with_suffix(".key"))], n_jobs=1,
                    progress=False).failed == []
    assert np.array_equal(banded, read_rgb8(alone))
    again, _ = export_pictures(small, ["g0000-01"], settings, progress=False)
    assert [r.status for r in again.records] == ["cached"]
