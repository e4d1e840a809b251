"""Tests of terravolve.report.build: the whole report, redrawing only what changed."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import LayoutError
from terravolve.core.paths import Layout
from terravolve.report.build import write_report
from tests.helpers.report import page_of


def test_a_second_report_writes_nothing(own_run: Layout) -> None:
    def files() -> dict[Path, tuple[bytes, int, int]]:
        return {p: (p.read_bytes(), p.stat().st_mtime_ns, p.stat().st_ino)
                for p in own_run.report_dir.rglob("*") if p.is_file()}

    before = files()
    paths = write_report(own_run)
    assert paths.written == ()
    assert files() == before


def test_a_changed_picture_redraws_its_sheet_and_what_shows_its_diversity(own_run: Layout) -> None:
    from terravolve.core.images import write_png

    gid = own_run.genome_ids(1)[4]
    write_png(own_run.picture_file(gid), np.zeros((48, 64, 3), dtype=np.uint8))
    paths = write_report(own_run)
    # and the history and the gallery, whose picture diversity of generation 1 it changes; no plot
    assert sorted(paths.written) == sorted((own_run.contact_sheet(1), own_run.history_table, own_run.gallery_page))


def test_unchanged_outputs_are_kept_newer_than_their_inputs(own_run: Layout) -> None:
    """Even when an input is stamped later than now (another machine's clock, or within the
    clock's resolution): touched to now, make would redraw the report on every run."""
    scores = own_run.scores_file(0)
    future = time.time_ns() + 60 * 10**9
    os.utime(scores, ns=(future, future))
    paths = write_report(own_run)
    assert own_run.fitness_plot not in paths.written
    for path in [own_run.fitness_plot, own_run.gallery_page, *paths.sheets.values()]:
        assert path.stat().st_mtime_ns >= future, path.name


def test_no_temporary_files_are_left(reported_run: Layout) -> None:
    assert sorted(p.name for p in reported_run.report_dir.iterdir()) == [
        "agreement.png", "fitness.png", "gen-0000.png", "gen-0001.png", "gen-0002.png", "history.tsv", "index.html",
        "pictures"]


def test_a_run_without_generations_has_no_report(tmp_path: Path) -> None:
    with pytest.raises(LayoutError, match="no generation yet"):
        write_report(Layout(tmp_path))
    assert not (tmp_path / "renders").exists()


def test_an_unscored_run_still_gets_a_report(tmp_path: Path) -> None:
    from terravolve.run.settings import init_run

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 5, 2)
    paths = write_report(layout)
    assert paths.fitness.is_file() and paths.sheets[0].is_file()
    page = page_of(layout)
    assert page.images == ["fitness.png"]  # no pictures rendered yet: no broken images
    assert "undecided" in page.sections["gen-0000"]


@pytest.mark.parametrize("name", ["sheet", "fitness"])
def test_a_truncated_output_is_redrawn_not_called_up_to_date(own_run: Layout, name: str) -> None:
    """A full disk once cut a contact sheet short (no IEND); the next report must redraw it."""
    from terravolve.core.images import png_chunks

    path = own_run.contact_sheet(0) if name == "sheet" else own_run.fitness_plot
    whole = path.read_bytes()
    path.write_bytes(whole[:len(whole) // 2])
    paths = write_report(own_run)
    assert path in paths.written
    assert [kind for kind, _, _ in png_chunks(path.read_bytes())][-1] == b"IEND"


def test_a_failed_write_leaves_the_old_output_whole(own_run: Layout, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every output goes through a temporary file: a write that fails changes nothing in place."""
    from terravolve.core.errors import WriteError
    from terravolve.core.images import Canvas

    sheet = own_run.contact_sheet(0)
    before = sheet.read_bytes()
    sheet.write_bytes(before[:100])  # damaged: it must be redrawn

    def full_disk(self: Canvas, path: Path, text: object = None) -> None:
        import errno

        from terravolve.core import atomic

        with atomic.replacing(Path(path), suffix=".tmp.png") as tmp:
            tmp.write_bytes(b"\x89PNG")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp))

    monkeypatch.setattr(Canvas, "write", full_disk)
    with pytest.raises(WriteError, match="No space left on device"):
        write_report(own_run)
    assert sheet.read_bytes() == before[:100]
    assert not [p for p in own_run.report_dir.iterdir() if p.name.startswith(".")]


@pytest.mark.slow  # two report runs of their own, with the taste model fitted: about 20 s
def test_a_run_ranked_by_a_person_gets_the_agreement_plot(tmp_path: Path) -> None:
    from terravolve.core.images import image_size
    from terravolve.report.build import write_report
    from tests.helpers.report import make_report_run

    layout = make_report_run(tmp_path / "ranked", population=8, generations=3, person_ranked=(0, 1))
    write_report(layout)
    assert image_size(layout.agreement_plot)[0] > 500
    page = layout.gallery_page.read_text(encoding="utf-8")
    assert 'id="agreement"' in page and "agreement.png" in page
    unranked = make_report_run(tmp_path / "measure", population=8, generations=2, person_ranked=())
    write_report(unranked)
    assert not unranked.agreement_plot.exists()
    assert 'id="agreement"' not in unranked.gallery_page.read_text(encoding="utf-8")


def test_the_picture_diversity_is_read_from_its_cache_until_a_picture_changes(own_run: Layout) -> None:
    import json

    from terravolve.core.images import write_png
    from terravolve.report.history import generation_stats

    measured = generation_stats(own_run, 1).picture_diversity
    cache = own_run.diversity_cache_file(1)
    data = json.loads(cache.read_text())
    assert measured is not None and data["diversity"] == pytest.approx(measured)
    cache.write_text(json.dumps({**data, "diversity": 0.5}))  # a figure only the cache can give
    assert generation_stats(own_run, 1).picture_diversity == 0.5
    gid = own_run.genome_ids(1)[4]
    write_png(own_run.picture_file(gid), np.zeros((48, 64, 3), dtype=np.uint8))
    again = generation_stats(own_run, 1).picture_diversity
    assert again is not None and again != 0.5 and again != pytest.approx(measured)
    cache.write_text("{" * 5000)  # damaged: measured again, no error
    assert generation_stats(own_run, 1).picture_diversity == pytest.approx(again)
