"""Tests of fly-overs (terravolve.export.flyover): the camera's path stays clear of the ground, and
a real 4-frame fly-over at 64x48 is rendered, encoded to an MP4 of 4 frames, and cached."""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any, cast

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.core.errors import SettingsError
from terravolve.core.images import read_rgb8
from terravolve.core.paths import Layout
from terravolve.export.flyover import (
    CLEARANCE,
    FLIGHT_SPEED,
    LOOK_AHEAD,
    PATH_STEP,
    CameraPose,
    camera_altitudes,
    frame_count,
    frame_text,
    plan_flyovers,
    pose_drop,
    probe_points,
    track,
)
from terravolve.export.probe import probe_heights
from terravolve.model.genes import CODE_MAX
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome
from terravolve.model.profile import Profile, load_profile
from terravolve.render.generation import plan_jobs
from terravolve.render.job import render_one
from terravolve.render.manifest import RenderStatus
from terravolve.render.scene import CAMERA_ALTITUDE, scene_values
from terravolve.render.settings import RenderSettings
from terravolve.run.settings import init_run
from tests.helpers.cli import invoke
from tests.helpers.runs import make_genome


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1000, 20000), min_size=2, max_size=300), st.integers(1, 40))
def test_the_camera_flies_clear_of_every_ground_sample(ground: list[float], frames: int) -> None:
    """Clear of the ground under it and of all the ground up to LOOK_AHEAD ahead."""
    along = np.arange(len(ground), dtype=np.float64) * PATH_STEP
    altitude = camera_altitudes(along, np.asarray(ground, dtype=np.float64), along)
    steps = int(round(LOOK_AHEAD / PATH_STEP))
    ahead = np.array([max(ground[i:i + steps + 1]) for i in range(len(ground))])
    assert (altitude >= ahead + CLEARANCE - 1e-6).all()
    assert (altitude >= CAMERA_ALTITUDE - 1e-6).all()


def test_the_track_flies_north_from_the_picture_s_camera() -> None:
    z = track(frame_count(1, 4), 4)
    assert list(z) == [0.0, FLIGHT_SPEED / 4, FLIGHT_SPEED / 2, 3 * FLIGHT_SPEED / 4]
    along, points = probe_points(z)
    assert along[0] < z[0] and along[-1] > z[-1] and len(points) == 5 * len(along)


@pytest.mark.parametrize("seconds, fps", [(0.0, 24.0), (1.0, float("nan")), (10000.0, 24.0)])
def test_bad_seconds_or_rates_are_settings_errors(seconds: float, fps: float) -> None:
    with pytest.raises(SettingsError) as caught:
        frame_count(seconds, fps)
    assert caught.value.exit_code == 3


def test_an_odd_size_is_refused_before_any_render(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 5)
    with pytest.raises(SettingsError, match="even"):
        plan_flyovers(layout, ["g0000-00"], RenderSettings((65, 48), "draft"), 1.0)
    assert not layout.exports_dir.exists() or not list(layout.exports_dir.glob("*.mp4"))


@pytest.mark.povray
def test_a_flyover_of_4_frames_is_an_mp4_of_4_frames(flown: tuple[Layout, dict[str, Any]]) -> None:
    import imageio_ffmpeg

    layout, answer = flown
    movie = layout.exports_dir / "g0000-01-64x48-draft-flyover-1s-4fps.mp4"
    assert answer["flyovers"] == {"g0000-01": str(movie)}
    assert [p["status"] for p in answer["pictures"]] == ["rendered"] * 4
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(movie))
    assert (frames, seconds) == (4, 1.0)
    pixels = list(imageio_ffmpeg.read_frames(str(movie)))
    meta, decoded = pixels[0], pixels[1:]
    assert meta["size"] == (64, 48) and len(decoded) == 4
    folder = layout.exports_dir / "g0000-01-64x48-draft-flyover-1s-4fps"
    assert sorted(p.name for p in folder.iterdir()) == [f"frame-{i:04d}.png" for i in range(4)]
    # the camera moves, so the frames differ
    assert len({bytes(frame) for frame in decoded}) == 4


