"""Tests of terravolve.render.job: one POV-Ray render, with the real POV-Ray at tiny sizes."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import pytest

from terravolve.core.errors import RenderError
from terravolve.core.paths import Layout, private_outputs
from terravolve.model.profile import Profile
from terravolve.render.generation import plan_jobs
from terravolve.render.job import (
    LIGHT,
    LOG_TAIL_CHARS,
    RenderJob,
    check_scene,
    io_restrictions_conf,
    is_up_to_date,
    log_tail,
    render_one,
)
from terravolve.render.manifest import RenderStatus
from tests.helpers.runs import TINY, Rendered, make_genome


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


@pytest.mark.povray
def test_same_render_same_bytes(rendered: Rendered) -> None:
    layout, (jobs, _) = rendered
    job = jobs[1]
    before = job.output.read_bytes()
    job.output.unlink()
    job.key_file.unlink()
    record = render_one(job)
    assert record.status == RenderStatus.RENDERED
    assert job.output.read_bytes() == before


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
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], size=(640, 480), timeout=1.0)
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
    assert record.status == "failed" and "g0000-00.pov: cannot write: Not a directory" in record.message
    assert not os.path.exists(job.output)


@pytest.mark.povray
def test_a_failed_rerender_removes_the_stale_picture(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], size=TINY)
    assert render_one(job).status == RenderStatus.RENDERED
    record = render_one(replace(job, text="#version 3.7;\nnot a scene\n"))
    assert record.status == "failed"
    assert not job.output.exists() and not job.key_file.exists()


@pytest.mark.povray
@pytest.mark.parametrize("ranked_by", ["name", "tag"])
def test_a_failed_rerender_keeps_a_picture_the_person_ranked(tmp_path: Path, experiment1: Profile,
                                                              ranked_by: str) -> None:
    """A hand-run render at new settings that fails leaves the picture a person renamed or
    tagged as it was (their rank lives in its name or tags), stale: the next render tries again."""
    layout = Layout(tmp_path)
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], size=TINY)
    assert render_one(job).status == RenderStatus.RENDERED
    if ranked_by == "name":
        ranked = job.output.with_name(f"1-{job.output.name}")
        job.output.rename(ranked)
        job = replace(job, output=ranked)
    else:
        try:
            os.setxattr(job.output, "user.xdg.tags", b"rank1")
        except OSError:
            pytest.skip("no user extended attributes on this filesystem")
    before = job.output.read_bytes()
    record = render_one(replace(job, text="#version 3.7;\nnot a scene\n"))
    assert record.status == "failed"
    assert job.output.read_bytes() == before and not job.key_file.exists()
    if ranked_by == "tag":
        assert os.getxattr(job.output, "user.xdg.tags") == b"rank1"


@pytest.mark.povray
@pytest.mark.parametrize("sandbox", [True, False])
def test_a_run_folder_with_a_space_an_equals_sign_and_a_non_ascii_letter_renders(
        tmp_path: Path, experiment1: Profile, sandbox: bool) -> None:
    layout = Layout(tmp_path / "my runs" / "tal=é b")
    [job] = plan_jobs(layout, [make_genome(experiment1, "g0000-00")], size=TINY, sandbox=sandbox)
    record = render_one(job)
    assert record.status == RenderStatus.RENDERED, record.message
    assert job.output.is_file() and job.key_file.is_file()
    assert not private_outputs(job.scene.parent)


@pytest.mark.povray
def test_a_render_replaces_symlinks_and_leaves_their_targets_alone(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path / "run")
    genome = make_genome(experiment1, "g0000-00")
    [job] = plan_jobs(layout, [genome], size=TINY)
    assert render_one(job).status == RenderStatus.RENDERED
    job.output.unlink()
    targets = {}
    for name, link in (("log", job.log), ("key", job.key_file), ("scene", job.scene)):
        target = tmp_path / f"important-{name}"
        # the scene's target holds the very scene text: not even that makes it be kept as a link
        target.write_text(job.text if name == "scene" else f"keep my {name}\n", encoding="utf-8")
        link.unlink()
        link.symlink_to(target)
        targets[target] = target.read_bytes()
    [job] = plan_jobs(layout, [genome], size=TINY)
    record = render_one(job)
    assert record.status == RenderStatus.RENDERED, record.message
    assert {target: target.read_bytes() for target in targets} == targets
    for path in (job.log, job.key_file, job.scene, job.output):
        assert path.is_file() and not path.is_symlink(), path
    assert job.scene.read_text(encoding="utf-8") == job.text


@pytest.mark.povray
def test_a_truncated_picture_is_not_up_to_date(tmp_path: Path, experiment1: Profile) -> None:
    [job] = plan_jobs(Layout(tmp_path), [make_genome(experiment1, "g0000-00")], size=TINY)
    assert render_one(job).status == RenderStatus.RENDERED
    whole = job.output.read_bytes()
    assert render_one(job).status == RenderStatus.CACHED
    job.output.write_bytes(whole[:len(whole) // 2])  # a full disk or a kill cut it short
    assert render_one(job).status == RenderStatus.RENDERED
    assert job.output.read_bytes() == whole


@pytest.mark.parametrize("kind", ["picture", LIGHT])
def test_an_output_of_zero_bytes_is_never_up_to_date(tmp_path: Path, experiment1: Profile, kind: str) -> None:
    [job] = plan_jobs(Layout(tmp_path), [make_genome(experiment1, "g0000-00")], size=TINY)
    if kind == LIGHT:
        job = replace(job, output_kind=LIGHT)
    job.key_file.parent.mkdir(parents=True, exist_ok=True)
    job.key_file.write_text(job.key + "\n")
    job.output.parent.mkdir(parents=True, exist_ok=True)
    job.output.write_bytes(b"")
    assert not is_up_to_date(job)
    job.output.write_bytes(b"x")
    assert is_up_to_date(job) == (kind == LIGHT)  # a picture must also be a whole PNG


@pytest.mark.povray
def test_a_rename_while_the_picture_renders_anew_wins_and_carries_over(tmp_path: Path,
                                                                       experiment1: Profile) -> None:
    from terravolve.core import atomic
    from terravolve.core.images import image_size

    layout = Layout(tmp_path)
    genome = make_genome(experiment1, "g0000-00")
    [old] = plan_jobs(layout, [genome], size=TINY)
    assert render_one(old).status == RenderStatus.RENDERED
    [new] = plan_jobs(layout, [genome], size=(TINY[0] * 2, TINY[1] * 2))  # planned under the plain name
    renamed = new.output.with_name("3-g0000-00.png")
    new.output.rename(renamed)  # the person ranks it while the new size renders
    atomic.set_user_attributes(renamed, {"user.xdg.tags": b"rank3"})
    assert render_one(new).status == RenderStatus.RENDERED
    assert sorted(p.name for p in new.output.parent.glob("*.png")) == ["3-g0000-00.png"]
    assert image_size(renamed) == (TINY[0] * 2, TINY[1] * 2)  # the new render, under the person's name
    assert atomic.user_attributes(renamed) == {"user.xdg.tags": b"rank3"}


def test_the_log_tail_in_a_message_is_short_and_names_the_log(tmp_path: Path) -> None:
    log = tmp_path / "g0000-00.log"
    log.write_text("".join(f"line {n} " + "word " * 300 + "\n" for n in range(40)), encoding="utf-8")
    tail = log_tail(log)
    assert tail.startswith(f"{log}: …") and len(tail) <= len(str(log)) + 2 + LOG_TAIL_CHARS + 1
    assert tail.endswith("word")  # the end of the log, where POV-Ray says what went wrong


def test_the_log_tail_leaves_out_povray_s_progress_banners(tmp_path: Path) -> None:
    """Their place among POV-Ray's words varies from run to run; the message must not."""
    error = "File 'g.pov' line 2: Parse Error: Expected 'object or directive'"
    logs = []
    for name, lines in (("before", ["==== [Parsing...] " + "=" * 58, error, "Fatal error in parser"]),
                        ("after", [error, "==== [Parsing...] " + "=" * 58, "Fatal error in parser"])):
        log = tmp_path / f"{name}.log"
        log.write_text("\n".join(lines) + "\n", encoding="utf-8")
        logs.append(log_tail(log).split(": ", 1)[1])
    assert logs[0] == logs[1] == f"{error} | Fatal error in parser"


@pytest.mark.povray
def test_a_failed_render_gives_a_short_message(tmp_path: Path, experiment1: Profile) -> None:
    [job] = plan_jobs(Layout(tmp_path), [make_genome(experiment1, "g0000-00")], size=TINY)
    record = render_one(replace(job, text="#version 3.7;\n" + "#declare A = " + "1 + " * 3000 + "\n"))
    assert record.status == "failed"
    assert len(record.message) < 500 + len(str(job.log)) and str(job.log) in record.message
