"""Tests of terravolve.studio: the token, pictures by id, ranking through ranking.txt, breeding, a browser."""

from __future__ import annotations

import html

import shutil
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from starlette.testclient import TestClient

from terravolve.paths import Layout
from terravolve.ranking import generation_ranking
from terravolve.studio.app import TOKEN_HEADER, create_app
from report_helpers import make_report_run
from conftest import find_chromium

TOKEN = "test-token"
LATEST = 1


@pytest.fixture(scope="module")
def painted(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    """Two generations of 16 painted, scored pictures (no POV-Ray); generation 1 is not bred from."""
    return make_report_run(tmp_path_factory.mktemp("studio") / "run", population=16, generations=2)


@pytest.fixture
def run(painted: Layout, tmp_path: Path) -> Layout:
    target = tmp_path / "run"
    shutil.copytree(painted.root, target)
    return Layout(target)


@pytest.fixture
def client(run: Layout) -> Iterator[TestClient]:
    with TestClient(create_app(run, TOKEN), base_url="http://127.0.0.1") as client:
        yield client


@pytest.fixture
def authed(client: TestClient) -> TestClient:
    assert client.get(f"/?token={TOKEN}").status_code == 200  # follows to the latest generation, sets the cookie
    return client


def post(client: TestClient, url: str, data: dict[str, object]) -> dict[str, object]:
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


def test_a_post_needs_the_token_in_its_header_not_only_the_cookie(authed: TestClient, run: Layout) -> None:
    assert authed.post("/generation/1/rank", json={"action": "place", "id": "g0001-03", "place": 1}).status_code == 403
    assert not run.ranking_file(1).exists()
    assert authed.post("/breed", json={"kind": "next"}).status_code == 403


@pytest.mark.parametrize("url", ["/generation/1/rank", "/breed", "/breed/stop"])
def test_state_changes_refuse_get(authed: TestClient, url: str) -> None:
    assert authed.get(url).status_code == 405


@pytest.mark.parametrize("gid", ["..%2F..%2Fgenomes%2Frun.toml", "%2E%2E%2Fgenomes", "g0001-00.png", "%2Fetc%2Fpasswd",
                                 "g0009-00", "g0001-99", "1-g0001-00"])
def test_pictures_are_served_by_id_only(authed: TestClient, gid: str) -> None:
    response = authed.get(f"/picture/{gid}")
    assert response.status_code == 404
    assert authed.get(f"/genome/{gid}").status_code == 404


def test_a_picture_is_served_with_caching_headers(authed: TestClient, run: Layout) -> None:
    page = authed.get("/generation/1").text
    src = page.split('<img src="', 1)[1].split('"', 1)[0].replace("&amp;", "&")
    assert src.startswith("/picture/g0001-00?v=")
    response = authed.get(src)
    assert response.status_code == 200 and response.headers["content-type"] == "image/png"
    assert "immutable" in response.headers["cache-control"]
    assert response.content == run.picture_file("g0001-00").read_bytes()


# -- ranking -------------------------------------------------------------------------------------

def test_ranking_writes_ranking_txt_as_terravolve_rank_does(authed: TestClient, run: Layout) -> None:
    for gid, place in (("g0001-05", 1), ("g0001-02", 2), ("g0001-09", 3), ("g0001-02", 1)):
        answer = post(authed, "/generation/1/rank", {"action": "place", "id": gid, "place": place})
        assert answer["status"] == 200, answer
    assert generation_ranking(run, 1).user_ranked == ("g0001-02", "g0001-05", "g0001-09")
    assert answer["user"] == {"g0001-02": 1, "g0001-05": 2, "g0001-09": 3}
    answer = post(authed, "/generation/1/rank", {"action": "remove", "id": "g0001-05"})
    assert generation_ranking(run, 1).user_ranked == ("g0001-02", "g0001-09")
    post(authed, "/generation/1/rank", {"action": "undo"})
    post(authed, "/generation/1/rank", {"action": "undo"})
    assert generation_ranking(run, 1).user_ranked == ("g0001-05", "g0001-02", "g0001-09")


def test_a_rename_in_the_file_manager_shows_on_reload(authed: TestClient, run: Layout) -> None:
    post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-04", "place": 1})
    picture = run.picture_file("g0001-11")
    picture.rename(picture.with_name("2-g0001-11.png"))
    page = authed.get("/generation/1").text
    card = page.split('id="card-g0001-11"', 1)[1].split("</li>", 1)[0]
    assert 'data-user-rank="2"' in card and "/picture/g0001-11?v=" in card
    answer = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-07", "place": 3})
    assert answer["user"] == {"g0001-04": 1, "g0001-11": 2, "g0001-07": 3}


def test_conflicts_are_shown_as_the_command_line_reports_them(authed: TestClient, run: Layout) -> None:
    post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-04", "place": 1})
    picture = run.picture_file("g0001-11")
    picture.rename(picture.with_name("1-g0001-11.png"))
    page = authed.get("/generation/1").text
    assert "terravolve: error: " in page and "2 genomes have rank 1 (g0001-04, g0001-11)" in page
    before = run.ranking_file(1).read_bytes()
    answer = post(authed, "/generation/1/rank", {"action": "place", "id": "g0001-06", "place": 2})
    assert answer["status"] == 409 and str(answer["error"][0]).startswith("terravolve: error: ")
    assert run.ranking_file(1).read_bytes() == before


def test_a_generation_bred_from_cannot_be_ranked_again(authed: TestClient, run: Layout) -> None:
    answer = post(authed, "/generation/0/rank", {"action": "place", "id": "g0000-01", "place": 1})
    assert answer["status"] == 409 and "bred from already" in str(answer["error"])


def test_the_genes_page_marks_differences_from_the_parents(authed: TestClient, run: Layout) -> None:
    from terravolve.genome_xml import read_genome

    child = next(read_genome(p) for p in run.genome_files(1) if read_genome(p).origin.kind == "bred")
    page = authed.get(f"/genome/{child.id}").text
    for parent in child.origin.parents:
        assert f'href="/genome/{parent}"' in page
        parent_page = authed.get(f"/genome/{parent}").text
        assert f'href="/genome/{child.id}"' in parent_page  # a child link back
    assert page.count("<tr") == 21 and ('class="differs"' in page)
    assert authed.get(f"/compare?a={child.id}&b={child.origin.parents[0]}").status_code == 200


# -- breeding ------------------------------------------------------------------------------------

def test_a_second_breed_is_refused_while_one_runs(authed: TestClient, monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()

    def slow_next(*args: object, **kwargs: object) -> int:
        release.wait(10)
        return 2

    monkeypatch.setattr("terravolve.studio.jobs.next_generation", slow_next)
    assert post(authed, "/breed", {"kind": "next"})["status"] == 202
    refused = post(authed, "/breed", {"kind": "autopilot", "generations": 2, "measure": "gcf"})
    assert refused["status"] == 409 and "is running" in str(refused["error"])
    assert authed.get("/breed/state").json()["running"] is True
    release.set()
    authed.app.state.breeder.join(10)  # type: ignore[attr-defined]
    state = authed.get("/breed/state").json()
    assert state["running"] is False and state["result"] == 2 and state["error"] == []


def test_a_breed_error_is_shown_with_the_cli_message(authed: TestClient, run: Layout,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from terravolve.scores import score_generation

    # the painted pictures stand for renders: score them, never call POV-Ray
    monkeypatch.setattr("terravolve.evolve.render_and_score",
                        lambda layout, generation, measure, *args, **kwargs: score_generation(layout, generation, measure))
    assert post(authed, "/breed", {"kind": "next"})["status"] == 202
    authed.app.state.breeder.join(60)  # type: ignore[attr-defined]
    state = authed.get("/breed/state").json()
    assert state["running"] is False and state["result"] is None
    assert state["error"] == [f"terravolve: error: {run.render_dir(1)}: generation 1 is not ranked: "
                              "rename its best pictures 1-<id>.png, 2-…, tag them rank1…, or list ids in "
                              "ranking.txt; or let a measure decide (--measure gcf; in make: MEASURE=gcf)"]


# -- in a real browser ---------------------------------------------------------------------------

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def chromium() -> str:
    return find_chromium("studio")


@pytest.fixture
def served(run: Layout) -> Iterator[str]:
    """The studio of ``run`` on a free loopback port, served by uvicorn in a thread; yields its address."""
    from terravolve.studio.server import serving_in_thread, studio_url

    with serving_in_thread(create_app(run, TOKEN)) as port:
        yield studio_url("127.0.0.1", port, TOKEN)


def test_ranking_by_keys_and_clicks_in_a_browser(served: str, run: Layout) -> None:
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
            assert generation_ranking(run, 1).user_ranked == ("g0001-01", "g0001-03", "g0001-08")
            page.keyboard.press("u")
            page.wait_for_selector('#card-g0001-08[data-user-rank=""]')
            assert generation_ranking(run, 1).user_ranked == ("g0001-01", "g0001-03")
            picture = run.picture_file("g0001-12")
            picture.rename(picture.with_name("3-g0001-12.png"))
            page.reload()
            page.wait_for_selector('#card-g0001-12[data-user-rank="3"]')
            assert page.eval_on_selector("#card-g0001-12 img", "i => i.complete && i.naturalWidth > 0")
        finally:
            browser.close()


def test_the_page_says_how_far_the_measures_agree_with_the_person(authed: TestClient, run: Layout) -> None:
    from terravolve.ranking import write_user_ranking

    assert "Kendall" not in authed.get("/generation/1").text  # nothing ranked by a person yet
    for generation in (0, 1):
        write_user_ranking(run, generation, run.genome_ids(generation)[:3])
    page = html.unescape(authed.get("/generation/1").text)
    assert "Over the 2 generations you ranked, the measures agree with you (Kendall's τ" in page
    assert "gcf τ = " in page and "your taste model, predicting each from the others: τ = " in page


def test_the_gene_rows_hold_a_profile_s_extra_genes_compared_by_name() -> None:
    from terravolve.genome import random_genomes
    from terravolve.profile import load_profile
    from terravolve.studio.views import gene_rows

    child, parent = random_genomes(load_profile("explorer"), 1, 2, seed=3)
    paper = random_genomes(load_profile("experiment1"), 0, 1, seed=3)[0]
    rows = gene_rows(child, [(parent.id, parent), (paper.id, paper)])
    assert [r.name for r in rows] == list(child.gene_names)
    height = rows[-1]
    assert height.name == "camera_height" and height.unit == "m" and height.code == child.code("camera_height")
    assert height.parents[0].code == parent.code("camera_height")
    assert height.parents[1].code is None and not height.parents[1].differs  # experiment1 has no such gene