@pytest.mark.povray
def test_the_mp4_is_tagged_bt709_and_starts_with_its_index(flown: tuple[Layout, dict[str, Any]]) -> None:
    """ffprobe reads the stream's colour tags, so players need not guess (BT.601 is their usual guess)."""
    import shutil
    import subprocess

    ffprobe = shutil.which("ffprobe")
    assert ffprobe is not None, "the test needs ffprobe (apt-get install ffmpeg; make test installs it)"
    layout, _ = flown
    movie = layout.exports_dir / "g0000-01-64x48-draft-flyover-1s-4fps.mp4"
    probe = subprocess.run([ffprobe, "-v", "error", "-select_streams", "v:0", "-show_entries",
                            "stream=codec_name,pix_fmt,color_primaries,color_transfer,color_space,color_range",
                            "-of", "json", str(movie)], capture_output=True, text=True, check=True, timeout=60)
    stream = json.loads(probe.stdout)["streams"][0]
    assert stream == {"codec_name": "h264", "pix_fmt": "yuv420p", "color_range": "tv", "color_space": "bt709",
                      "color_transfer": "bt709", "color_primaries": "bt709"}
    head = movie.read_bytes()[:4096]
    assert head.find(b"moov") != -1 and (head.find(b"mdat") == -1 or head.find(b"moov") < head.find(b"mdat"))


@pytest.mark.povray
@pytest.mark.browser
def test_the_gallery_plays_the_flyover(flown: tuple[Layout, dict[str, Any]]) -> None:
    """The gallery lists the fly-over with a player, and Chromium decodes it: 4 frames, 1 s, 64x48."""
    from tests.helpers.studio import CHROMIUM_ARGS, chromium

    layout, _ = flown
    assert invoke("report", "--root", layout.root, "-q").exit_code == 0
    page_text = layout.gallery_page.read_text(encoding="utf-8")
    assert '<video controls preload="metadata"' in page_text and "g0000-01-64x48-draft-flyover-1s-4fps.mp4" in page_text
    playwright_api = pytest.importorskip("playwright.sync_api")
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium(), args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto(layout.gallery_page.resolve().as_uri())
            page.wait_for_function("() => document.querySelector('video').readyState >= 1", timeout=30000)
            seen = page.evaluate("() => { const v = document.querySelector('video'); "
                                 "return [v.duration, v.videoWidth, v.videoHeight, v.error && v.error.code]; }")
        finally:
            browser.close()
    duration, width, height, error = seen
    assert error is None and (width, height) == (64, 48) and duration == pytest.approx(1.0, abs=0.05)


