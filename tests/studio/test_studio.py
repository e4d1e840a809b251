"""Tests of terravolve.studio: the token, pictures by id, ranking through ranking.txt, breeding, a browser."""

from __future__ import annotations

import html
import os
import shutil
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
from click.testing import CliRunner
from starlette.testclient import TestClient

from terravolve.core.paths import Layout
from terravolve.rank.ranking import generation_ranking
from terravolve.render.settings import RenderSettings
from terravolve.studio.app import TOKEN_HEADER, create_app
from tests.helpers.studio import CHROMIUM_ARGS, TOKEN, chromium, wait_until

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

LATEST = 1


def post(client: TestClient, url: str, data: Mapping[str, object]) -> dict[str, Any]:
    """The JSON answer of a POST with the token, and its status code under "status"."""
    response = client.post(url, json=data, headers={TOKEN_HEADER: TOKEN})
    return {"status": response.status_code, **response.json()}


# -- the token and what is served ----------------------------------------------------------------

@pytest.mark.parametrize("url", ["/", "/generation/1", "/genome/g0001-00", "/picture/g0001-00",
                                 "/static/studio.js", "/breed/state"])
def test_every_page_needs_the_token(client: TestClient, url: str) -> None:
    assert client.get(url).status_code == 403
    assert client.get(url, params={"token": "wrong"}).status_code == 403
    assert client.get(url, params={"token": TOKEN}, follow_redirects=False).status_code in (200, 303)


def test_the_token_sets_a_cookie_that_serves_later_pages(authed: TestClient) -> None:
    page = authed.get("/generation/1")
    assert page.status_code == 200 and page.headers["cache-control"] == "no-store"
    assert page.text.count('class="card') == 16
    assert "frame-ancestors 'none'" in page.headers["content-security-policy"]


def test_a_post_needs_the_token_in_its_header_not_only_the_cookie(authed: TestClient, studio_run: Layout) -> None:
    assert authed.post("/generation/1/rank", json={"action": "place", "id": "g0001-03", "place": 1}).status_code == 403
    assert not studio_run.person_ranking_file(1).exists()
    assert authed.post("/breed", json={"kind": "next"}).status_code == 403


@pytest.mark.parametrize("url", ["/generation/1/rank", "/breed", "/breed/stop", "/keep"])
def test_state_changes_refuse_get(authed: TestClient, url: str) -> None:
    assert authed.get(url).status_code == 405


@pytest.mark.parametrize("gid", ["..%2F..%2Fgenomes%2Frun.toml", "%2E%2E%2Fgenomes", "g0001-00.png", "%2Fetc%2Fpasswd",
                                 "g0009-00", "g0001-99", "1-g0001-00"])
def test_pictures_are_served_by_id_only(authed: TestClient, gid: str) -> None:
    response = authed.get(f"/picture/{gid}")
    assert response.status_code == 404
    assert authed.get(f"/genome/{gid}").status_code == 404


def card_sources(page: str, gid: str) -> tuple[str, str]:
    """The sheet of thumbnails and the picture addresses of a card of the page."""
    card = page.split(f'id="card-{gid}"', 1)[1].split("</li>", 1)[0]
    picture = card.split('data-src="', 1)[1].split('"', 1)[0]
    sheet = card.split('<img src="', 1)[1].split('"', 1)[0]
    return html.unescape(sheet), html.unescape(picture)


def page_with_sheets(client: TestClient, url: str, layout: Layout, generation: int) -> str:
    """The page once its sheets are made: the first view of a sheet not made yet shows the
    pictures themselves (never waiting for it) and has it made in the background."""
    import time

    first = client.get(url).text
    deadline = time.monotonic() + 60
    while "/sheet/" not in (page := client.get(url).text):
        assert time.monotonic() < deadline, "the sheet was never made"
        time.sleep(0.1)
    assert "/sheet/" not in first or first == page
    return page


def card_cell(page: str, gid: str) -> tuple[int, int]:
    """The column and row of the sheet a card shows."""
    card = page.split(f'id="card-{gid}"', 1)[1].split("</li>", 1)[0]
    classes = card.split('<span class="thumb ', 1)[1].split('"', 1)[0].split()
    return (int(next(c for c in classes if c.startswith("cell-c"))[6:]),
            int(next(c for c in classes if c.startswith("cell-r"))[6:]))


def test_a_picture_is_served_with_caching_headers(authed: TestClient, studio_run: Layout) -> None:
    _, src = card_sources(authed.get("/generation/1").text, "g0001-00")
    assert src.startswith("/picture/g0001-00?v=")
    response = authed.get(src)
    assert response.status_code == 200 and response.headers["content-type"] == "image/png"
    assert "immutable" in response.headers["cache-control"] and response.headers["last-modified"]
    assert response.content == studio_run.picture_file("g0001-00").read_bytes()
    again = authed.get(src, headers={"If-None-Match": response.headers["etag"]})
    assert again.status_code == 304 and again.content == b""
    unversioned = authed.get("/picture/g0001-00")
    assert unversioned.status_code == 200 and "immutable" not in unversioned.headers["cache-control"]


