"""Tests of terravolve.core.tables: the one reader and writer of the run's TSV tables."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from terravolve.core import tables
from terravolve.core.errors import InputError, LayoutError, RankingError
from terravolve.core.paths import Layout
from terravolve.rank.ranking import read_bred_ranking
from terravolve.render.manifest import read_render_manifest
from terravolve.render.shard import read_shard_manifest


def test_format_then_parse_gives_comments_header_and_rows() -> None:
    text = tables.format_table(("id", "value"), [("g0000-00", "1.5"), ("g0000-01", "")], ["# a table, format 1"])
    assert text == "# a table, format 1\nid\tvalue\ng0000-00\t1.5\ng0000-01\t\n"
    table = tables.parse_table(text)
    assert table.comments == ("# a table, format 1",)
    assert table.header == ("id", "value")
    assert table.rows == (("g0000-00", "1.5"), ("g0000-01", ""))


def test_comments_and_blank_lines_may_stand_anywhere() -> None:
    table = tables.parse_table("\n# one\nid\tn\n\n# two\ng0000-00\t1\n")
    assert table.comments == ("# one", "# two")
    assert table.header == ("id", "n") and table.rows == (("g0000-00", "1"),)


def test_records_strip_cells_fill_short_rows_and_drop_extra_cells() -> None:
    table = tables.parse_table(" id \tn\ng0000-00 \t 1 \ng0000-01\ng0000-02\t2\textra\n")
    assert table.records() == [{"id": "g0000-00", "n": "1"}, {"id": "g0000-01", "n": ""},
                               {"id": "g0000-02", "n": "2"}]
    assert table.missing(("id", "n", "rank", "score")) == ["rank", "score"]
    assert tables.parse_table("").header is None and tables.parse_table("").missing(("id",)) == ["id"]


def test_a_missing_table_is_none_unless_required(tmp_path: Path) -> None:
    path = tmp_path / "absent.tsv"
    assert tables.read_table(path, tables.cannot_read(LayoutError)) is None
    with pytest.raises(LayoutError, match="cannot read: .*No such file") as caught:
        tables.read_table(path, tables.cannot_read(LayoutError), required=True)
    assert caught.value.path == path


def test_text_that_is_not_utf8_is_the_owners_problem(tmp_path: Path) -> None:
    path = tmp_path / "t.tsv"
    path.write_bytes(b"id\n\xff\xfe\n")
    with pytest.raises(RankingError, match="cannot read: 'utf-8' codec") as caught:
        tables.read_table(path, tables.cannot_read(RankingError))
    assert caught.value.path == path


@pytest.mark.parametrize("kind, word", [("fifo", "a FIFO"), ("folder", "a folder")])
def test_a_fifo_or_folder_where_a_table_should_be_is_refused_at_once(tmp_path: Path, kind: str, word: str) -> None:
    path = tmp_path / "t.tsv"
    os.mkfifo(path) if kind == "fifo" else path.mkdir()
    with pytest.raises(InputError) as caught:
        tables.read_table(path, tables.cannot_read(LayoutError))
    assert str(caught.value) == f"{path}: is {word}, not a regular file"


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_every_run_table_refuses_a_fifo_or_folder(tmp_path: Path, kind: str) -> None:
    layout = Layout(tmp_path)
    paths = [layout.render_manifest(0), layout.bred_ranking_file(0), layout.shard_manifest(0, 1, 2)]
    for path in paths:
        path.parent.mkdir(parents=True, exist_ok=True)
        os.mkfifo(path) if kind == "fifo" else path.mkdir()
    for read in (lambda: read_render_manifest(layout, 0), lambda: read_bred_ranking(layout, 0),
                 lambda: read_shard_manifest(paths[2])):
        with pytest.raises(InputError, match="not a regular file"):
            read()


def test_write_table_writes_only_when_the_text_changes_unless_always(tmp_path: Path) -> None:
    path = tmp_path / "gen" / "t.tsv"
    assert tables.write_table(path, "id\n") is True
    assert tables.write_table(path, "id\n") is False
    assert tables.write_table(path, "id\n", always=True) is True
    assert path.read_text(encoding="utf-8") == "id\n"


@pytest.mark.parametrize("relative", ["renders/gen-0000/renders.tsv", "renders/gen-0000/ranking.tsv"])
def test_history_with_a_fifo_for_a_table_ends_on_one_line_at_once(tmp_path: Path, relative: str) -> None:
    from tests.helpers.cli import invoke_process

    root = tmp_path / "run"
    assert invoke_process("init", "--root", root, "--population", "2", "--seed", "1").returncode == 0
    fifo = root / relative
    fifo.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(fifo)
    result = invoke_process("history", "--root", root, timeout=60)
    assert result.returncode == 3, result.stderr
    assert result.stderr.splitlines() == [f"terravolve: error: {fifo}: is a FIFO, not a regular file"]
