"""Tests of terravolve.render.generation: a generation's renders, with the real POV-Ray at tiny sizes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import OpenImageIO as oiio
import pytest

from terravolve.core import atomic
from terravolve.core.errors import RenderError, SettingsError
from terravolve.core.images import image_size
from terravolve.core.paths import Layout, private_outputs
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.genome_xml import write_genome
from terravolve.model.profile import Profile
from terravolve.render.generation import plan_jobs, render_generation, run_jobs
from terravolve.render.job import RenderJob
from terravolve.render.manifest import RenderStatus
from terravolve.render.settings import RenderSettings, format_size
from terravolve.run.settings import init_run, read_settings
from tests.helpers.cli import invoke
from tests.helpers.runs import TINY, Rendered, snapshot


def _chunks(data: bytes) -> list[bytes]:
    kinds, pos = [], 8
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kinds.append(data[pos + 4:pos + 8])
        pos += 12 + length
    return kinds


@pytest.mark.povray
def test_a_generation_renders(rendered: Rendered) -> None:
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
def test_a_duplicate_renders_once(rendered: Rendered) -> None:
    layout, (jobs, summary) = rendered
    twin = next(r for r in summary.records if r.id == "g0000-04")
    assert twin.status == "copied" and twin.message == "same scene as g0000-00"
    assert jobs[4].output.read_bytes() == jobs[0].output.read_bytes()


@pytest.mark.povray
def test_a_rerender_is_skipped(rendered: Rendered) -> None:
    layout, (jobs, _) = rendered
    stamps = [job.output.stat().st_mtime_ns for job in jobs]
    again = run_jobs(jobs, n_jobs=2, progress=False)
    assert {r.status for r in again.records} == {RenderStatus.CACHED}
    assert [job.output.stat().st_mtime_ns for job in jobs] == stamps


@pytest.mark.povray
def test_a_render_sweeps_the_temporaries_killed_writers_left(rendered: Rendered) -> None:
    """An old hidden temporary beside the pictures goes; a fresh one (a writer at work) stays."""
    layout, (jobs, _) = rendered
    folder = jobs[0].output.parent
    old = folder / ".g0000-01.png.tmp-k1ll3d00.png"
    fresh = folder / ".g0000-02.png.tmp-wr1t1ng0.png"
    for path in (old, fresh):
        path.write_bytes(b"half a picture")
    long_ago = time.time() - 2 * atomic.STALE_AFTER
    os.utime(old, (long_ago, long_ago))
    run_jobs(jobs, n_jobs=2, progress=False)
    assert not old.exists() and fresh.exists()
    fresh.unlink()


@pytest.mark.povray
def test_a_scene_povray_refuses_fails_alone_after_a_retry(tmp_path: Path, experiment1: Profile) -> None:
    layout = Layout(tmp_path)
    jobs = plan_jobs(layout, random_genomes(experiment1, 0, 3, seed=5), size=TINY)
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


def _attributes(path: Path) -> dict[str, bytes]:
    return {name: os.getxattr(path, name) for name in os.listxattr(path) if name.startswith("user.")}


@pytest.mark.povray
def test_a_rerender_keeps_a_pictures_name_tags_and_rating(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 4)
    # the command that renders records the run's size (the render stage writes only pictures)
    result = invoke("render", "0", "--root", str(layout.root), "--size", format_size(TINY), "--jobs", "2", "-q")
    assert result.exit_code == 0, result.output
    assert read_settings(layout).size == TINY  # the first render records the run's size
    tagged, renamed = layout.picture_file("g0000-00"), layout.render_dir(0) / "1-g0000-01.png"
    layout.picture_file("g0000-01").rename(renamed)
    os.setxattr(tagged, "user.xdg.tags", b"rank2,sunset")
    os.setxattr(renamed, "user.baloo.rating", b"10")
    summary = render_generation(layout, 0, settings=RenderSettings((40, 30), jobs=2), progress=False)
    assert summary.failed == [] and {r.status for r in summary.records} == {RenderStatus.RENDERED}
    assert sorted(p.name for p in layout.all_pictures(0)) == ["1-g0000-01.png", "g0000-00.png", "g0000-02.png"]
    assert image_size(tagged) == image_size(renamed) == (40, 30)
    assert _attributes(tagged) == {"user.xdg.tags": b"rank2,sunset"}
    assert _attributes(renamed) == {"user.baloo.rating": b"10"}
    assert read_settings(layout).size == TINY  # an explicit size renders, it does not change the run's


@pytest.mark.povray
def test_pictures_to_keep_are_never_rendered_again(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 4)
    render_generation(layout, 0, settings=RenderSettings(TINY, jobs=2), progress=False)
    layout.picture_file("g0000-02").unlink()
    before = {k: v for k, v in snapshot(layout.root).items() if k.endswith(".png")}
    with pytest.raises(SettingsError, match=r"generation 0 has your ranking .* its pictures are 48x36, "
                                            r"not 40x30 draft") as caught:
        render_generation(layout, 0, settings=RenderSettings((40, 30), jobs=2), progress=False, never_replace=True)
    assert caught.value.exit_code == 3 and "\n" not in str(caught.value)
    assert {k: v for k, v in snapshot(layout.root).items() if k.endswith(".png")} == before
    # at the pictures' own settings only the missing one renders
    summary = render_generation(layout, 0, settings=RenderSettings(TINY, jobs=2), progress=False, never_replace=True)
    assert [r.id for r in summary.records if r.status == RenderStatus.RENDERED] == ["g0000-02"]


@pytest.mark.povray
def test_an_up_to_date_render_starts_no_process_and_none_outlives_a_render(tmp_path: Path) -> None:
    """A render that renders starts its workers and ends them with itself; one with nothing to
    render is told in the parent (no worker, no POV-Ray, not even to ask its version) and imports
    no picture or pool library."""
    from tests.helpers.processes import watch_command

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 5)
    first = watch_command("render", "--root", layout.root, "--size", "32x24", "--jobs", "2", "-q")
    assert first.code == 0
    assert any("povray" in line for line in first.started)  # the watcher does see what is started
    assert first.left == []
    again = watch_command("render", "--root", layout.root, "-q")
    assert again.code == 0
    assert again.started == [] and again.left == []
    code = ("import sys\nfrom terravolve.cli import main\nsys.argv = ['terravolve', 'render', '--root', "
            f"{str(layout.root)!r}, '-q']\ntry:\n    main()\nexcept SystemExit:\n    pass\n"
            "print([m for m in ('numpy', 'OpenImageIO', 'joblib', 'loky', 'tqdm', 'dask') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_previews_are_planned_for_missing_pictures_larger_than_a_batch_s(tmp_path: Path, experiment1: Profile
                                                                        ) -> None:
    from terravolve.render.generation import preview_jobs

    layout = Layout(tmp_path)
    genomes = random_genomes(experiment1, 0, 3, seed=4)
    jobs = plan_jobs(layout, genomes, size=(320, 240))
    atomic.write_bytes(jobs[1].output, b"a picture a person may be ranking")
    previews = preview_jobs(layout, jobs)
    assert [p.id for p in previews] == [jobs[0].id, jobs[2].id]
    assert all(p.size == (64, 48) and p.output == layout.preview_file(p.id) for p in previews)
    assert {p.key_file.parent for p in previews} == {layout.work_dir(0) / "preview"}
    assert all(p.scene == j.scene and p.text == j.text for p, j in zip(previews, jobs[::2], strict=True))
    assert preview_jobs(layout, plan_jobs(layout, genomes, size=(160, 120))) == []


def test_a_preview_renamed_with_a_rank_hands_its_name_to_its_picture(tmp_path: Path) -> None:
    """A person ranks previews in a file manager while the pictures render: each ranked one's
    picture takes the person's name, tags and rating when it is written; a ranked preview whose
    picture is not written stays (the person's ranking), the command's own previews go."""
    from terravolve.rank.ranking import RATING_ATTRIBUTE, generation_ranking
    from terravolve.render.generation import remove_previews
    from tests.helpers.runs import make_run, place_pictures

    layout = make_run(tmp_path / "run", population=4)
    ids = layout.genome_ids(0)
    pictures = place_pictures(layout, grey_step=40)
    layout.picture_file(ids[3]).unlink()  # still rendering
    ranked = layout.render_dir(0) / f"2-{ids[0]}.preview.png"
    ranked.write_bytes(b"preview")
    atomic.set_user_attributes(ranked, {RATING_ATTRIBUTE: b"8"})
    rated = atomic.user_attribute(ranked, RATING_ATTRIBUTE) == b"8"  # False where no xattrs: the name alone
    for name in (f"{ids[1]}.preview.png", f"1_{ids[3]}.preview.png"):
        (layout.render_dir(0) / name).write_bytes(b"preview")
    assert sorted(gid for _, gid in layout.preview_files(0).values()) == sorted([ids[0], ids[1], ids[3]])
    assert generation_ranking(layout, 0).person_ranked == ()  # a preview is no picture: no claim, no error
    assert ids[0] in layout.pictures_by_id(0) and ids[3] not in layout.pictures_by_id(0)
    remove_previews(layout, 0, [ids[0], ids[1]])
    assert [gid for _, gid in layout.preview_files(0).values()] == [ids[3]]
    assert not pictures[ids[0]].exists() and layout.pictures_by_id(0)[ids[0]].name == f"2-{ids[0]}.png"
    if rated:
        assert atomic.user_attribute(layout.pictures_by_id(0)[ids[0]], RATING_ATTRIBUTE) == b"8"
    assert generation_ranking(layout, 0).person_ranked == (ids[0],)
    remove_previews(layout, 0)  # the render ends, its picture failed: the person's ranked preview stays
    assert [p.name for p in layout.preview_files(0)] == [f"1_{ids[3]}.preview.png"]
    assert ids[3] not in layout.pictures_by_id(0)
    (layout.render_dir(0) / f"{ids[2]}.preview.png").write_bytes(b"preview")  # one of the command's own
    remove_previews(layout, 0)
    assert [p.name for p in layout.preview_files(0)] == [f"1_{ids[3]}.preview.png"]
    pictures[ids[3]].write_bytes(pictures[ids[1]].read_bytes())  # a later render writes its picture
    remove_previews(layout, 0, [ids[3]])
    assert layout.preview_files(0) == {} and layout.pictures_by_id(0)[ids[3]].name == f"1_{ids[3]}.png"


@pytest.mark.povray
def test_previews_come_first_and_leave_the_pictures_unchanged(tmp_path: Path, experiment1: Profile) -> None:
    genomes = random_genomes(experiment1, 0, 3, seed=4)
    settings = RenderSettings(size=(200, 150), jobs=2)
    plain, previewed = Layout(tmp_path / "plain"), Layout(tmp_path / "previewed")
    for layout in (plain, previewed):
        for genome in genomes:
            write_genome(genome, layout.generation_dir(0))
    render_generation(plain, 0, settings=settings, progress=False).raise_for_failures()
    shown: list[tuple[str, tuple[int, int], bool]] = []

    def seen(path: Path) -> None:
        gid = path.name.removesuffix(".preview.png")
        shown.append((gid, image_size(path), previewed.picture_file(gid).exists()))

    render_generation(previewed, 0, settings=settings, progress=False, preview=True,
                      on_preview=seen).raise_for_failures()
    assert sorted(shown) == [(g.id, (40, 30), False) for g in genomes]  # each before its picture
    assert previewed.preview_files(0) == {}
    for genome in genomes:
        assert (atomic.read_regular(previewed.picture_file(genome.id))
                == atomic.read_regular(plain.picture_file(genome.id)))


def left_in_group(group: int) -> list[str]:
    """The names of the live processes (not zombies) of process group ``group``."""
    import psutil

    left = []
    for other in psutil.process_iter(["name", "status"]):
        try:
            if os.getpgid(other.pid) == group and other.info["status"] != psutil.STATUS_ZOMBIE:
                left.append(other.info["name"])
        except OSError:
            pass
    return left


def _interruptible() -> None:
    """In the command's process before it starts: Ctrl-C's default. A shell runs a background
    job with SIGINT ignored, and a Python started so keeps ignoring it (as it should: the
    shell asked), so the suite run in the background would see no interrupt at all."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.povray
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_during_the_previews_removes_them_and_keeps_a_ranked_one(tmp_path: Path, signum: int) -> None:
    """Ctrl-C (SIGINT to the command alone: its POV-Rays are its own to stop) or SIGTERM while
    the previews render: the command's previews go with it, the one a person renamed to rank
    it stays, no POV-Ray is left running."""
    from tests.helpers.runs import make_run

    layout = make_run(tmp_path / "run", population=6)
    ids = layout.genome_ids(0)
    ranked = layout.render_dir(0) / f"1-{ids[5]}.preview.png"
    ranked.parent.mkdir(parents=True, exist_ok=True)
    ranked.write_bytes(b"a preview a person ranked")  # left by an earlier, broken render
    process = subprocess.Popen([sys.executable, "-m", "terravolve", "render", "--root", str(layout.root),
                                "--size", "480x360", "--jobs", "1", "-q"], start_new_session=True,
                               preexec_fn=_interruptible)
    deadline = time.monotonic() + 120
    try:
        while not any(gid for rank, gid in layout.preview_files(0).values() if rank is None):
            assert process.poll() is None, "the render ended before its first preview"
            assert time.monotonic() < deadline, "no preview in 120 s"
            time.sleep(0.01)
        assert layout.pictures_by_id(0) == {}  # the previews' pass: no picture written yet
        process.send_signal(signum)
        code = process.wait(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert code == (130 if signum == signal.SIGINT else 128 + signal.SIGTERM)
    assert [path.name for path in layout.preview_files(0)] == [ranked.name]
    assert ranked.read_bytes() == b"a preview a person ranked"
    assert left_in_group(process.pid) == []  # its POV-Rays and their sandboxes ended with it


@pytest.mark.povray
def test_each_picture_renders_bounded_by_the_slopes_measured_in_its_thread(tmp_path: Path,
                                                                           experiment1: Profile) -> None:
    """On this machine a picture's slope map renders in the thread that renders the picture, right
    before it: every picture's key is that of its scene bounded by its own kept slopes (what the
    maps' pass then the pictures' rendered), and twins render once."""
    from terravolve.render.job import render_key
    from terravolve.render.scene import scene_values
    from terravolve.render.slopes import cached_slopes, write_bounded_scene

    layout = Layout(tmp_path)
    genomes = random_genomes(experiment1, 0, 3, seed=11)
    for genome in [*genomes, replace(genomes[0], id="g0000-03")]:
        write_genome(genome, layout.generation_dir(0))
    summary = render_generation(layout, 0, settings=RenderSettings((48, 36), jobs=2), progress=False)
    summary.raise_for_failures()
    assert sorted(r.status for r in summary.records) == sorted([RenderStatus.RENDERED] * 3 + [RenderStatus.COPIED])
    for genome in read_generation(layout):
        assert cached_slopes(layout, scene_values(genome, "draft")) is not None
        _, text = write_bounded_scene(layout, genome, "draft")
        assert atomic.read_text(layout.key_file(genome.id)).strip() == render_key(text, (48, 36), "draft")
    # and the next render recognises every picture without planning a scene
    again = render_generation(layout, 0, settings=RenderSettings((48, 36), jobs=2), progress=False)
    assert all(r.status == RenderStatus.CACHED for r in again.records)


def read_generation(layout: Layout) -> list[Genome]:
    from terravolve.render.generation import generation_genomes

    return generation_genomes(layout, 0)


@pytest.mark.povray
def test_the_dearest_pictures_begin_first(tmp_path: Path, experiment1: Profile) -> None:
    """Given what each picture costs, the jobs begin dearest first (those without an estimate
    before them), so the cheapest end the generation; every picture is rendered all the same."""
    layout = Layout(tmp_path)
    jobs = plan_jobs(layout, random_genomes(experiment1, 0, 4, seed=3), size=(32, 24))
    begun: list[str] = []

    def prepare(job: RenderJob) -> RenderJob:
        begun.append(job.id)
        return job

    costs = {jobs[0].id: 1.0, jobs[1].id: 30.0, jobs[3].id: 7.0}
    summary = run_jobs(jobs, backend="serial", progress=False, batch_pixels=0, prepare=prepare, cost=costs)
    summary.raise_for_failures()
    assert begun == [jobs[2].id, jobs[1].id, jobs[3].id, jobs[0].id]
    assert all(layout.picture_file(job.id).is_file() for job in jobs)
    with pytest.raises(ValueError, match="threads or serial"):
        run_jobs(jobs, backend="loky", progress=False, prepare=prepare)


@pytest.mark.povray
def test_an_interrupt_during_the_pictures_stops_their_threads_povrays(tmp_path: Path) -> None:
    """Ctrl-C once the pictures render from the command's threads (each after its slope map):
    the command ends with 130, no POV-Ray of its group is left, and every picture there is whole."""
    from terravolve.core.png import is_whole_png
    from tests.helpers.runs import make_run

    layout = make_run(tmp_path / "run", population=6)
    process = subprocess.Popen([sys.executable, "-m", "terravolve", "render", "--root", str(layout.root),
                                "--size", "400x300", "--jobs", "2", "-q"], start_new_session=True,
                               preexec_fn=_interruptible)
    deadline = time.monotonic() + 240
    try:
        while not layout.pictures_by_id(0):
            assert process.poll() is None, "the render ended before its first picture"
            assert time.monotonic() < deadline, "no picture in 240 s"
            time.sleep(0.01)
        process.send_signal(signal.SIGINT)
        code = process.wait(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert code == 130
    pictures = layout.pictures_by_id(0)
    assert 0 < len(pictures) < 6 and all(is_whole_png(path) for path in pictures.values())
    assert left_in_group(process.pid) == []
