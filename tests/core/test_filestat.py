"""Tests of terravolve.core.filestat: a file's version from its stat, the one helper for it."""

from __future__ import annotations

import os
from pathlib import Path

from terravolve.core.filestat import FileVersion, file_version
from terravolve.report.stamps import file_stamp
from terravolve.studio.cache import stat_key
from terravolve.studio.pictures import picture_version


def test_a_version_holds_inode_size_and_times(tmp_path: Path) -> None:
    path = tmp_path / "g0000-00.png"
    path.write_bytes(b"12345")
    os.utime(path, ns=(10**18, 10**18 + 7))
    stat = os.stat(path)
    version = file_version(path)
    assert version == FileVersion(stat.st_ino, 5, 10**18 + 7, stat.st_ctime_ns) == FileVersion.of(stat)
    assert file_version(tmp_path / "missing") is None


def test_a_link_is_followed_unless_asked_not_to(tmp_path: Path) -> None:
    target = tmp_path / "target"
    target.write_bytes(b"abc")
    link = tmp_path / "link"
    link.symlink_to(target)
    assert file_version(link) == file_version(target)
    version = file_version(link, follow_symlinks=False)
    assert version is not None and version.inode == os.lstat(link).st_ino != os.stat(target).st_ino
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    assert file_version(tmp_path / "dangling") is None
    assert file_version(tmp_path / "dangling", follow_symlinks=False) is not None


def test_the_studio_and_the_report_tell_versions_from_it(tmp_path: Path) -> None:
    path = tmp_path / "g0000-00.png"
    path.write_bytes(b"12345")
    os.utime(path, ns=(255, 255))
    assert picture_version(path) == "ff-5"
    assert file_stamp(path) == ["g0000-00.png", 5, 255]
    assert stat_key(path) == file_version(path) == tuple(file_version(path) or ())
    assert picture_version(None) is None and file_stamp(None) is None and stat_key(tmp_path / "no") is None