def test_without_ffmpeg_a_flyover_names_the_extra_before_rendering(small: Layout, tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real_import = builtins.__import__

    def no_imageio_ffmpeg(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "imageio_ffmpeg":
            raise ImportError("No module named 'imageio_ffmpeg'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_imageio_ffmpeg)
    monkeypatch.setenv("PATH", str(tmp_path))  # no system ffmpeg either
    result = invoke("export", "g0000-01", "--flyover", "1", "--fps", "4", "--root", small.root, "--size", "64x48")
    assert result.exit_code == 1
    assert "fly-over videos need ffmpeg: pip install 'terravolve[video]' (or apt-get install ffmpeg)" in result.output
    assert not small.exports_dir.exists() or not any(small.exports_dir.rglob("*.png"))


@pytest.mark.povray
def test_every_frame_s_camera_is_above_the_ground_under_it(flown: tuple[Layout, dict[str, Any]]) -> None:
    layout, _ = flown
    cameras = []
    for scene in sorted(layout.export_work_dir.glob("g0000-01-64x48-draft-flyover-1s-4fps-*.pov")):
        match = re.search(r"location <([-0-9.]+), ([-0-9.]+), ([-0-9.]+)>", scene.read_text(encoding="utf-8"))
        assert match is not None
        cameras.append(tuple(float(v) for v in match.groups()))
    assert [c[2] for c in cameras] == list(track(4, 4))
    ground = probe_heights(layout, read_genome(layout.genome_file("g0000-01")),
                           [(x, z) for x, _, z in cameras], "under")
    assert (np.array([y for _, y, _ in cameras]) >= ground + CLEARANCE).all()


@pytest.mark.povray
def test_a_second_flyover_renders_nothing_and_keeps_the_mp4(flown: tuple[Layout, dict[str, Any]]) -> None:
    layout, _ = flown
    movie = layout.exports_dir / "g0000-01-64x48-draft-flyover-1s-4fps.mp4"
    before = movie.stat().st_mtime_ns
    result = invoke("export", "g0000-01", "--flyover", "1", "--fps", "4", "--root", layout.root,
                    "--size", "64x48", "--quality", "draft", "--json")
    assert result.exit_code == 0, result.output
    assert [p["status"] for p in json.loads(result.output)["pictures"]] == ["cached"] * 4
    assert movie.stat().st_mtime_ns == before


@pytest.mark.povray
def test_an_mp4_of_zero_bytes_is_never_up_to_date(flown: tuple[Layout, dict[str, Any]]) -> None:
    layout, _ = flown
    movie = layout.exports_dir / "g0000-01-64x48-draft-flyover-1s-4fps.mp4"
    whole = movie.read_bytes()
    movie.write_bytes(b"")
    result = invoke("export", "g0000-01", "--flyover", "1", "--fps", "4", "--root", layout.root,
                    "--size", "64x48", "--quality", "draft", "--json")
    assert result.exit_code == 0, result.output
    assert [p["status"] for p in json.loads(result.output)["pictures"]] == ["cached"] * 4  # only encoded again
    assert movie.stat().st_size == len(whole)


def test_fps_without_flyover_is_a_usage_error(tmp_path: Path) -> None:
    init_run(tmp_path / "run", "experiment1", 2, 5)
    result = invoke("export", "g0000-00", "--fps", "12", "--root", tmp_path / "run")
    assert result.exit_code == 2 and "--fps needs --flyover" in result.output


def _render_frame(layout: Layout, genome: Genome, pose: CameraPose) -> npt.NDArray[np.uint8]:
    """One 64x48 draft frame of ``genome`` seen from ``pose``, rendered as the render stage does."""
    [job] = plan_jobs(layout, [genome], size=(64, 48))
    record = render_one(replace(job, text=frame_text(genome, "draft", pose)))
    assert record.status == RenderStatus.RENDERED, record.message
    return read_rgb8(job.output)


def test_a_frame_looks_as_its_picture_does(experiment1: Profile) -> None:
    """A frame's aim falls (or, over a landscape's tall relief, rises) as its picture's: the
    pitch the scene's max_gradient is worked out for (CameraPitch) is the frame's own."""
    tall = make_genome(load_profile("landscape"), "g0000-01", terrain_height=CODE_MAX)
    paper = make_genome(experiment1, "g0000-02", terrain_height=CODE_MAX)
    assert pose_drop(tall) < 0 < pose_drop(paper)
    for genome in (tall, paper):
        text = frame_text(genome, "draft", CameraPose(0.0, 3000.0, 2500.0, pose_drop(genome)))
        look = re.search(r"look_at <([-0-9.]+), ([-0-9.]+), ([-0-9.]+)>", text)
        pitch = re.search(r"#declare CameraPitch = ([-0-9.e]+);", text)
        assert look is not None and pitch is not None
        assert float(pitch.group(1)) == pytest.approx(
            math.atan2(2500.0 - float(look.group(2)), float(look.group(3)) - 3000.0), abs=1e-5)


@pytest.mark.povray
def test_a_frame_above_the_cloud_base_sees_the_clouds_as_planes(tmp_path: Path, experiment1: Profile) -> None:
    """Under the clouds the camera sees them on one sphere beyond the terrain; a fly-over's
    camera at or above their base sees them as three planes, and they show from above."""
    cloudy = make_genome(experiment1, "g0000-00", cloud_altitude=0, cloud_depth=CODE_MAX, cloud_density=CODE_MAX)
    clear = make_genome(experiment1, "g0000-01", cloud_altitude=0, cloud_depth=CODE_MAX, cloud_density=0)
    layers = cast(list[dict[str, str]], scene_values(cloudy, "draft")["cloud_layers"])
    base = float(layers[0]["altitude"])
    high = CameraPose(0.0, 0.0, base + 1500.0)
    below = frame_text(cloudy, "draft", CameraPose(0.0, 0.0, base - 500.0)).splitlines()
    above = frame_text(cloudy, "draft", high).splitlines()
    assert sum(line.startswith("sphere {") for line in below) == 1
    assert not any(line.startswith("sphere {") for line in above)
    planes = [line for line in above if re.fullmatch(r"\s*y, [-0-9.]+", line)]
    assert len(planes) == 1 + len(layers)  # the water and each slice
    seen, none = _render_frame(Layout(tmp_path), cloudy, high), _render_frame(Layout(tmp_path), clear, high)
    assert seen.shape == none.shape == (48, 64, 3)
    assert float(np.abs(seen.astype(int) - none.astype(int)).mean()) > 10
