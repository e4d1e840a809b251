"""Tests of terravolve.report.stamps: the digest of a drawing's inputs, and keeping outputs newer."""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

from terravolve.core.atomic import stamp_not_older
from terravolve.core.images import Canvas
from terravolve.report.gather import gather_generation
from terravolve.report.stamps import INPUTS_KEY, digest, file_stamp, newest_input, stored_key
from tests.helpers.runs import make_run, place_pictures, write_scores


def test_digest_is_of_the_data_not_its_order() -> None:
    assert digest({"a": 1, "b": [1, 2]}) == digest({"b": [1, 2], "a": 1})
    assert digest({"a": 1, "b": [1, 2]}) != digest({"a": 1, "b": [2, 1]})
    assert digest({"path": Path("x.png")}) == digest({"path": "x.png"})  # paths by their text
    key = digest([])
    assert len(key) == 64 and re.fullmatch(r"[0-9a-f]{64}", key)  # a SHA-256 hex digest


def test_file_stamp_changes_with_the_file(tmp_path: Path) -> None:
    path = tmp_path / "g0000-00.png"
    assert file_stamp(None) is None and file_stamp(path) is None
    path.write_bytes(b"one")
    first = file_stamp(path)
    assert first is not None and first[:2] == ["g0000-00.png", 3]
    os.utime(path, ns=(10**18, 10**18))
    assert file_stamp(path) != first and file_stamp(path) == ["g0000-00.png", 3, 10**18]


def test_stored_key_is_the_key_an_image_carries(tmp_path: Path) -> None:
    drawn = tmp_path / "fitness.png"
    Canvas(4, 3).write(drawn, {INPUTS_KEY: digest({"version": 1})})
    assert stored_key(drawn) == digest({"version": 1})
    plain = tmp_path / "plain.png"
    Canvas(4, 3).write(plain)
    assert stored_key(plain) is None
    damaged = tmp_path / "damaged.png"
    damaged.write_bytes(drawn.read_bytes()[:40])
    assert stored_key(damaged) is None  # simply redrawn
    assert stored_key(tmp_path / "missing.png") is None


def test_keep_newer_touches_only_an_output_older_than_the_inputs(tmp_path: Path) -> None:
    output = tmp_path / "gen-0000.png"
    output.write_bytes(b"sheet")
    os.utime(output, ns=(10**18, 10**18))
    stamp_not_older(output, 10**18 - 1)
    assert output.stat().st_mtime_ns == 10**18
    os.utime(output, ns=(10**9, 10**9))
    stamp_not_older(output, 2 * 10**9)
    assert output.stat().st_mtime_ns > 2 * 10**9


def test_newest_input_is_the_newest_picture_table_or_folder(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    pictures = place_pictures(layout)
    scores = write_scores(layout, 0, {gid: float(i) for i, gid in enumerate(pictures)})
    layout.person_ranking_file(0).write_text("g0000-01\n", encoding="utf-8")
    base = time.time_ns() + 10**12  # later than anything the run's files got
    inputs = [*pictures.values(), scores, layout.person_ranking_file(0), layout.generation_dir(0), layout.render_dir(0)]
    for path in inputs:
        os.utime(path, ns=(base, base))
    generations = [gather_generation(layout, 0)]
    assert newest_input(layout, generations) == base
    os.utime(pictures["g0000-02"], ns=(base + 5, base + 5))
    assert newest_input(layout, generations) == base + 5
    os.utime(layout.person_ranking_file(0), ns=(base + 9, base + 9))
    assert newest_input(layout, generations) == base + 9
    unrelated = layout.render_dir(0) / ".work" / "g0000-00.log"  # POV-Ray's log is no input
    unrelated.parent.mkdir()
    unrelated.write_text("log", encoding="utf-8")
    os.utime(unrelated, ns=(base + 20, base + 20))
    os.utime(layout.render_dir(0), ns=(base, base))
    assert newest_input(layout, generations) == base + 9
    assert newest_input(layout, []) == 0
