"""Tests of terravolve.render with the real POV-Ray, at tiny sizes."""

from __future__ import annotations

import os
import zlib
from dataclasses import replace
from pathlib import Path

import OpenImageIO as oiio
import pytest

from terravolve.render.manifest import RenderStatus

from conftest import TINY, make_genome
from terravolve.render.backends import BACKENDS
from terravolve.errors import RenderError
from terravolve.genome import random_genomes
from terravolve.imageio import PNG_SIGNATURE
from terravolve.paths import Layout, private_outputs
from terravolve.profile import Profile
from terravolve.render.job import RenderJob, check_scene, io_restrictions_conf, render_one, strip_png_metadata
from terravolve.render.generation import plan_jobs, run_jobs


def _chunks(data: bytes) -> list[bytes]:
    kinds, pos = [], 8
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kinds.append(data[pos + 4:pos + 8])
        pos += 12 + length
    return kinds


def _square(n: int) -> int:
    return n * n


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_every_backend_maps_all_jobs(name: str) -> None:
    assert sorted(BACKENDS[name](_square, range(6), 2)) == [0, 1, 4, 9, 16, 25]
    assert list(BACKENDS[name](_square, [], 2)) == []


def test_cli_choices_follow_the_registries() -> None:
    from terravolve.cli.options import BACKEND_NAMES, QUALITY_NAMES
    from terravolve.render.scene import QUALITIES

    assert set(BACKEND_NAMES) == set(BACKENDS)
    assert set(QUALITY_NAMES) == set(QUALITIES)


def test_scene_check_refuses_file_access() -> None:
    check_scene('#include "functions.inc"\nsphere { 0, 1 }\n', Path("ok.pov"))
    with pytest.raises(RenderError, match="#fopen"):
        check_scene('#fopen F "/etc/passwd" read\n', Path("bad.pov"))
    with pytest.raises(RenderError, match="includes"):
        check_scene('#include "/etc/passwd"\n', Path("bad.pov"))


def test_io_restrictions_conf_permits_only_our_folders(tmp_path: Path) -> None:
    conf = io_restrictions_conf(tmp_path / "scenes", tmp_path / "out")
    assert "[File I/O Security]\nrestricted" in conf
    permitted = [line for line in conf.splitlines() if line.startswith("read")]
    writable = [line for line in permitted if line.startswith("read+write")]
    assert writable == [f"read+write = {tmp_path / 'out'}"]
    assert f"read = {tmp_path / 'scenes'}" in permitted


def test_strip_png_metadata_refuses_non_png() -> None:
    with pytest.raises(RenderError):
        strip_png_metadata(b"GIF89a....")


def _chunk(kind: bytes, body: bytes) -> bytes:
    return len(body).to_bytes(4, "big") + kind + body + zlib.crc32(kind + body).to_bytes(4, "big")


def test_strip_png_metadata_drops_time_and_text_and_refuses_a_cut() -> None:
    ihdr = _chunk(b"IHDR", bytes(13))
    idat, iend = _chunk(b"IDAT", b"pixels"), _chunk(b"IEND", b"")
    data = (PNG_SIGNATURE + ihdr + _chunk(b"tIME", bytes(7)) + idat + _chunk(b"tEXt", b"a\0b")
            + iend)
    assert strip_png_metadata(data) == PNG_SIGNATURE + ihdr + idat + iend
    with pytest.raises(RenderError, match="POV-Ray's PNG is truncated"):
        strip_png_metadata(data[:-3])


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory, experiment1: Profile) -> tuple[Layout, list]:
    """Four random genomes and a duplicate of the first, rendered once for the module."""
    layout = Layout(tmp_path_factory.mktemp("run"))
    genomes = random_genomes(experiment1, 0, 4, seed=11)
    twin = genomes[0].derive("g0000-04", genomes[0].codes, genomes[0].origin)
    jobs = plan_jobs(layout, genomes + [twin], TINY)
    summary = run_jobs(jobs, n_jobs=2, progress=False)
    return layout, [jobs, summary]


