"""Tests of terravolve.core.atomic: readers see the old file or the new one, never half of one."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from terravolve.core import atomic
from terravolve.core.errors import InputError, WriteError


def test_write_bytes_replaces_the_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "new" / "folder" / "table.tsv"
    atomic.write_bytes(path, b"first\n")
    atomic.write_text(path, "second \u00e9\n")
    assert path.read_bytes() == "second \u00e9\n".encode("utf-8")
    assert [p.name for p in path.parent.iterdir()] == ["table.tsv"]
    assert path.stat().st_mode & 0o777 == atomic.FILE_MODE  # as a plain open() would, not mkstemp's 0600


def test_a_failed_write_keeps_the_old_file_and_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "scores.tsv"
    path.write_bytes(b"old\n")
    # A file size limit makes the write itself fail, as a full disk does (also when run as root).
    code = ("import resource, sys\n"
            "from pathlib import Path\n"
            "from terravolve.core import atomic\n"
            "from terravolve.core.errors import InputError, WriteError\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))\n"
            "try:\n"
            "    atomic.write_bytes(Path(sys.argv[1]), b'x' * 1_000_000)\n"
            "except WriteError as exc:\n"
            "    print(exc.exit_code, exc.path, exc, sep='\\n')\n")
    result = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    exit_code, named, message = result.stdout.splitlines()
    assert (exit_code, named) == ("1", str(path))
    assert message.startswith(f"{path}: cannot write: ") and "File too large" in message
    assert path.read_bytes() == b"old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["scores.tsv"]


def test_a_write_into_a_file_instead_of_a_folder_is_a_write_error(tmp_path: Path) -> None:
    blocker = tmp_path / "renders"
    blocker.write_text("a file where a folder should be", encoding="utf-8")
    with pytest.raises(WriteError, match="cannot write") as caught:
        atomic.write_bytes(blocker / "gen-0000" / "scores.tsv", b"data")
    assert caught.value.path == blocker / "gen-0000" / "scores.tsv"
    assert str(caught.value).startswith(f"{blocker / 'gen-0000' / 'scores.tsv'}: ")
    assert blocker.read_text(encoding="utf-8") == "a file where a folder should be"


def test_an_interrupted_write_removes_its_temporary(tmp_path: Path) -> None:
    path = tmp_path / "genome.xml"
    path.write_bytes(b"old")
    with pytest.raises(TypeError):
        atomic.write_bytes(path, "text, not bytes")  # type: ignore[arg-type]
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["genome.xml"]


def test_replacing_gives_a_name_that_becomes_the_file_only_on_success(tmp_path: Path) -> None:
    path = tmp_path / "sheet.png"
    with atomic.replacing(path, suffix=".png") as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".sheet.png.") and tmp.suffix == ".png"
        tmp.write_bytes(b"new picture")
        assert not path.exists()
    assert path.read_bytes() == b"new picture"
    with pytest.raises(RuntimeError, match="drawing failed"):
        with atomic.replacing(path) as tmp:
            tmp.write_bytes(b"half a picture")
            raise RuntimeError("drawing failed")
    assert path.read_bytes() == b"new picture"
    assert [p.name for p in tmp_path.iterdir()] == ["sheet.png"]


def test_write_if_changed_writes_only_a_difference(tmp_path: Path) -> None:
    path = tmp_path / "history.tsv"
    assert atomic.write_if_changed(path, b"a\n") is True
    before = path.stat().st_mtime_ns
    os.utime(path, ns=(before - 10**9, before - 10**9))
    assert atomic.write_if_changed(path, b"a\n") is False
    assert path.stat().st_mtime_ns == before - 10**9  # untouched: make still sees it as old
    assert atomic.write_if_changed(path, b"b\n") is True and path.read_bytes() == b"b\n"


def test_staged_dir_appears_whole_or_not_at_all(tmp_path: Path) -> None:
    final = tmp_path / "genomes" / "gen-0000"
    with atomic.staged_dir(final) as folder:
        (folder / "g0000-00.xml").write_text("one", encoding="utf-8")
        assert not final.exists()
    assert [p.name for p in final.iterdir()] == ["g0000-00.xml"]
    with pytest.raises(RuntimeError):
        with atomic.staged_dir(final, replace=True) as folder:
            (folder / "g0000-01.xml").write_text("half", encoding="utf-8")
            raise RuntimeError("a genome failed")
    assert [p.name for p in final.iterdir()] == ["g0000-00.xml"]
    assert [p.name for p in final.parent.iterdir()] == ["gen-0000"]  # no temporary folder left
    with atomic.staged_dir(final, replace=True) as folder:
        (folder / "g0000-07.xml").write_text("new", encoding="utf-8")
    assert [p.name for p in final.iterdir()] == ["g0000-07.xml"]
    assert [p.name for p in final.parent.iterdir()] == ["gen-0000"]


def test_a_replacing_write_can_carry_the_old_files_user_attributes(tmp_path: Path) -> None:
    path = tmp_path / "g0000-01.png"
    path.write_bytes(b"old")
    os.setxattr(path, "user.xdg.tags", b"rank1,sea")
    os.setxattr(path, "user.baloo.rating", b"8")
    kept = atomic.user_attributes(path)
    assert kept == {"user.xdg.tags": b"rank1,sea", "user.baloo.rating": b"8"}
    atomic.write_bytes(path, b"new", kept)
    assert path.read_bytes() == b"new" and atomic.user_attributes(path) == kept
    with atomic.replacing(path, attributes={"user.xdg.tags": b"rank2"}) as tmp:
        tmp.write_bytes(b"newer")
    assert os.getxattr(path, "user.xdg.tags") == b"rank2"
    atomic.write_bytes(path, b"plain")  # without attributes: none (a plain replace)
    assert atomic.user_attributes(path) == {}
    assert atomic.user_attributes(tmp_path / "missing.png") == {}


def test_attributes_are_skipped_where_the_filesystem_has_none(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    import errno

    def unsupported(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOTSUP, "Operation not supported")

    monkeypatch.setattr(os, "setxattr", unsupported)
    path = tmp_path / "picture.png"
    atomic.write_bytes(path, b"new", {"user.xdg.tags": b"rank1"})
    assert path.read_bytes() == b"new"


def _create_new(path: Path) -> None:
    with atomic.create_new(path) as handle:
        handle.write(b"new\n")


def test_writes_replace_a_symlink_and_leave_its_target_alone(tmp_path: Path) -> None:
    target = tmp_path / "important"
    for write in (lambda p: atomic.write_bytes(p, b"new\n"),
                  lambda p: atomic.write_if_changed(p, b"keep me\n"),  # the same bytes as the target
                  _create_new):
        target.write_bytes(b"keep me\n")
        link = tmp_path / "name"
        link.unlink(missing_ok=True)
        link.symlink_to(target)
        write(link)
        assert target.read_bytes() == b"keep me\n"
        assert not link.is_symlink() and link.is_file()


def test_read_regular_refuses_a_fifo_at_once_naming_it(tmp_path: Path) -> None:
    fifo = tmp_path / "g0000-00.xml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match=r"g0000-00.xml: is a FIFO, not a regular file"):
        atomic.read_regular(fifo)
    with pytest.raises(InputError, match="is a folder"):
        atomic.read_regular(tmp_path)
    (tmp_path / "plain").write_bytes(b"x")
    assert atomic.read_regular(tmp_path / "plain") == b"x"
    with pytest.raises(FileNotFoundError):
        atomic.read_regular(tmp_path / "missing")


def test_stale_temporaries_are_swept_and_nothing_else(tmp_path: Path) -> None:
    outside = tmp_path / "outside.png"
    outside.write_bytes(b"not the sweep's")
    folder = tmp_path / "renders"
    folder.mkdir()
    with atomic.replacing(folder / "g0000-00.png", suffix=".png") as tmp:
        killed = tmp.name  # the name a writer uses: left behind, as if it had been killed
    (folder / killed).write_bytes(b"half")
    (folder / "g0000-00.png").unlink()
    staged = folder / ".gen-0001.tmp-abcd1234.tmp"
    staged.mkdir()
    (staged / "g0001-00.xml").write_text("half a generation")
    link = folder / ".g0000-03.png.tmp-l1nk0000.png"
    link.symlink_to(outside)
    fresh = folder / ".g0000-04.png.tmp-fresh000.png"
    fresh.write_bytes(b"being written")
    for name in ("g0000-05.png", ".hidden", ".g0000-06.png.old"):
        (folder / name).write_bytes(b"")
    long_ago = time.time() - 2 * atomic.STALE_AFTER
    for path in (folder / killed, staged, link, *(folder / n for n in ("g0000-05.png", ".hidden", ".g0000-06.png.old"))):
        os.utime(path, (long_ago, long_ago), follow_symlinks=False)
    assert atomic.is_temporary(killed)
    assert atomic.remove_stale_temporaries(folder) == sorted([killed, staged.name, link.name])
    assert sorted(p.name for p in folder.iterdir()) == sorted([fresh.name, "g0000-05.png", ".hidden",
                                                               ".g0000-06.png.old"])
    assert outside.read_bytes() == b"not the sweep's"  # a link is removed, never followed
    assert atomic.remove_stale_temporaries(tmp_path / "no such folder") == []


KILLED_STAGER = """
import os, signal, sys
from pathlib import Path
from terravolve.core import atomic
with atomic.staged_dir(Path(sys.argv[1])) as folder:
    (folder / "g0001-00.xml").write_text("half a generation")
    os.kill(os.getpid(), signal.SIGKILL)
"""


def test_a_killed_stager_s_folder_is_swept_at_once_and_a_living_writer_s_kept(tmp_path: Path) -> None:
    genomes = tmp_path / "genomes"
    genomes.mkdir()
    killed = subprocess.run([sys.executable, "-c", KILLED_STAGER, str(genomes / "gen-0001")], check=False)
    assert killed.returncode == -9
    [left] = [p.name for p in genomes.iterdir()]
    assert left.startswith(f".gen-0001.tmp-{atomic.host_label()}-") and atomic.writer_is_gone(left)
    living = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        alive = genomes / f".gen-0002.tmp-{atomic.host_label()}-{living.pid}-abcd.tmp"
        alive.mkdir()
        mine = genomes / f"{atomic.temporary_prefix(genomes / 'gen-0003')}abcd.tmp"
        mine.mkdir()
        with atomic.staged_dir(genomes / "gen-0004") as folder:  # the next stager sweeps first
            (folder / "g0004-00.xml").write_text("whole")
        assert sorted(p.name for p in genomes.iterdir()) == sorted([alive.name, mine.name, "gen-0004"])
    finally:
        living.kill()
        living.wait()
    assert atomic.remove_stale_temporaries(genomes) == [alive.name]  # its writer is gone now
