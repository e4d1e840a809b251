"""The studio's large view, comparisons, keys, frozen ranks, a breed's pictures as they come, fly-overs
and two studios at once, in Debian's Chromium (Playwright)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from terravolve.core.paths import Layout
from terravolve.studio.app import create_app
from tests.helpers.studio import TOKEN, start_studio, wait_until

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

VIEWPORT = {"width": 1000, "height": 700}


def zoom_of(page: Page, stage: str) -> float:
    return float(page.get_attribute(stage, "data-zoom") or "nan")


def centre_of(page: Page, stage: str) -> tuple[float, float]:
    x, y = (page.get_attribute(stage, "data-centre") or "nan nan").split()
    return float(x), float(y)


def box(page: Page, selector: str) -> dict[str, float]:
    found = page.locator(selector).bounding_box()
    assert found is not None, selector
    return {"x": found["x"], "y": found["y"], "width": found["width"], "height": found["height"]}


def opened(browser: Browser, url: str) -> tuple[Page, list[str]]:
    """A page at ``url`` whose script errors are collected."""
    page = browser.new_page(viewport=VIEWPORT)  # type: ignore[arg-type]
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(url)
    return page, errors


def test_the_large_view_fills_the_window_zooms_pans_and_goes_fullscreen(served: str, browser: Browser) -> None:
    page, errors = opened(browser, served)
    page.wait_for_selector("#card-g0001-15 img")
    page.keyboard.press("ArrowRight")
    page.keyboard.press("Enter")  # g0001-01, a 64x48 draft, in a window of 1000x700
    wait_until(page, "() => document.getElementById('large-picture').naturalWidth > 0")
    assert page.inner_text("#large-id") == "g0001-01"
    stage, picture = box(page, "#large-stage"), box(page, "#large-picture")
    assert picture["width"] == pytest.approx(stage["width"], abs=1) or picture["height"] == pytest.approx(
        stage["height"], abs=1)  # scaled up to fill its frame, 4:3 kept
    assert picture["width"] > 800 and picture["width"] / picture["height"] == pytest.approx(4 / 3, rel=0.01)
    assert page.eval_on_selector("#large-picture", "i => getComputedStyle(i).imageRendering") == "pixelated"
    # + and - zoom about the centre; the wheel about the pointer; a drag pans; Home fits again
    page.keyboard.press("+")
    page.keyboard.press("+")
    assert zoom_of(page, "#large-stage") == pytest.approx(1.5625, abs=1e-3)
    assert box(page, "#large-picture")["width"] == pytest.approx(picture["width"] * 1.5625, rel=0.01)
    page.keyboard.press("-")
    assert zoom_of(page, "#large-stage") == pytest.approx(1.25, abs=1e-3)
    left = stage["x"] + stage["width"] * 0.25
    page.mouse.move(left, stage["y"] + stage["height"] / 2)
    page.mouse.wheel(0, -400)
    wait_until(page, "() => Number(document.getElementById('large-stage').dataset.zoom) > 2")
    cx, cy = centre_of(page, "#large-stage")
    assert cx < 0.5  # zoomed in at the pointer, left of the centre: the view moved left
    page.mouse.down()
    page.mouse.move(left + 100, stage["y"] + stage["height"] / 2 + 40, steps=4)
    page.mouse.up()
    panned = centre_of(page, "#large-stage")
    assert panned[0] < cx and panned[1] < cy  # dragged right and down: the view shows more left, above
    assert not page.is_hidden("#large")  # a drag does not close it
    # the arrows show the next picture at the same zoom
    page.keyboard.press("ArrowRight")
    assert page.inner_text("#large-id") == "g0001-02" and zoom_of(page, "#large-stage") > 2
    page.keyboard.press("Home")
    assert zoom_of(page, "#large-stage") == 1 and centre_of(page, "#large-stage") == (0.5, 0.5)
    page.keyboard.press("ArrowLeft")
    assert page.inner_text("#large-id") == "g0001-01"
    # f: fullscreen, and again: back
    page.keyboard.press("f")
    assert wait_until(page, "() => document.fullscreenElement && document.fullscreenElement.id") == "large"
    page.keyboard.press("f")
    wait_until(page, "() => document.fullscreenElement === null")
    page.keyboard.press("Escape")
    assert page.is_hidden("#large")
    assert errors == []


def test_the_large_view_smooths_a_final_picture_and_keeps_a_draft_s_pixels(studio_run: Layout,
                                                                         browser: Browser) -> None:
    from terravolve.render.manifest import ManifestEntry, RenderStatus, write_render_manifest
    from terravolve.studio.server import serving_in_thread, studio_url

    write_render_manifest(studio_run, 1, [ManifestEntry("g0001-00", RenderStatus.RENDERED, 1.0, "draft"),
                                          ManifestEntry("g0001-01", RenderStatus.RENDERED, 1.0, "final")])
    with serving_in_thread(create_app(studio_run, TOKEN)) as port:
        page, errors = opened(browser, studio_url("127.0.0.1", port, TOKEN))
        page.wait_for_selector("#card-g0001-15 img")
        page.keyboard.press("Enter")  # g0001-00 (the first selected), a draft
        shown = ("() => { const i = document.getElementById('large-picture'); return i.complete && i.naturalWidth > 0 && "
                 "document.getElementById('large-id').textContent + ' ' + getComputedStyle(i).imageRendering; }")
        wait_until(page, f"() => ({shown})() === 'g0001-00 pixelated'")
        page.keyboard.press("ArrowRight")  # g0001-01, final: scaled smoothly
        wait_until(page, f"() => ({shown})() === 'g0001-01 auto'")
        page.keyboard.press("ArrowRight")  # g0001-02: no quality recorded, shown as a draft
        wait_until(page, f"() => ({shown})() === 'g0001-02 pixelated'")
        assert box(page, "#large-picture")["width"] > 800
        assert errors == []


def test_the_question_mark_lists_every_key_and_the_help_folds_away(served: str, browser: Browser) -> None:
    page, errors = opened(browser, served)
    page.wait_for_selector("#card-g0001-15 img")
    assert page.is_hidden("#keys") and page.eval_on_selector("details.help", "d => !d.open")
    page.keyboard.press("?")
    assert page.is_visible("#keys")
    listed = page.inner_text("#keys")
    for key in ["Enter", "Escape", "Shift", "Ctrl", "Home", "?", "← → ↑ ↓"]:
        assert key in listed, key
    for key in "fkgcu0+−":
        assert re.search(rf"(^|\s){re.escape(key)}(\s|,|$)", listed), key
    page.keyboard.press("Escape")
    assert page.is_hidden("#keys")
    page.click("#keys-open")
    assert page.is_visible("#keys")
    page.keyboard.press("?")
    assert page.is_hidden("#keys")
    page.click("details.help summary")
    assert "Rank the best few" in page.inner_text("details.help")
    assert errors == []


def test_a_comparison_zooms_and_pans_both_sides_together(served: str, browser: Browser) -> None:
    page, errors = opened(browser, served.replace("/?token=", "/compare?a=g0001-00&b=g0001-03&token="))
    wait_until(page, "() => [...document.querySelectorAll('.compare img')].every(i => i.naturalWidth > 0)")
    assert box(page, "#stage-1 img")["width"] == pytest.approx(box(page, "#stage-2 img")["width"], abs=1)
    left = box(page, "#stage-1")
    page.mouse.move(left["x"] + left["width"] * 0.7, left["y"] + left["height"] * 0.6)
    page.mouse.wheel(0, -500)
    wait_until(page, "() => Number(document.getElementById('stage-1').dataset.zoom) > 2")
    assert zoom_of(page, "#stage-1") == zoom_of(page, "#stage-2")
    assert centre_of(page, "#stage-1") == centre_of(page, "#stage-2") != (0.5, 0.5)
    right = box(page, "#stage-2")
    before = centre_of(page, "#stage-2")
    page.mouse.move(right["x"] + right["width"] / 2, right["y"] + right["height"] / 2)
    page.mouse.down()
    page.mouse.move(right["x"] + right["width"] / 2 + 60, right["y"] + right["height"] / 2, steps=3)
    page.mouse.up()
    assert centre_of(page, "#stage-1") == centre_of(page, "#stage-2") and centre_of(page, "#stage-1")[0] < before[0]
    for side in ("#stage-1 img", "#stage-2 img"):  # the same spot of each, at the same place on the page
        assert box(page, side)["width"] == pytest.approx(box(page, "#stage-1 img")["width"], abs=1)
        assert box(page, side)["x"] - box(page, side.split()[0])["x"] == pytest.approx(
            box(page, "#stage-1 img")["x"] - left["x"], abs=1)
    page.keyboard.press("-")
    page.keyboard.press("Home")
    assert zoom_of(page, "#stage-1") == zoom_of(page, "#stage-2") == 1
    page.keyboard.press("f")
    assert wait_until(page, "() => document.fullscreenElement && document.fullscreenElement.id") == "compare"
    assert errors == []


def test_the_keepers_page_plays_the_fly_overs(studio_run: Layout, browser: Browser) -> None:
    import numpy as np

    from terravolve.core.images import write_png
    from terravolve.export.flyover import encode_mp4
    from terravolve.rank.favourites import keep
    from terravolve.studio.server import serving_in_thread, studio_url

    frames = []
    for index in range(6):  # a real H.264 video, as export --flyover writes it, of painted frames
        frame = studio_run.exports_dir / "frames" / f"frame-{index:04d}.png"
        frame.parent.mkdir(parents=True, exist_ok=True)
        pixels = np.zeros((48, 64, 3), np.uint8)
        pixels[:, :, 2] = 40 * index
        write_png(frame, pixels)
        frames.append(frame)
    movie = studio_run.flyover_file("g0001-04", (64, 48), "draft", 0.5, 12)
    encode_mp4(frames, movie, 12)
    keep(studio_run, ["g0001-04"])
    with serving_in_thread(create_app(studio_run, TOKEN)) as port:
        page, errors = opened(browser, studio_url("127.0.0.1", port, TOKEN).replace("/?", "/keepers?"))
        page.wait_for_selector("video")
        assert movie.name in page.inner_text(".flyovers")
        size = wait_until(page, "() => { const v = document.querySelector('video'); "
                                "return v.readyState >= 1 && [v.videoWidth, v.videoHeight, v.duration]; }")
        assert size[:2] == [64, 48] and size[2] == pytest.approx(0.5, abs=0.1)
        assert page.get_attribute(f"#keeper-g0001-04 a[href='#flyover-{movie.name}']", "href") is not None
        assert errors == []


def test_two_studios_never_send_the_browser_to_the_other(studio_run: Layout, fresh: Layout,
                                                         browser: Browser) -> None:
    logs = [studio_run.root.parent / f"studio-{n}.log" for n in range(3)]
    first, first_line = start_studio(studio_run.root, logs[0])
    try:
        url = re.search(r"http://\S+", first_line)
        assert url is not None, first_line
        port = int(url[0].split(":")[2].split("/")[0])
        # the port asked for is busy: one line, and no address of another studio
        refused, line = start_studio(fresh.root, logs[1], "--port", str(port))
        assert refused.returncode == 1 and line == ""
        assert logs[1].read_text().strip() == (f"terravolve: error: port {port} on 127.0.0.1 is in use (another studio?): "
                                "give another with --port, or --port 0 for any free one")
        # no port asked for: the next free one, said so, with its own address
        second, second_line = start_studio(fresh.root, logs[2])
        try:
            other = re.search(r"http://\S+", second_line)
            assert other is not None and other[0] != url[0], second_line
            if port == 8765:
                assert "port 8765 is in use (another studio?); this one listens on" in logs[2].read_text()
            for address, run in ((url[0], studio_run), (other[0], fresh)):
                page = browser.new_page()
                page.goto(address)
                assert run.root.resolve().name in page.title() and page.locator("#grid").count() == 1
                page.close()
        finally:
            second.terminate()
            second.wait(30)
    finally:
        first.terminate()
        first.wait(30)
    assert all("leaked" not in log.read_text() for log in logs)


def test_the_first_page_comes_without_a_redirect_and_shows_its_own_address(served: str, browser: Browser) -> None:
    page = browser.new_page(viewport=VIEWPORT)  # type: ignore[arg-type]
    response = page.goto(served)  # /?token=…, as the studio prints it
    assert response is not None and response.status == 200 and response.request.redirected_from is None
    wait_until(page, "() => location.pathname === '/generation/1' && location.search === ''")
    assert page.locator("#grid .card").count() == 16
    page.reload()  # the address shown is the page's own: it comes again, with the cookie
    assert page.url.endswith("/generation/1") and page.locator("#grid .card").count() == 16
    page.goto(served.replace("/?token=", "/compare?a=g0001-00&b=g0001-03&token="))
    wait_until(page, "() => location.pathname === '/compare' && location.search === '?a=g0001-00&b=g0001-03'")
    page.reload()
    assert page.locator(".compare img").count() == 2


def test_a_genome_page_shows_its_picture_large(served: str, browser: Browser) -> None:
    page, errors = opened(browser, served.replace("/?token=", "/genome/g0001-03?token="))
    page.wait_for_selector("#genome-picture")
    page.keyboard.press("Enter")
    wait_until(page, "() => document.getElementById('large-picture').naturalWidth > 0")
    assert box(page, "#large-picture")["width"] > 800 and page.inner_text("#large-id") == "g0001-03"
    page.keyboard.press("+")
    assert zoom_of(page, "#large-stage") == pytest.approx(1.25, abs=1e-3)
    page.keyboard.press("Escape")
    assert page.is_hidden("#large") and errors == []




#: Reports the count of pictures the breed's strip shows, at each change (window.reportStrip).
WATCH_STRIP = """document.addEventListener("DOMContentLoaded", () => {
  const strip = document.getElementById("breeding-pictures");
  new MutationObserver(() => window.reportStrip(strip.querySelectorAll("img[src]").length))
    .observe(strip, {childList: true, subtree: true, attributes: true});
});"""


@pytest.mark.povray
def test_ranks_are_frozen_while_a_breed_runs_and_its_pictures_show_as_they_come(tmp_path: Path,
                                                                               browser: Browser) -> None:
    from terravolve.rank.ranking import generation_ranking
    from terravolve.render.settings import RenderSettings
    from terravolve.run.settings import init_run
    from terravolve.studio.server import serving_in_thread, studio_url

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 6, 5)
    one_at_a_time = RenderSettings(size=(32, 24), quality="draft", jobs=1)
    with serving_in_thread(create_app(layout, TOKEN, one_at_a_time)) as port:
        counts: list[int] = []
        page = browser.new_page(viewport=VIEWPORT)  # type: ignore[arg-type]
        page.expose_function("reportStrip", counts.append)
        page.add_init_script(WATCH_STRIP)
        page.goto(studio_url("127.0.0.1", port, TOKEN))
        page.wait_for_selector("#card-g0000-05")
        page.keyboard.press("ArrowRight")
        page.keyboard.press("1")
        page.wait_for_selector('#card-g0000-01[data-user-rank="1"]')
        page.click("#breed-next")
        wait_until(page, "() => document.body.dataset.frozen === '0'")
        assert page.is_visible("#frozen-note")
        assert page.eval_on_selector_all(".rank-buttons button", "bs => bs.every(b => b.disabled)")
        page.keyboard.press("ArrowRight")
        page.keyboard.press("2")  # refused: the breed reads the ranking as it was when it started
        page.wait_for_selector(".problem:has-text('frozen')")
        assert generation_ranking(layout, 0).person_ranked == ("g0000-01",)
        page.wait_for_url("**/generation/1", timeout=180_000)
        page.wait_for_selector("#card-g0001-05")
    shown = [count for count in counts if count]
    assert shown and shown[0] < 6 and max(shown) >= shown[0], counts  # the first ones before the last
    assert layout.bred_ranking_file(0).is_file() and len(layout.pictures_by_id(1)) == 6


def test_a_quiet_studio_prints_its_address_alone(fresh: Layout) -> None:
    process, line = start_studio(fresh.root, fresh.root.parent / "studio-quiet.log", "-q", "--port", "0")
    try:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/\?token=\S+\n", line), line
    finally:
        process.terminate()
        process.wait(60)