@pytest.mark.povray
def test_a_generation_renders(rendered: tuple[Layout, list]) -> None:
    layout, (jobs, summary) = rendered
    assert summary.failed == []
    assert [r.id for r in summary.records] == [f"g0000-0{i}" for i in range(5)]
    for job in jobs:
        buf = oiio.ImageBuf(str(job.output))
        spec = buf.spec()
        assert (spec.width, spec.height, spec.nchannels) == (48, 36, 3)
        assert spec.format == oiio.UINT8
        assert job.key_file.read_text().strip() == job.key
        assert job.log.is_file() and job.log.stat().st_size > 0
        assert not private_outputs(job.scene.parent, job.id)
        data = job.output.read_bytes()
        assert b"tIME" not in _chunks(data) and b"tEXt" not in _chunks(data)


@pytest.mark.povray
def test_a_duplicate_renders_once(rendered: tuple[Layout, list]) -> None:
    layout, (jobs, summary) = rendered
    twin = next(r for r in summary.records if r.id == "g0000-04")
    assert twin.status == "copied" and twin.message == "same scene as g0000-00"
    assert jobs[4].output.read_bytes() == jobs[0].output.read_bytes()


@pytest.mark.povray
def test_a_rerender_is_skipped(rendered: tuple[Layout, list]) -> None:
    layout, (jobs, _) = rendered
    stamps = [job.output.stat().st_mtime_ns for job in jobs]
    again = run_jobs(jobs, n_jobs=2, progress=False)
    assert {r.status for r in again.records} == {RenderStatus.CACHED}
    assert [job.output.stat().st_mtime_ns for job in jobs] == stamps


@pytest.mark.povray
def test_same_render_same_bytes(rendered: tuple[Layout, list]) -> None:
    layout, (jobs, _) = rendered
    job = jobs[1]
    before = job.output.read_bytes()
    job.output.unlink()
    job.key_file.unlink()
    record = render_one(job)
    assert record.status == RenderStatus.RENDERED
    assert job.output.read_bytes() == before


@pytest.mark.povray
def test_a_scene_povray_refuses_fails_alone_after_a_retry(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    jobs = plan_jobs(layout, random_genomes(experiment1, 0, 3, seed=5), TINY)
    jobs[1] = replace(jobs[1], text="#version 3.7;\nsphere { <0, 0, 0> 1 pigment { rgb 1 }\n")
    summary = run_jobs(jobs, n_jobs=2, progress=False)
    assert summary.failed == ["g0000-01"]
    bad = next(r for r in summary.records if r.id == "g0000-01")
    assert bad.status == "failed" and "Parse Error" in bad.message
    assert bad.attempts == 2 and "(2 attempt(s))" in bad.message
    assert not jobs[1].output.exists() and not jobs[1].key_file.exists()
    assert not private_outputs(jobs[1].scene.parent)
    assert jobs[0].output.is_file() and jobs[2].output.is_file()
    with pytest.raises(RenderError, match="g0000-01: failed"):
        summary.raise_for_failures()


def _processes_rendering(scene: Path) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if str(scene).encode() in cmdline and b"povray" in cmdline:
            found.append(int(entry.name))
    return found


@pytest.mark.povray
def test_a_timeout_kills_povray_and_leaves_no_picture(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], (640, 480), timeout=1.0)
    record = render_one(job)
    assert record.status == "timeout"
    assert "killed after 1 s" in record.message
    assert not job.output.exists() and not job.key_file.exists()
    assert not private_outputs(job.scene.parent)
    assert _processes_rendering(job.scene) == []


@pytest.mark.povray
def test_a_scene_that_cannot_be_written_is_a_failed_record(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("not a folder\n")
    job = RenderJob("g0000-00", tmp_path / "file" / "g0000-00.pov", tmp_path / "g0000-00.png",
                    tmp_path / "g0000-00.log", tmp_path / "g0000-00.key", tmp_path / ".povray",
                    "#version 3.7;\n")
    record = render_one(job)
    assert record.status == "failed" and "g0000-00.pov: Not a directory" in record.message
    assert not os.path.exists(job.output)


@pytest.mark.povray
def test_a_failed_rerender_removes_the_stale_picture(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], TINY)
    assert render_one(job).status == RenderStatus.RENDERED
    record = render_one(replace(job, text="#version 3.7;\nnot a scene\n"))
    assert record.status == "failed"
    assert not job.output.exists() and not job.key_file.exists()
