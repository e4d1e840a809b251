"""Tests of terravolve.render.batch: small pictures rendered as the frames of one POV-Ray animation.

The renders are real (POV-Ray at 48x36, a few genomes); the planning and the log's
frames are checked without POV-Ray.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import RenderError
from terravolve.core.images import is_whole_png, read_rgb8, write_png
from terravolve.core.paths import (
    BATCH_LABEL,
    PRIVATE_OUTPUT,
    BatchFiles,
    Layout,
    private_output_prefix,
    private_outputs,
)
from terravolve.model.genome import random_genomes
from terravolve.model.profile import Profile
from terravolve.render import sandbox
from terravolve.render.batch import (
    BATCH_MAX_PIXELS,
    RenderBatch,
    batch_scene_text,
    frame_log,
    frame_starts,
    plan_units,
    render_batch,
)
from terravolve.render.generation import plan_jobs, run_jobs
from terravolve.render.job import RenderJob, render_one
from terravolve.render.manifest import RenderStatus
from tests.helpers.runs import TINY

BROKEN = "#version 3.7;\nnot a scene\n"


def _jobs(root: Path, profile: Profile, count: int, size: tuple[int, int] = TINY, seed: int = 21,
          timeout: float | None = None) -> list[RenderJob]:
    return plan_jobs(Layout(root), random_genomes(profile, 0, count, seed=seed), size=size, timeout=timeout)


def _processes_rendering(folder: Path) -> list[int]:
    """POV-Rays (and their sandboxes) that name ``folder`` or work in it (POV-Ray itself is
    given relative names, from its private folder in ``folder``)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            cmdline = (entry / "cmdline").read_bytes() if entry.name.isdigit() else b""
            cwd = os.readlink(entry / "cwd") if b"povray" in cmdline else ""
        except OSError:
            continue
        if b"povray" in cmdline and (str(folder).encode() in cmdline or cwd.startswith(str(folder))):
            found.append(int(entry.name))
    return found


def _owners_alive(folder: Path) -> list[int]:
    """The processes (render workers) that made the private folders in ``folder`` and still live."""
    alive = []
    for path in private_outputs(folder):
        match = PRIVATE_OUTPUT.fullmatch(path.name)
        if match is not None and Path("/proc", match["pid"]).exists():
            alive.append(int(match["pid"]))
    return alive


# ---- planning ------------------------------------------------------------------

def test_small_pictures_split_into_about_one_batch_per_worker(tmp_path: Path, experiment1: Profile) -> None:
    jobs = _jobs(tmp_path, experiment1, 16)
    units = plan_units(jobs, 3)
    assert [len(unit.jobs) for unit in units if isinstance(unit, RenderBatch)] == [6, 5, 5]
    batches = [unit for unit in units if isinstance(unit, RenderBatch)]
    assert len(batches) == len(units)
    assert [job.id for unit in batches for job in unit.jobs] == [job.id for job in jobs]
    # each batch holds at least two pictures: three pictures for three workers are one batch
    [batch] = plan_units(jobs[:3], 3)
    assert isinstance(batch, RenderBatch) and len(batch.jobs) == 3
    assert plan_units(jobs[:1], 3) == jobs[:1]
    assert plan_units(jobs[:4], 1) == [RenderBatch(tuple(jobs[:4]))]


def test_big_pictures_and_pictures_up_to_date_render_alone(tmp_path: Path, experiment1: Profile) -> None:
    big = _jobs(tmp_path / "big", experiment1, 4, size=(321, 240))
    assert big[0].size[0] * big[0].size[1] > BATCH_MAX_PIXELS
    assert plan_units(big, 3) == big
    small = _jobs(tmp_path / "small", experiment1, 4)
    assert plan_units(small, 3, max_pixels=0) == small
    done = small[0]
    write_png(done.output, np.zeros((TINY[1], TINY[0], 3), np.uint8))
    done.key_file.write_text(done.key + "\n")
    assert plan_units(small, 1) == [done, RenderBatch(tuple(small[1:]))]
    done.key_file.unlink()
    # a band of rows, or scenes in another folder, never share a POV-Ray
    band = replace(small[1], rows=(1, 18))
    other = _jobs(tmp_path / "other", experiment1, 2)
    units = plan_units([small[0], band, small[2], *other], 3)
    assert units == [RenderBatch((small[0], small[2])), band, RenderBatch(tuple(other))]