def test_a_generation_s_thumbnails_come_in_one_sheet_made_once(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.core.images import read_rgb8, write_png
    from terravolve.model.genome_xml import read_genome
    from tests.helpers.report import landscape

    page = page_with_sheets(authed, "/generation/1", studio_run, 1)
    sheets = {card_sources(page, gid)[0] for gid in studio_run.genome_ids(1)}
    assert len(sheets) == 1 and next(iter(sheets)).startswith("/sheet/1/0?v=")  # 16 pictures: one request
    sheet = sheets.pop()
    response = authed.get(sheet)
    assert response.status_code == 200 and response.headers["content-type"] == "image/jpeg"
    assert "immutable" in response.headers["cache-control"]
    assert authed.get(sheet, headers={"If-None-Match": response.headers["etag"]}).status_code == 304
    [made] = studio_run.sheet_files(1, 0)
    assert made.read_bytes() == response.content
    written = made.stat().st_mtime_ns
    assert authed.get(sheet).content == response.content and made.stat().st_mtime_ns == written
    # each card's cell holds its own picture (64x48 here: cells of 64x48), colours close; the cells differ
    pixels = read_rgb8(made).astype(int)
    assert pixels.shape == (4 * 48, 4 * 64, 3)
    means = {gid: read_rgb8(studio_run.picture_file(gid)).astype(int).mean(axis=(0, 1))
             for gid in studio_run.genome_ids(1)}
    for gid in studio_run.genome_ids(1):
        column, row = card_cell(page, gid)
        assert (column, row) == (int(gid[-2:]) % 4, int(gid[-2:]) // 4)
        cell = pixels[row * 48:(row + 1) * 48, column * 64:(column + 1) * 64].mean(axis=(0, 1))
        nearest = min(means, key=lambda other: abs(means[other] - cell).max())
        assert nearest == gid and abs(means[gid] - cell).max() < 10, gid
    # a picture rendered again: a new address, a new sheet, the old one gone
    genome = read_genome(studio_run.genome_file("g0001-05"))
    write_png(studio_run.picture_file("g0001-02"), landscape(genome))
    new_sheet, _ = card_sources(page_with_sheets(authed, "/generation/1", studio_run, 1), "g0001-02")
    assert new_sheet != sheet
    assert authed.get(new_sheet).content != response.content
    assert studio_run.sheet_files(1, 0) != [made] and not made.exists()
    # no generation, no sheet there, or not a number: 404
    assert authed.get("/sheet/7/0").status_code == 404 and authed.get("/sheet/1/1").status_code == 404
    assert authed.get("/sheet/1/..%2F..").status_code == 404


def test_a_page_never_waits_for_a_sheet_cards_show_their_pictures_until_it_is_made(client: TestClient,
                                                                                 studio_run: Layout) -> None:
    first = client.get(f"/generation/1?token={TOKEN}").text  # the studio's first request: no sheet yet
    assert not studio_run.sheet_files(1, 0) or "/sheet/" not in first
    shown = {card_sources(first, gid)[0] for gid in studio_run.genome_ids(1)}
    assert shown == {card_sources(first, gid)[1] for gid in studio_run.genome_ids(1)}  # each its picture
    page = page_with_sheets(client, "/generation/1", studio_run, 1)  # made in the background meanwhile
    assert len({card_sources(page, gid)[0] for gid in studio_run.genome_ids(1)}) == 1


def test_thumbnails_are_made_once_and_again_for_a_new_picture(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.core.images import read_rgb8, write_png
    from terravolve.model.genome_xml import read_genome
    from terravolve.studio.views import thumbnail_url
    from tests.helpers.report import landscape

    thumb = thumbnail_url("g0001-02", studio_run.picture_file("g0001-02"))
    assert thumb is not None
    response = authed.get(thumb)
    assert response.status_code == 200 and response.headers["content-type"] == "image/jpeg"
    assert response.content[:3] == b"\xff\xd8\xff" and "immutable" in response.headers["cache-control"]
    assert authed.get(thumb, headers={"If-None-Match": response.headers["etag"]}).status_code == 304
    [made] = studio_run.thumbnail_files("g0001-02")
    assert made.read_bytes() == response.content
    written = made.stat().st_mtime_ns
    assert authed.get(thumb).content == response.content and made.stat().st_mtime_ns == written
    # the thumbnail looks like the picture: the same size here (64x48), colours close
    thumb_pixels = read_rgb8(made).astype(int)
    picture_pixels = read_rgb8(studio_run.picture_file("g0001-02")).astype(int)
    assert thumb_pixels.shape == picture_pixels.shape
    assert abs(thumb_pixels.mean(axis=(0, 1)) - picture_pixels.mean(axis=(0, 1))).max() < 6
    # rendered again (another picture): a new address, a new thumbnail, the old one gone
    genome = read_genome(studio_run.genome_file("g0001-05"))
    write_png(studio_run.picture_file("g0001-02"), landscape(genome))
    new_thumb = thumbnail_url("g0001-02", studio_run.picture_file("g0001-02"))
    assert new_thumb is not None and new_thumb != thumb
    assert authed.get(new_thumb).content != response.content
    assert len(studio_run.thumbnail_files("g0001-02")) == 1 and not made.exists()


def test_static_files_carry_their_content_version(authed: TestClient) -> None:
    page = authed.get("/generation/1").text
    src = page.split('<script src="', 1)[1].split('"', 1)[0]
    assert src.startswith("/static/studio.js?v=")
    response = authed.get(src)
    assert response.status_code == 200 and "immutable" in response.headers["cache-control"]
    assert "placeOfKey" in response.text


def test_keep_and_unkeep_write_keep_txt_through_keepers(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.rank.favourites import read_favourites

    assert authed.post("/keep", json={"id": "g0001-03", "keep": True}).status_code == 403  # cookie only
    assert post(authed, "/keep", {"id": "g0001-03", "keep": True})["kept"] is True
    assert post(authed, "/keep", {"id": "g0000-07", "keep": True})["keepers"] == ["g0001-03", "g0000-07"]
    assert post(authed, "/keep", {"id": "g0001-03", "keep": False})["kept"] is False
    assert read_favourites(studio_run) == ["g0000-07"]
    for bad in ({"id": "../renders/keep.txt", "keep": True}, {"id": "g0009-00", "keep": True},
                {"id": "g0001-01", "keep": "yes"}):
        assert post(authed, "/keep", bad)["status"] == 400
    assert 'id="keeper-g0000-07"' in authed.get("/keepers").text


def test_a_damaged_keep_txt_is_shown_and_left_as_it_is(authed: TestClient, studio_run: Layout) -> None:
    studio_run.keep_file.write_text("g0001-03\nnot an id\n")
    answer = post(authed, "/keep", {"id": "g0001-04", "keep": True})
    assert answer["status"] == 409
    assert answer["error"] == [f"terravolve: error: {studio_run.keep_file}: line 2: 'not an id' is not a genome id "
                               "(like g0003-07)"]
    assert studio_run.keep_file.read_text() == "g0001-03\nnot an id\n"
    assert "line 2: &#39;not an id&#39; is not a genome id" in authed.get("/keepers").text


def test_exports_are_served_by_name_from_the_listing_only(authed: TestClient, studio_run: Layout) -> None:
    import numpy as np

    from terravolve.core.images import write_png

    assert authed.get("/final/g0001-03").status_code == 404  # no final export yet
    write_png(studio_run.export_file("g0001-03", (64, 48), "final"), np.zeros((48, 64, 3), np.uint8))
    page = authed.get("/genome/g0001-03").text
    assert 'href="/final/g0001-03"' in page and "64x48 final" in page
    final = authed.get("/final/g0001-03").text
    src = html.unescape(final.split('<img src="', 2)[2].split('"', 1)[0])
    assert src.startswith("/export/g0001-03-64x48-final.png?v=")
    assert authed.get(src).content == studio_run.export_file("g0001-03", (64, 48), "final").read_bytes()
    for name in ["..%2Fgenomes%2Frun.toml", "g0001-03-64x48-draft.png", ".work", "g0001-03.png"]:
        assert authed.get(f"/export/{name}").status_code == 404


def test_a_rank_above_nine_is_placed_there(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.rank.ranking import write_person_ranking

    write_person_ranking(studio_run, 1, [f"g0001-{i:02d}" for i in range(12)])
    answer = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-15", "place": 11})
    assert answer["user"]["g0001-15"] == 11 and answer["user"]["g0001-10"] == 12
    assert post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-15", "place": True})["status"] == 400


# -- ranking -------------------------------------------------------------------------------------

def test_ranking_writes_ranking_txt_as_terravolve_rank_does(authed: TestClient, studio_run: Layout) -> None:
    for gid, place in (("g0001-05", 1), ("g0001-02", 2), ("g0001-09", 3), ("g0001-02", 1)):
        answer = post(authed, "/generation/1/rank", {"action": "place", "id": gid, "place": place})
        assert answer["status"] == 200, answer
    assert generation_ranking(studio_run, 1).person_ranked == ("g0001-02", "g0001-05", "g0001-09")
    assert answer["user"] == {"g0001-02": 1, "g0001-05": 2, "g0001-09": 3}
    answer = post(authed, "/generation/1/rank", {"action": "remove", "id": "g0001-05"})
    assert generation_ranking(studio_run, 1).person_ranked == ("g0001-02", "g0001-09")
    post(authed, "/generation/1/rank", {"action": "undo"})
    post(authed, "/generation/1/rank", {"action": "undo"})
    assert generation_ranking(studio_run, 1).person_ranked == ("g0001-05", "g0001-02", "g0001-09")


def test_a_rename_in_the_file_manager_shows_on_reload(authed: TestClient, studio_run: Layout) -> None:
    post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-04", "place": 1})
    picture = studio_run.picture_file("g0001-11")
    picture.rename(picture.with_name("2-g0001-11.png"))
    page = authed.get("/generation/1").text
    card = page.split('id="card-g0001-11"', 1)[1].split("</li>", 1)[0]
    assert 'data-user-rank="2"' in card and "/picture/g0001-11?v=" in card
    answer = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-07", "place": 3})
    assert answer["user"] == {"g0001-04": 1, "g0001-11": 2, "g0001-07": 3}


def test_a_gapped_file_manager_rank_keeps_its_place_while_the_studio_ranks(authed: TestClient,
                                                                          studio_run: Layout) -> None:
    picture = studio_run.picture_file("g0001-05")
    picture.rename(picture.with_name("3-g0001-05.png"))
    for gid, place in (("g0001-02", 1), ("g0001-07", 2), ("g0001-09", 3)):
        answer = post(authed, "/generation/1/rank", {"action": "place", "id": gid, "place": place})
        assert answer["status"] == 200, answer
    assert answer["user"] == {"g0001-02": 1, "g0001-07": 2, "g0001-05": 3, "g0001-09": 4}
    assert generation_ranking(studio_run, 1).person_ranked == ("g0001-02", "g0001-07", "g0001-05", "g0001-09")
    answer = post(authed, "/generation/1/rank", {"action": "remove", "id": "g0001-07"})
    assert answer["status"] == 200 and answer["user"] == {"g0001-02": 1, "g0001-09": 2, "g0001-05": 3}
    moved = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-05", "place": 1})
    assert moved["status"] == 409 and "rank 3 from its picture's name" in str(moved["error"])
    assert post(authed, "/generation/1/rank", {"action": "undo"})["user"] == answer["user"] | {"g0001-07": 2,
                                                                                                "g0001-09": 4}


def test_conflicts_are_shown_as_the_command_line_reports_them(authed: TestClient, studio_run: Layout) -> None:
    post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-04", "place": 1})
    picture = studio_run.picture_file("g0001-11")
    picture.rename(picture.with_name("1-g0001-11.png"))
    page = authed.get("/generation/1").text
    assert "terravolve: error: " in page and "2 genomes have rank 1 (g0001-04, g0001-11)" in page
    before = studio_run.person_ranking_file(1).read_bytes()
    answer = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-06", "place": 2})
    assert answer["status"] == 409 and str(answer["error"][0]).startswith("terravolve: error: ")
    assert studio_run.person_ranking_file(1).read_bytes() == before


def test_a_generation_bred_from_cannot_be_ranked_again(authed: TestClient, studio_run: Layout) -> None:
    answer = post(authed, "/generation/0/rank", {"action": "place", "id": "g0000-01", "place": 1})
    assert answer["status"] == 409 and "bred from already" in str(answer["error"])


def test_the_genes_page_marks_differences_from_the_parents(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.model.genome_xml import read_genome

    child = next(read_genome(p) for p in studio_run.genome_files(1) if read_genome(p).origin.kind == "bred")
    page = authed.get(f"/genome/{child.id}").text
    for parent in child.origin.parents:
        assert f'href="/genome/{parent}"' in page
        parent_page = authed.get(f"/genome/{parent}").text
        assert f'href="/genome/{child.id}"' in parent_page  # a child link back
    genes = page.split('<table class="genes"', 1)[1].split("</table>", 1)[0]
    assert genes.count("<tr") == 21 and ('class="differs"' in genes)
    assert authed.get(f"/compare?a={child.id}&b={child.origin.parents[0]}").status_code == 200


# -- breeding ------------------------------------------------------------------------------------

def test_a_second_breed_is_refused_while_one_runs(authed: TestClient, monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()

    def slow_next(*args: object, **kwargs: object) -> int:
        release.wait(10)
        return 2

    monkeypatch.setattr("terravolve.studio.steps.next_generation", slow_next)
    assert post(authed, "/breed", {"kind": "next"})["status"] == 202
    refused = post(authed, "/breed", {"kind": "autopilot", "generations": 2, "measure": "gcf"})
    assert refused["status"] == 409 and "is running" in str(refused["error"])
    assert authed.get("/breed/state").json()["running"] is True
    release.set()
    authed.app.state.breeder.join(10)  # type: ignore[attr-defined]
    state = authed.get("/breed/state").json()
    assert state["running"] is False and state["result"] == 2 and state["error"] == []


def test_a_finished_breed_has_made_the_new_generation_s_sheet(client: TestClient, studio_run: Layout,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    # no page is opened first (the first view of a generation would have its sheets made)
    states: list[bool] = []

    def bred(*args: object, **kwargs: object) -> int:
        assert not studio_run.sheet_files(1, 0)
        return 1  # stands for the generation a breed made

    monkeypatch.setattr("terravolve.studio.steps.next_generation", bred)
    breeder = client.app.state.breeder  # type: ignore[attr-defined]
    original = breeder.finished

    def finished(number: int) -> None:
        original(number)
        states.append(breeder.state().running)

    breeder.finished = finished
    assert post(client, "/breed", {"kind": "next"})["status"] == 202
    breeder.join(30)
    assert states == [True]  # made while the step still ran: the page it opens finds it made
    assert len(studio_run.sheet_files(1, 0)) == 1 and client.get(f"/breed/state?token={TOKEN}").json()["opens"] == "/generation/1"


def test_a_breed_error_is_shown_with_the_cli_message(authed: TestClient, studio_run: Layout,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from terravolve.score.scores import score_generation

    # the painted pictures stand for renders: score them, never call POV-Ray
    monkeypatch.setattr("terravolve.run.autopilot.render_and_score",
                        lambda layout, generation, measure, *args, **kwargs: score_generation(layout, generation, measure))
    assert post(authed, "/breed", {"kind": "next"})["status"] == 202
    authed.app.state.breeder.join(60)  # type: ignore[attr-defined]
    state = authed.get("/breed/state").json()
    assert state["running"] is False and state["result"] is None
    assert state["error"] == [f"terravolve: error: {studio_run.render_dir(1)}: generation 1 is not ranked: "
                              "rename its best pictures 1-<id>.png, 2-…, tag them rank1…, or list ids in "
                              "ranking.txt; or let a measure decide (terravolve next --measure gcf)"]


# -- in a real browser ---------------------------------------------------------------------------

@pytest.mark.browser
def test_ranking_by_keys_and_clicks_in_a_browser(served: str, studio_run: Layout) -> None:
    browser_path = chromium()
    playwright_api = pytest.importorskip("playwright.sync_api")
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=browser_path, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.goto(served)
            page.wait_for_selector("#card-g0001-15 img")
            loaded = page.eval_on_selector_all(".card img", "imgs => imgs.filter(i => i.complete && i.naturalWidth > 0).length")
            assert loaded == 16
            page.keyboard.press("ArrowRight")  # g0001-01
            page.keyboard.press("1")
            page.wait_for_selector('#card-g0001-01[data-user-rank="1"]')
            page.keyboard.press("ArrowRight")
            page.keyboard.press("ArrowRight")  # g0001-03
            page.keyboard.press("Enter")
            assert page.is_visible("#large") and page.inner_text("#large-id") == "g0001-03"
            page.keyboard.press("2")
            page.wait_for_selector('#card-g0001-03[data-user-rank="2"]')
            page.keyboard.press("Escape")
            assert not page.is_visible("#large")
            page.click('#card-g0001-08 button[data-place="3"]')
            page.wait_for_selector('#card-g0001-08[data-user-rank="3"]')
            assert generation_ranking(studio_run, 1).person_ranked == ("g0001-01", "g0001-03", "g0001-08")
            page.keyboard.press("u")
            page.wait_for_selector('#card-g0001-08[data-user-rank=""]')
            assert generation_ranking(studio_run, 1).person_ranked == ("g0001-01", "g0001-03")
            picture = studio_run.picture_file("g0001-12")
            picture.rename(picture.with_name("3-g0001-12.png"))
            page.reload()
            page.wait_for_selector('#card-g0001-12[data-user-rank="3"]')
            assert page.eval_on_selector("#card-g0001-12 img", "i => i.complete && i.naturalWidth > 0")
        finally:
            browser.close()


def test_the_page_says_how_far_the_measures_agree_with_the_person(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.rank.ranking import write_person_ranking

    assert authed.get("/generation/1/agreement").json() == {"line": None}  # nothing ranked by a person yet
    for generation in (0, 1):
        write_person_ranking(studio_run, generation, studio_run.genome_ids(generation)[:3])
    page = authed.get("/generation/1").text
    assert "Kendall" not in page and 'data-src="/generation/1/agreement"' in page  # fetched once it is shown
    line = authed.get("/generation/1/agreement").json()["line"]
    assert line.startswith("Over the 2 generations you ranked, the measures agree with you (Kendall's τ")
    assert "gcf τ = " in line and "your taste model, predicting each from the others: τ = " in line
    assert authed.get("/generation/9/agreement").status_code == 404


# -- breeding, stopping, keeping and a final export in a real browser, with real renders ----------

TINY_RENDER = ["--size", "32x24", "--quality", "draft", "--jobs", "2"]


def tiny_settings() -> RenderSettings:
    from terravolve.render.settings import RenderSettings

    return RenderSettings(size=(32, 24), quality="draft", jobs=2)


#: Reports every text the breed status shows to the test (window.reportStatus), on every page.
WATCH_STATUS = """document.addEventListener("DOMContentLoaded", () => {
  const status = document.getElementById("breed-status");
  new MutationObserver(() => window.reportStatus(status.textContent))
    .observe(status, {childList: true, characterData: true, subtree: true});
});"""


def watched_page(browser: Browser, url: str) -> tuple[Page, list[str]]:
    """A page at ``url`` whose breed status texts are collected in the list returned."""
    statuses: list[str] = []
    page = browser.new_page()
    page.expose_function("reportStatus", statuses.append)
    page.add_init_script(WATCH_STATUS)
    page.goto(url)
    return page, statuses


@pytest.mark.povray
def test_breed_in_a_browser_shows_progress_then_the_new_generation(fresh: Layout, browser: Browser) -> None:
    from terravolve.studio.server import serving_in_thread, studio_url

    with serving_in_thread(create_app(fresh, TOKEN, tiny_settings())) as port:
        page, statuses = watched_page(browser, studio_url("127.0.0.1", port, TOKEN))
        page.wait_for_selector("#card-g0000-02")
        page.keyboard.press("ArrowRight")  # g0000-01
        page.keyboard.press("1")
        page.wait_for_selector('#card-g0000-01[data-user-rank="1"]')
        page.click("#breed-next")
        page.wait_for_url("**/generation/1", timeout=120_000)
        page.wait_for_selector("#card-g0001-02 img")
        wait_until(page, "() => Array.from(document.querySelectorAll('.card img'))"
                         ".filter(i => i.complete && i.naturalWidth > 0).length === 3")
        assert page.inner_text("h1").startswith("Generation 1")
    assert any(s.startswith("breeding: generation ") and " of 3 pictures" in s for s in statuses), statuses
    assert fresh.latest_generation() == 1 and len(fresh.pictures_by_id(1)) == 3
    assert fresh.bred_ranking_file(0).is_file() and fresh.scores_file(1).is_file()


@pytest.mark.povray
def test_stop_ends_the_autopilot_between_generations_and_it_resumes(fresh: Layout, browser: Browser,
                                                                    runner: CliRunner) -> None:
    from terravolve.cli import cli
    from terravolve.studio.server import serving_in_thread, studio_url

    with serving_in_thread(create_app(fresh, TOKEN, tiny_settings())) as port:
        page, statuses = watched_page(browser, studio_url("127.0.0.1", port, TOKEN))
        page.fill("#autopilot-generations", "1")
        page.select_option("#autopilot-measure", "gcf")
        page.click("#autopilot-start")
        page.click("#breed-stop")  # shown while it runs: it stops once generation 0 is rendered and scored
        wait_until(page, "() => document.getElementById('breed-status').textContent === ''", timeout=120)
        page.wait_for_url("**/generation/0")
        assert page.locator(".problem").count() == 0
    assert any("(stopping)" in s for s in statuses), statuses
    # stopped cleanly: generation 0 rendered and scored, nothing bred, the plan unfinished
    assert fresh.generations() == [0] and len(fresh.pictures_by_id(0)) == 3 and fresh.scores_file(0).is_file()
    assert "finished = false" in fresh.autopilot_file.read_text()
    # stopped by the person: the run is theirs again, and another measure needs no --restart
    result = runner.invoke(cli, ["evolve", "--generations", "1", "--measure", "kolmogorov", *TINY_RENDER, "-q",
                                 "--root", str(fresh.root)])
    assert result.exit_code == 0, result.output
    assert fresh.generations() == [0, 1] and len(fresh.pictures_by_id(1)) == 3
    assert "finished = true" in fresh.autopilot_file.read_text()


@pytest.mark.povray
def test_keep_high_ranks_and_a_final_beside_the_draft_in_a_browser(studio_run: Layout, browser: Browser) -> None:
    from terravolve.rank.favourites import read_favourites
    from terravolve.rank.ranking import write_person_ranking
    from terravolve.studio.server import serving_in_thread, studio_url

    eleven = [f"g0001-{i:02d}" for i in range(11)]
    write_person_ranking(studio_run, 1, eleven)
    with serving_in_thread(create_app(studio_run, TOKEN, tiny_settings())) as port:
        page, statuses = watched_page(browser, studio_url("127.0.0.1", port, TOKEN))
        page.wait_for_selector("#card-g0001-15 img")
        # favourites: k on the selected picture, or its heart; k again takes it off
        page.keyboard.press("k")
        page.wait_for_selector("#card-g0001-00[data-kept]")
        page.click("#card-g0001-12 button.keep")
        page.wait_for_selector("#card-g0001-12[data-kept]")
        assert read_favourites(studio_run) == ["g0001-00", "g0001-12"]
        page.keyboard.press("k")
        page.wait_for_selector("#card-g0001-00:not([data-kept])")
        assert read_favourites(studio_run) == ["g0001-12"]
        # Shift+1 places the selected picture 11th; u undoes it
        page.click("#card-g0001-15 .caption")
        page.keyboard.press("Escape")
        page.keyboard.press("Shift+Digit1")
        page.wait_for_selector('#card-g0001-15[data-user-rank="11"]')
        assert generation_ranking(studio_run, 1).person_ranked == (*eleven[:10], "g0001-15", "g0001-10")
        page.keyboard.press("u")
        page.wait_for_selector('#card-g0001-15[data-user-rank=""]')
        # the keepers page lists the favourite; the genome page renders its final and compares
        page.click("a.keepers-link")
        page.wait_for_selector("#keeper-g0001-12 img")
        page.click("#keeper-g0001-12 a.id")
        page.click("button.export-final")
        page.wait_for_url("**/final/g0001-12", timeout=120_000)
        wait_until(page, "() => Array.from(document.querySelectorAll('.compare img'))"
                         ".filter(i => i.complete && i.naturalWidth > 0).length === 2")
        sizes = page.eval_on_selector_all(".compare img", "imgs => imgs.map(i => [i.naturalWidth, i.naturalHeight])")
        assert sizes == [[64, 48], [32, 24]]
        assert "final export, 32x24" in page.inner_text(".compare")
        page.goto(page.url.replace("/final/g0001-12", "/keepers"))
        assert "g0001-12-32x24-final.png" in page.inner_text("table.exports-table")
    assert any(s.startswith("rendering the final picture") for s in statuses), statuses
    assert studio_run.export_file("g0001-12", (32, 24), "final").is_file()


def test_prepare_makes_a_generations_sheets(studio_run: Layout) -> None:
    from terravolve.studio.pictures import Sheets

    Sheets(studio_run).prepare(1)
    assert [p.name.split(".")[0] for p in studio_run.thumbnails_dir(1).iterdir()] == ["sheet-0"]


def test_the_gene_rows_hold_a_profile_s_extra_genes_compared_by_name() -> None:
    from terravolve.model.genome import random_genomes
    from terravolve.model.profile import load_profile
    from terravolve.studio.views import gene_rows

    child, parent = random_genomes(load_profile("explorer"), 1, 2, seed=3)
    paper = random_genomes(load_profile("experiment1"), 0, 1, seed=3)[0]
    rows = gene_rows(child, [(parent.id, parent), (paper.id, paper)])
    assert [r.name for r in rows] == list(child.gene_names)
    height = rows[-1]
    assert height.name == "camera_height" and height.unit == "m" and height.code == child.code("camera_height")
    assert height.parents[0].code == parent.code("camera_height")
    assert height.parents[1].code is None and not height.parents[1].differs  # experiment1 has no such gene


def test_the_quality_a_picture_was_rendered_in_is_told_by_the_render_manifest(studio_run: Layout) -> None:
    from terravolve.render.manifest import ManifestEntry, RenderStatus, write_render_manifest
    from terravolve.studio.views import rendered_quality

    assert rendered_quality(studio_run, "g0001-03") is None  # painted: no manifest
    for quality in ("draft", "final"):
        write_render_manifest(studio_run, 1, [ManifestEntry("g0001-03", RenderStatus.RENDERED, 1.0, quality),
                                       ManifestEntry("g0001-02", RenderStatus.FAILED, 1.0)])
        assert rendered_quality(studio_run, "g0001-03") == quality
        assert rendered_quality(studio_run, "g0001-02") is None  # no picture made
        assert rendered_quality(studio_run, "g0001-01") is None  # not in the manifest
    studio_run.render_manifest(1).write_text("id\tstatus\tseconds\ng0001-03\trendered\t1.0\n", encoding="utf-8")
    assert rendered_quality(studio_run, "g0001-03") is None  # format 1 records no quality
    studio_run.render_manifest(1).write_bytes(b"\xff not a manifest")
    assert rendered_quality(studio_run, "g0001-03") is None


# -- what the studio serves, and to whom -----------------------------------------------------------

def test_a_link_in_the_run_is_never_served_for_a_picture_thumbnail_or_export(authed: TestClient,
                                                                            studio_run: Layout,
                                                                            tmp_path: Path) -> None:
    import numpy as np

    from terravolve.core.images import write_png

    secret = tmp_path / "secret.png"
    write_png(secret, np.full((48, 64, 3), 200, np.uint8))
    picture = studio_run.picture_file("g0001-01")
    picture.unlink()
    picture.symlink_to(secret)
    export = studio_run.export_file("g0001-02", (64, 48), "final")
    export.parent.mkdir(parents=True, exist_ok=True)
    export.symlink_to(secret)
    hard = studio_run.picture_file("g0001-04")
    hard.unlink()
    os.link(secret, hard)  # a second name of a file outside the run
    for url in ["/picture/g0001-01", "/thumbnail/g0001-01", f"/export/{export.name}",
                "/picture/g0001-04", "/thumbnail/g0001-04"]:
        response = authed.get(url)
        assert response.status_code == 404, url
        assert response.content != secret.read_bytes()
    assert authed.get("/picture/g0001-03").status_code == 200  # a picture of the run still is


def test_two_pictures_naming_one_id_are_told_as_the_command_line_tells_them(authed: TestClient,
                                                                          studio_run: Layout) -> None:
    picture = studio_run.picture_file("g0001-05")
    shutil.copy(picture, studio_run.render_dir(1) / "2-g0001-05.png")
    picture.rename(studio_run.render_dir(1) / "1-g0001-05.png")
    for url in ["/picture/g0001-05", "/thumbnail/g0001-05", "/genome/g0001-05"]:
        response = authed.get(url)
        assert response.status_code == 409, url
        assert "g0001-05" in response.text and "terravolve: error:" in response.text


def test_a_request_for_another_host_name_is_refused_even_with_the_token(client: TestClient) -> None:
    assert client.get(f"/?token={TOKEN}", headers={"host": "evil.example"}).status_code == 403
    assert client.get(f"/?token={TOKEN}", headers={"host": "evil.example:8765"}).status_code == 403
    for host in ["127.0.0.1:8765", "localhost:8765", "[::1]:8765"]:
        assert client.get(f"/?token={TOKEN}", headers={"host": host}, follow_redirects=False).status_code != 403


def test_a_busy_port_fails_on_one_line_before_any_address_is_shown(studio_run: Layout) -> None:
    import socket

    from terravolve.core.errors import BusyError
    from terravolve.studio.server import serve

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        shown: list[str] = []
        with pytest.raises(BusyError, match=f"port {port} on 127.0.0.1 is in use"):
            serve(studio_run, port=port, open_browser=False, echo=shown.append)
        assert shown == []  # no address with a token that would lead to the other studio


def test_the_browser_finds_an_icon(authed: TestClient) -> None:
    icon = authed.get("/favicon.ico")
    assert icon.status_code == 200 and icon.headers["content-type"].startswith("image/svg+xml")
    assert icon.content.startswith(b"<svg")


def test_gene_values_are_shown_to_their_step_with_units(authed: TestClient, studio_run: Layout) -> None:
    import re

    from terravolve.model.genome_xml import read_genome

    genome = read_genome(studio_run.genome_file("g0001-03"))
    page = authed.get("/genome/g0001-03").text
    rows = dict(re.findall(r'<th scope="row">([a-z_]+)</th><td>([-0-9.]+) <span class="dim">', page))
    assert set(rows) == set(genome.gene_names)
    for spec in genome.specs:
        shown, value = rows[spec.name], genome.values[spec.name]
        decimals = len(shown.split(".")[1]) if "." in shown else 0
        assert abs(float(shown) - value) <= max(spec.step, 1e-9) / 2 + 1e-9, spec.name
        assert spec.static or 10 ** -decimals <= spec.step < 10 ** (1 - decimals) or decimals == 0, (spec.name, shown)
    assert 'sun_elevation</th><td>' in page and '<span class="dim">deg</span>' in page  # units shown


def test_a_picture_the_gallery_links_to_is_still_served(authed: TestClient, studio_run: Layout,
                                                        tmp_path: Path) -> None:
    picture = studio_run.picture_file("g0001-06")
    gallery = studio_run.report_picture("g0001-06")
    gallery.parent.mkdir(parents=True, exist_ok=True)
    os.link(picture, gallery)  # what terravolve report makes: one name per id in report/pictures/
    assert authed.get("/picture/g0001-06").content == picture.read_bytes()
    os.link(picture, tmp_path / "elsewhere.png")  # a third name, outside the run: not served
    assert authed.get("/picture/g0001-06").status_code == 404


# -- the first page right after start ------------------------------------------------------------

def test_the_studio_s_connections_send_each_answer_at_once() -> None:
    """Nagle's algorithm is off on every connection the studio's socket accepts (it held each
    answer's last part until the browser's delayed acknowledgement: 40 ms a response)."""
    import asyncio
    import socket

    from terravolve.studio.server import listening_socket

    async def accepted_nodelay() -> int:
        loop = asyncio.get_running_loop()
        found: asyncio.Future[int] = loop.create_future()

        class Accepting(asyncio.Protocol):
            def connection_made(self, transport: asyncio.BaseTransport) -> None:
                found.set_result(transport.get_extra_info("socket").getsockopt(socket.IPPROTO_TCP,
                                                                               socket.TCP_NODELAY))

        server = await loop.create_server(Accepting, sock=listening_socket("127.0.0.1", 0))  # as uvicorn serves it
        _, writer = await asyncio.open_connection(*server.sockets[0].getsockname())
        value = await asyncio.wait_for(found, 30)
        writer.close()
        server.close()
        return value

    assert asyncio.run(accepted_nodelay()) != 0


def test_a_request_answered_in_the_process_goes_through_the_token_check(studio_run: Layout) -> None:
    import asyncio

    from terravolve.studio.server import answer_once

    app = create_app(studio_run, TOKEN)
    assert asyncio.run(answer_once(app, f"/generation/{LATEST}", f"token={TOKEN}")) == 200
    assert asyncio.run(answer_once(app, f"/generation/{LATEST}", "token=wrong")) == 403
    assert asyncio.run(answer_once(app, "/generation/9", f"token={TOKEN}")) == 404


def test_a_started_studio_has_the_latest_sheet_made_before_it_shows_its_address(studio_run: Layout) -> None:
    import re
    import urllib.request

    from tests.helpers.studio import start_studio

    assert studio_run.sheet_files(LATEST, 0) == []
    process, line = start_studio(studio_run.root, studio_run.root.parent / "studio.log", "--port", "0")
    try:
        found = re.search(r"http://(\S+)/\?token=(\S+)", line)
        assert found is not None, line
        [made] = studio_run.sheet_files(LATEST, 0)  # made before the address was printed
        with urllib.request.urlopen(f"http://{found[1]}/generation/{LATEST}?token={found[2]}", timeout=60) as answer:
            page = answer.read().decode()
        version = made.name.split(".")[1]  # sheet-0.<version>.jpg
        assert {card_sources(page, gid)[0] for gid in studio_run.genome_ids(LATEST)} == {f"/sheet/{LATEST}/0?v={version}"}
    finally:
        process.terminate()
        process.wait(60)


def test_cards_after_the_first_sixteen_load_their_pictures_when_scrolled_near(tmp_path: Path) -> None:
    from terravolve.studio.pictures import SHEET_CELLS
    from tests.helpers.report import make_report_run

    layout = make_report_run(tmp_path / "run", population=20, generations=1)
    with TestClient(create_app(layout, TOKEN), base_url="http://127.0.0.1") as client:
        page = client.get(f"/?token={TOKEN}").text
    cards = page.split('<li class="card')[1:]
    assert len(cards) == 20 and SHEET_CELLS == 16
    assert all("<img " in card for card in cards)
    assert ['loading="lazy"' in card for card in cards] == [False] * 16 + [True] * 4
    assert "studio.js" in page and "steering.js" not in page  # no lever on this page: not its script
