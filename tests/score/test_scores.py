"""Scoring a generation: scores.tsv, the content-hash cache, read_scores."""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import ImageError, LayoutError, TerravolveError
from terravolve.core.images import image_size, read_grey8, write_png
from terravolve.core.paths import Layout
from terravolve.score import scores
from terravolve.score.measures import LEARNED, MEASURES, TIED_SCORE, measure_names
from terravolve.score.scores import read_scores, score_generation
from tests.helpers.pictures import checkerboard, distinct_picture, noise
from tests.helpers.runs import make_run


def test_scores_file_has_a_row_per_genome(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    table = score_generation(layout, 0, "gcf")
    text = layout.scores_file(0).read_text()
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    names = list(MEASURES)
    header = lines[0].split("\t")
    assert header == ["id", *names, *(f"{n}_norm" for n in names), "total", "rank"]
    assert names[:2] == ["gcf", "kolmogorov"]
    rows = [line.split("\t") for line in lines[1:]]
    assert sorted(r[0] for r in rows) == ids
    assert [int(r[-1]) for r in rows] == list(range(1, 7))  # written best first
    assert "# measure: gcf " in text
    assert table.ids == tuple(ids)
    for gid, row in zip((r[0] for r in rows), rows, strict=True):
        grey = read_grey8(layout.picture_file(gid))
        assert float(row[1]) == MEASURES["gcf"](grey)
        assert float(row[2]) == MEASURES["kolmogorov"](grey)
        assert float(row[header.index("total")]) == float(row[1])  # gcf's total is raw gcf


def test_ranks_follow_the_total(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    table = score_generation(layout, 0, "gcf")
    best = table.ranked_ids()
    totals = [table.total_of(gid) for gid in best]
    assert totals == sorted(totals, reverse=True)
    assert table.rank_of(best[0]) == 1
    assert best[-1] == ids[0]  # the uniform picture has GCF 0
    assert table.raw_of(ids[0], "gcf") == 0.0


@pytest.mark.parametrize("measure", [m for m in measure_names() if m not in LEARNED])  # taste: tests/rank/test_taste.py
def test_read_scores_returns_what_score_wrote(synthetic_run: tuple[Layout, list[str]], measure: str) -> None:
    layout, ids = synthetic_run
    written = score_generation(layout, 0, measure)
    read = read_scores(layout, 0)
    assert read is not None and read.measure == measure and read.generation == 0
    assert read.ids == written.ids
    for name in MEASURES:
        assert np.array_equal(read.raw[name], written.raw[name])
        assert np.array_equal(read.normalised[name], written.normalised[name])
    assert np.array_equal(read.total, written.total)
    assert np.array_equal(read.rank, written.rank)
    assert read.computed == ()


def test_read_scores_of_an_unscored_generation_is_none(synthetic_run: tuple[Layout, list[str]]) -> None:
    assert read_scores(synthetic_run[0], 0) is None


def test_both_totals_are_means_of_normalised_scores(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    table = score_generation(layout, 0, "both")
    for name in MEASURES:
        values = np.asarray(table.raw[name])
        if values.max() == values.min():  # e.g. colourfulness of grey pictures: a tie
            assert table.normalised[name] == (0.5,) * len(values)
            continue
        expected = (values - values.min()) / (values.max() - values.min())
        assert table.normalised[name] == pytest.approx(expected)
    assert table.total == pytest.approx((np.asarray(table.normalised["gcf"]) + table.normalised["kolmogorov"]) / 2)


def test_identical_pictures_tie_and_rank_by_id(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=3, seed=5)
    ids = layout.genome_ids(0)
    for gid in ids:
        write_png(layout.picture_file(gid), checkerboard(2, 20, 20))
    table = score_generation(layout, 0, "both")
    assert table.total == (TIED_SCORE,) * 3
    assert table.ranked_ids() == ids
    assert table.computed == tuple(ids)


def test_second_run_measures_nothing_and_rewrites_nothing(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    first = score_generation(layout, 0, "both")
    assert first.computed == tuple(ids)
    files = [layout.scores_file(0), layout.scores_cache_file(0)]
    before = [f.stat().st_mtime_ns for f in files]
    again = score_generation(layout, 0, "both")
    assert again.computed == ()
    assert [f.stat().st_mtime_ns for f in files] == before
    assert np.array_equal(again.total, first.total)


def test_an_unchanged_scores_file_is_kept_newer_than_its_pictures(
        synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    score_generation(layout, 0, "gcf")
    scores_file = layout.scores_file(0)
    text = scores_file.read_text()
    os.utime(scores_file, ns=(1_000_000_000, 1_000_000_000))  # as if scored long ago
    future = time.time_ns() + 60 * 10**9  # a picture from a machine whose clock is ahead
    os.utime(layout.picture_file(ids[0]), ns=(future, future))
    assert score_generation(layout, 0, "gcf").computed == ()
    assert scores_file.read_text() == text
    assert scores_file.stat().st_mtime_ns >= future


def test_only_changed_pictures_are_measured(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    score_generation(layout, 0, "gcf")
    write_png(layout.picture_file(ids[2]), noise(99, (36, 48)))
    table = score_generation(layout, 0, "gcf")
    assert table.computed == (ids[2],)
    assert table.raw_of(ids[2], "gcf") == MEASURES["gcf"](noise(99, (36, 48)))
    cache = json.loads(layout.scores_cache_file(0).read_text())
    assert len(cache["pictures"]) == len(ids)  # the old picture's entry is gone


def test_changing_the_measure_reuses_every_value(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, _ = synthetic_run
    score_generation(layout, 0, "gcf")
    table = score_generation(layout, 0, "kolmogorov")
    assert table.computed == ()
    scored = read_scores(layout, 0)
    assert scored is not None and scored.measure == "kolmogorov"


def test_a_measure_of_a_new_version_is_measured_again(synthetic_run: tuple[Layout, list[str]],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    layout, ids = synthetic_run
    score_generation(layout, 0, "gcf")
    from dataclasses import replace

    monkeypatch.setitem(MEASURES, "gcf", replace(MEASURES["gcf"], version="test-2"))  # the registry scores reads
    assert score_generation(layout, 0, "gcf").computed == tuple(ids)


def test_a_damaged_cache_costs_only_a_re_measure(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    first = score_generation(layout, 0, "both")
    layout.scores_cache_file(0).write_text("{ not json")
    again = score_generation(layout, 0, "both")
    assert again.computed == tuple(ids)
    assert np.array_equal(again.total, first.total)


def test_threads_and_serial_agree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    layout = make_run(tmp_path, population=8, seed=5)
    ids = layout.genome_ids(0)
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), distinct_picture(i, (48, 64)))
    threads: set[str] = set()
    measure = scores.measure_picture

    def spy(path: Path, names: tuple[str, ...]) -> dict[str, float]:
        threads.add(threading.current_thread().name)
        return measure(path, names)

    monkeypatch.setattr(scores, "measure_picture", spy)
    monkeypatch.setattr(scores, "PARALLEL_MIN_PIXELS", 1)
    parallel = score_generation(layout, 0, "both", jobs=2)
    assert threading.current_thread().name not in threads  # measured in worker threads
    layout.scores_cache_file(0).unlink()
    threads.clear()
    serial = score_generation(layout, 0, "both", jobs=1)
    assert threads == {threading.current_thread().name}
    assert serial.computed == parallel.computed == tuple(ids)
    for name in MEASURES:
        assert np.array_equal(parallel.raw[name], serial.raw[name])


def test_few_pixels_are_measured_serially(synthetic_run: tuple[Layout, list[str]],
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    threads: set[str] = set()
    measure = scores.measure_picture

    def measured_in_thread(path: Path, names: Sequence[str]) -> dict[str, float]:
        threads.add(threading.current_thread().name)
        return measure(path, names)

    monkeypatch.setattr(scores, "measure_picture", measured_in_thread)
    score_generation(synthetic_run[0], 0, "gcf", jobs=2)  # 6 pictures of 48x36
    assert threads == {threading.current_thread().name}


def test_a_renamed_picture_is_still_scored(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    plain = layout.picture_file(ids[3])
    plain.rename(plain.with_name(f"1-{plain.name}"))
    table = score_generation(layout, 0, "gcf")
    assert table.ids == tuple(ids)


def test_missing_pictures_are_named(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    for gid in ids[1:3]:
        layout.picture_file(gid).unlink()
    with pytest.raises(TerravolveError) as info:
        score_generation(layout, 0, "gcf")
    assert info.value.exit_code == 1
    for gid in ids[1:3]:
        assert f"{gid}.png: no picture" in str(info.value)
    assert not layout.scores_file(0).exists()


def test_an_unreadable_picture_writes_nothing(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    path = layout.picture_file(ids[4])
    path.write_bytes(path.read_bytes()[:60])
    with pytest.raises(ImageError, match=ids[4]):
        score_generation(layout, 0, "gcf")
    assert not layout.scores_file(0).exists()
    assert not layout.scores_cache_file(0).exists()


def test_one_missing_picture_is_a_layout_error(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    layout.picture_file(ids[0]).unlink()
    with pytest.raises(LayoutError, match=f"{ids[0]}.png: no picture"):
        score_generation(layout, 0, "gcf")


def test_unknown_measure_is_refused_before_anything_is_read(synthetic_run: tuple[Layout, list[str]]) -> None:
    with pytest.raises(KeyError, match="unknown measure"):
        score_generation(synthetic_run[0], 0, "beauty")


def test_a_malformed_scores_file_is_reported(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, _ = synthetic_run
    score_generation(layout, 0, "gcf")
    path = layout.scores_file(0)
    path.write_text(path.read_text().replace("\t", " ", 3))
    with pytest.raises(LayoutError, match="scores.tsv"):
        read_scores(layout, 0)


def test_an_unreadable_picture_is_reported_from_threads_too(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    layout = make_run(tmp_path, population=8, seed=5)
    ids = layout.genome_ids(0)
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), distinct_picture(i))
    monkeypatch.setattr(scores, "PARALLEL_MIN_PIXELS", 1)
    # The size check reads headers first; damage the pixels only, past the header.
    path = layout.picture_file(ids[-1])
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert image_size(path) == (48, 36)
    with pytest.raises(ImageError, match=ids[-1]):
        score_generation(layout, 0, "gcf", jobs=2)


def test_pictures_of_different_sizes_are_refused(synthetic_run: tuple[Layout, list[str]]) -> None:
    layout, ids = synthetic_run
    write_png(layout.picture_file(ids[1]), noise(1, (72, 96)))
    with pytest.raises(LayoutError, match=f"{ids[1]} is 96x72; the others 48x36"):
        score_generation(layout, 0, "gcf")
    assert not layout.scores_file(0).exists()


def test_pictures_measured_as_they_come_are_not_measured_again(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """What a PictureMeasurer measured while the pictures were written is what scoring would
    have measured; scoring then measures only the pictures it was not given (here the one
    written again since), and counts both as measured by it."""
    layout = make_run(tmp_path, population=4, seed=5)
    ids = layout.genome_ids(0)
    for i, gid in enumerate(ids):
        write_png(layout.picture_file(gid), distinct_picture(i))
    with scores.PictureMeasurer(layout, 0) as measurer:
        for gid in [*ids, "g0000-99"]:  # an id without a picture is left out
            measurer.add(gid)
        measured = measurer.measured()
    assert len(measured) == len(ids)
    write_png(layout.picture_file(ids[2]), distinct_picture(7))  # written again since
    seen: list[str] = []
    measure = scores.measure_picture

    def spy(path: Path, names: tuple[str, ...]) -> dict[str, float]:
        seen.append(path.stem)
        return measure(path, names)

    monkeypatch.setattr(scores, "measure_picture", spy)
    table = score_generation(layout, 0, "both", jobs=1, measured=measured)
    assert seen == [ids[2]] and table.computed == tuple(ids)
    layout.scores_cache_file(0).unlink()
    plain = score_generation(layout, 0, "both", jobs=1)
    for name in MEASURES:
        assert np.array_equal(plain.raw[name], table.raw[name])