def test_the_batch_scene_includes_each_picture_by_frame() -> None:
    text = batch_scene_text(["../g0000-00.pov", "../g0000-01.pov"])
    assert text.splitlines()[1:4] == ["#version 3.7;", "#switch (frame_number)",
                                      '#case (1) #include "../g0000-00.pov" #break']
    assert '#case (2) #include "../g0000-01.pov" #break' in text


def test_each_frame_gets_the_banner_and_its_own_part_of_the_log() -> None:
    log = (b"banner\n\nRendering frame 1 of 3\n\nRendering frame 1 of 3\nparse one\n"
           b"Rendering frame 2 of 3\nparse two\nRendering frame 3 of 3\nthree, cut sh")
    starts = frame_starts(log, 3)
    assert sorted(starts) == [1, 2, 3]
    assert frame_log(log, starts, 1) == b"banner\n\nRendering frame 1 of 3\n\nRendering frame 1 of 3\nparse one\n"
    assert frame_log(log, starts, 2) == b"banner\n\nRendering frame 2 of 3\nparse two\n"
    assert frame_log(log, starts, 3) == b"banner\n\nRendering frame 3 of 3\nthree, cut sh"
    # a line POV-Ray has not finished writing is no frame yet
    assert sorted(frame_starts(b"Rendering frame 1 of 3\nRendering frame 2 of 3", 3)) == [1]


def test_frames_are_numbered_as_povray_numbers_them(tmp_path: Path) -> None:
    files = BatchFiles(tmp_path)
    assert files.frame(3, 4).name == "frame3.hdr" and files.frame(7, 12).name == "frame07.hdr"


def test_a_folder_left_by_a_killed_batch_is_removed_by_the_next_render(tmp_path: Path) -> None:
    gone = subprocess.Popen(["true"])
    gone.wait()
    abandoned = tmp_path / f"{private_output_prefix(BATCH_LABEL, sandbox.host_label(), gone.pid)}x"
    abandoned.mkdir()
    (abandoned / "frame1.hdr").write_bytes(b"half")
    with sandbox.private_folder(tmp_path, "g0000-00"):
        assert not abandoned.exists()
    assert not private_outputs(tmp_path)


@pytest.mark.povray
def test_a_render_ends_by_removing_the_folders_of_dead_renders(tmp_path: Path, experiment1: Profile) -> None:
    """Even of pictures it did not render (up to date): a worker still dying when the next render
    started kept its folder then; one of a living process stays (it may be rendering)."""
    jobs = _jobs(tmp_path, experiment1, 2)
    assert not run_jobs(jobs, n_jobs=1, progress=False).failed
    gone = subprocess.Popen(["true"])
    gone.wait()
    folder = jobs[0].scene.parent
    host = sandbox.host_label()
    dead = [folder / f"{private_output_prefix(label, host, gone.pid)}x" for label in (BATCH_LABEL, "g0000-07")]
    live = folder / f"{private_output_prefix(BATCH_LABEL, host, os.getpid())}x"
    for path in (*dead, live):
        path.mkdir()
        (path / "frame1.hdr").write_bytes(b"half")
    summary = run_jobs(jobs, n_jobs=1, progress=False)
    assert [record.status for record in summary.records] == [RenderStatus.CACHED] * 2
    assert private_outputs(folder) == [live]


# ---- real renders ----------------------------------------------------------------

@pytest.mark.povray
def test_a_batch_makes_the_pictures_separate_renders_make(tmp_path: Path, experiment1: Profile) -> None:
    batched = _jobs(tmp_path / "batched", experiment1, 3)
    alone = _jobs(tmp_path / "alone", experiment1, 3)
    records = render_batch(RenderBatch(tuple(batched)))
    assert [r.status for r in records] == [RenderStatus.RENDERED] * 3, [r.message for r in records]
    assert [r.attempts for r in records] == [1, 1, 1]
    assert [render_one(job).status for job in alone] == [RenderStatus.RENDERED] * 3
    for number, (mine, theirs) in enumerate(zip(batched, alone, strict=True), start=1):
        assert np.array_equal(read_rgb8(mine.output), read_rgb8(theirs.output))
        assert mine.output.read_bytes() == theirs.output.read_bytes()
        assert mine.key_file.read_text() == theirs.key_file.read_text() == mine.key + "\n"
        log = mine.log.read_text()
        assert f"Rendering frame {number} of 3" in log and "CPU-seconds total" in log
        assert all(f"Rendering frame {other} of 3" not in log for other in (1, 2, 3) if other != number)
    assert not private_outputs(batched[0].scene.parent)


@pytest.mark.povray
def test_batches_and_separate_renders_find_each_others_pictures_up_to_date(tmp_path: Path,
                                                                           experiment1: Profile) -> None:
    jobs = _jobs(tmp_path, experiment1, 3)
    assert {r.status for r in run_jobs(jobs, n_jobs=1, backend="serial", progress=False).records} == {RenderStatus.RENDERED}
    stamps = [job.output.stat().st_mtime_ns for job in jobs]
    separate = run_jobs(jobs, n_jobs=1, backend="serial", progress=False, batch_pixels=0)
    assert {r.status for r in separate.records} == {RenderStatus.CACHED}
    jobs[1].output.unlink()
    again = run_jobs(jobs, n_jobs=1, backend="serial", progress=False, batch_pixels=0)
    assert [r.status for r in again.records] == [RenderStatus.CACHED, RenderStatus.RENDERED, RenderStatus.CACHED]
    # pictures rendered one by one are up to date for a batch (POV-Ray does not run)
    records = render_batch(RenderBatch(tuple(jobs)))
    assert {r.status for r in records} == {RenderStatus.CACHED}
    assert [job.output.stat().st_mtime_ns for job in jobs][::2] == stamps[::2]


@pytest.mark.povray
def test_a_broken_scene_in_a_batch_fails_alone_with_the_usual_message(tmp_path: Path,
                                                                       experiment1: Profile) -> None:
    jobs = _jobs(tmp_path, experiment1, 4)
    jobs[1] = replace(jobs[1], text=BROKEN)
    seen: list[str] = []
    summary = run_jobs(jobs, n_jobs=1, backend="serial", progress=False, on_record=lambda r: seen.append(r.id))
    assert sorted(seen) == [job.id for job in jobs]  # progress: once per picture
    assert summary.failed == ["g0000-01"]
    bad = next(r for r in summary.records if r.id == "g0000-01")
    assert bad.status == RenderStatus.FAILED and bad.attempts == 2
    assert bad.message.startswith("POV-Ray exit 1 (2 attempt(s)); log: ") and "Parse Error" in bad.message
    assert f"{jobs[1].log}: " in bad.message
    with pytest.raises(RenderError, match="1 of 4 render\\(s\\) failed:\ng0000-01: failed: POV-Ray exit 1"):
        summary.raise_for_failures()
    # the same line a render of that picture alone gives
    assert render_one(jobs[1]).message == bad.message
    assert not jobs[1].output.exists() and not jobs[1].key_file.exists()
    for job in jobs[:1] + jobs[2:]:
        assert job.key_file.read_text() == job.key + "\n" and is_whole_png(job.output)
    assert not private_outputs(jobs[0].scene.parent)


@pytest.mark.povray
def test_a_frame_past_the_timeout_times_out_and_kills_povray(tmp_path: Path, experiment1: Profile) -> None:
    jobs = _jobs(tmp_path, experiment1, 2, size=(160, 120), timeout=0.5)
    records = render_batch(RenderBatch(tuple(jobs)))
    assert [r.status for r in records] == [RenderStatus.TIMEOUT] * 2
    assert all(r.message.startswith("killed after 0.5 s; log: ") for r in records)
    assert not any(job.output.exists() or job.key_file.exists() for job in jobs)
    assert not private_outputs(jobs[0].scene.parent)
    assert _processes_rendering(jobs[0].scene.parent) == []
    assert os.listdir(jobs[0].output.parent) == [".work"]


@pytest.mark.povray
def test_a_killed_command_leaves_no_povray_and_no_half_picture(tmp_path: Path) -> None:
    """kill -9 of `terravolve render` while its batches render: their POV-Rays die with the
    workers (which die with the command), every picture there is whole, and a rerun renders
    the rest and leaves no private folder behind."""
    from terravolve.run.settings import init_run

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 8, 5)
    command = [sys.executable, "-m", "terravolve", "render", "--root", str(layout.root), "--size", "48x36",
               "--jobs", "2", "-q"]
    main = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not layout.all_pictures(0) and time.monotonic() < deadline:
        time.sleep(0.02)
    main.send_signal(signal.SIGKILL)
    main.wait()
    work = layout.work_dir(0)
    deadline = time.monotonic() + 20
    while (_processes_rendering(work) or _owners_alive(work)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _processes_rendering(work) == []
    # the workers die too (a rerun leaves the folders of live processes alone: they may be rendering)
    assert _owners_alive(work) == []
    finished = layout.all_pictures(0)
    assert 1 <= len(finished) < 8
    assert all(is_whole_png(picture) for picture in finished)
    rerun = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert len(layout.all_pictures(0)) == 8 and all(is_whole_png(p) for p in layout.all_pictures(0))
    assert not private_outputs(work)
