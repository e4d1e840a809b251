"""The studio's levers: more like this, a chosen pair, gene locks, a sweep and its pick, a genome
code pasted; the genes table's marks from the recorded origin."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pytest
from starlette.testclient import TestClient

from terravolve.core.paths import Layout
from terravolve.ga.steering import children_of
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.model.sharecode import share_code
from terravolve.run.breeding import read_generation
from terravolve.studio.app import create_app
from tests.helpers.studio import TOKEN

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

HEADERS = {"X-Studio-Token": TOKEN}


def test_the_genes_table_marks_what_the_origin_records(authed: TestClient, studio_run: Layout) -> None:
    """A child whose origin records two changed genes shows two marks, whatever its values."""
    parent = read_genome(studio_run.genome_file("g0001-03"))
    child = children_of(parent, 2, 1, np.random.default_rng(0), strength=0.02)[0]
    changed = [n for n in child.gene_names if child.code(n) != parent.code(n)]
    studio_run.generation_dir(2).mkdir()
    write_genome(child, studio_run.generation_dir(2))
    page = authed.get("/genome/g0002-00").text
    assert page.count('class="mark mark-mutated"') == len(changed) + 1  # and one in the legend
    bred = read_genome(studio_run.genome_file("g0001-05"))  # bred by crossover and one flip on average
    recorded = {name for op in bred.origin.operations if op.name == "mutation"
                for name, _ in (item.split(":") for item in filter(None, (op.param("bits") or "").split(",")))}
    page = authed.get("/genome/g0001-05").text
    assert page.count('class="mark mark-mutated"') == len(recorded) + 1
    assert share_code(bred) in page


def test_locks_from_the_genes_table_are_the_runs(authed: TestClient, studio_run: Layout) -> None:
    answer = authed.post("/locks", json={"gene": "sun_heading", "locked": True}, headers=HEADERS)
    assert answer.json() == {"locked": ["sun_heading"], "error": []}
    assert "sun_heading" in studio_run.locks_file.read_text()
    assert 'data-gene="sun_heading" checked' in authed.get("/genome/g0001-00").text
    unknown = authed.post("/locks", json={"gene": "sea_level", "locked": True}, headers=HEADERS)
    assert unknown.status_code == 409 and "no gene sea_level" in unknown.json()["error"][0]
    assert authed.post("/locks", json={"gene": "sun_heading", "locked": False}, headers=HEADERS).json()["locked"] == []
    assert not studio_run.locks_file.exists()


@pytest.mark.parametrize("body", [
    {"kind": "children", "id": "g0009-00"}, {"kind": "children", "id": "g0001-00", "strength": 0},
    {"kind": "cross", "a": "g0001-00"}, {"kind": "sweep", "id": "g0001-00"},
    {"kind": "children", "id": "g0001-00", "count": 0}, {"kind": "fly"},
    {"kind": "code", "code": "tv-AAAAA"},
])
def test_a_lever_with_bad_input_is_refused_and_writes_nothing(authed: TestClient, studio_run: Layout,
                                                               body: dict[str, object]) -> None:
    answer = authed.post("/steer", json=body, headers=HEADERS)
    assert answer.status_code == 400 and answer.json()["error"]
    assert studio_run.generations() == [0, 1]


def test_a_sweep_page_shows_one_row_by_code(authed: TestClient, studio_run: Layout) -> None:
    from terravolve.run.steering import sweep_gene

    sweep_gene(studio_run, "g0001-02", "water_level", steps=3)
    page = authed.get("/sweep/2").text
    assert "g0001-02 swept along water_level" in page
    assert page.count('class="pick"') == 3 and page.index("code 0<") < page.index("code 128<") < page.index("code 255<")
    assert authed.get("/sweep/7").status_code == 404
    assert 'href="/sweep/2">a sweep of water_level' in authed.get("/genome/g0002-01").text


# -- in a real browser, with real renders ----------------------------------------------------------

def _open(browser: Browser, url: str) -> Page:
    page = browser.new_page()
    page.goto(url)
    return page


@pytest.mark.povray
@pytest.mark.browser
def test_the_levers_in_the_studio_alone(fresh: Layout, browser: Browser) -> None:
    """Children of a picture at low strength, a lock, a sweep and its pick, two favourites bred,
    a code pasted: each by clicks, each a generation whose files say what was done."""
    from terravolve.render.settings import RenderSettings
    from terravolve.studio.server import serving_in_thread, studio_url

    settings = RenderSettings(size=(32, 24), quality="draft", jobs=2)
    with serving_in_thread(create_app(fresh, TOKEN, settings)) as port:
        base = f"http://127.0.0.1:{port}"
        page = _open(browser, studio_url("127.0.0.1", port, TOKEN))
        page.goto(f"{base}/genome/g0000-01")
        page.fill("#children-count", "3")
        page.locator("#children-strength").fill("0.05")
        assert page.inner_text("#children-strength-shown") == "0.05"
        page.click("#more-like-this")
        page.wait_for_url("**/generation/1", timeout=180_000)
        children = read_generation(fresh, 1)
        assert len(children) == 3 and {c.origin.parents for c in children} == {("g0000-01",)}
        assert {c.origin.operations[-1].param("strength") for c in children} == {"0.05"}
        assert len(fresh.pictures_by_id(1)) == 3

        page.goto(f"{base}/genome/g0001-02")
        with page.expect_response("**/locks"):
            page.check('#genes input.lock[data-gene="sun_heading"]')
        assert 'genes = [\n    "sun_heading",\n]' in fresh.locks_file.read_text()
        page.fill("#sweep-steps", "3")
        page.click('#genes button.sweep[data-gene="water_level"]')
        page.wait_for_url("**/sweep/2", timeout=180_000)
        page.wait_for_selector(".sweep-cell img")
        assert [g.code("water_level") for g in read_generation(fresh, 2)] == [0, 128, 255]
        page.click('button.pick[data-id="g0002-01"]')
        page.wait_for_url("**/generation/3", timeout=180_000)
        ranked = [line for line in fresh.person_ranking_file(2).read_text().splitlines() if not line.startswith("#")]
        assert ranked == ["g0002-01"]
        third = read_generation(fresh, 3)
        assert third[0].origin.kind == "elite" and third[0].codes == read_genome(fresh.genome_file("g0002-01")).codes
        sun = read_genome(fresh.genome_file("g0001-02")).code("sun_heading")
        assert all(g.code("sun_heading") == sun for g in third)  # locked through the sweep and the breeding

        for gid in ("g0001-00", "g0003-01"):
            page.goto(f"{base}/genome/{gid}")
            page.click(".keeping button.keep")
            page.wait_for_selector('.keeping[data-kept]')
        page.goto(f"{base}/keepers")
        page.check('input.pair-mark[value="g0001-00"]')
        page.check('input.pair-mark[value="g0003-01"]')
        page.fill("#cross-count", "2")
        page.click("#cross-pair")
        page.wait_for_url("**/generation/4", timeout=180_000)
        assert {g.origin.parents for g in read_generation(fresh, 4)} == {("g0001-00", "g0003-01")}

        page.goto(f"{base}/genome/g0004-01")
        code = page.inner_text("#share-code")
        page.goto(f"{base}/keepers")
        page.fill("#code-text", code[:-1] + ("A" if code[-1] != "A" else "B"))
        page.click("#open-code-button")
        page.wait_for_selector("#messages .problem")
        assert "mistyped" in page.inner_text("#messages")
        page.fill("#code-text", code)
        page.click("#open-code-button")
        page.wait_for_url("**/genome/g0005-00", timeout=180_000)
        assert read_genome(fresh.genome_file("g0005-00")).codes == read_genome(fresh.genome_file("g0004-01")).codes
        assert len(fresh.pictures_by_id(5)) == 1


@pytest.mark.povray
@pytest.mark.browser
def test_breed_these_two_on_the_compare_page(fresh: Layout, browser: Browser) -> None:
    from terravolve.render.settings import RenderSettings
    from terravolve.studio.server import serving_in_thread, studio_url

    settings = RenderSettings(size=(32, 24), quality="draft", jobs=2)
    with serving_in_thread(create_app(fresh, TOKEN, settings)) as port:
        page = _open(browser, studio_url("127.0.0.1", port, TOKEN))
        page.goto(f"http://127.0.0.1:{port}/compare?a=g0000-00&b=g0000-02")
        page.fill("#cross-count", "2")
        page.locator("#cross-mix").fill("1")
        assert page.inner_text("#cross-mix-shown") == "1.00"
        page.click("#cross-pair")
        page.wait_for_url("**/generation/1", timeout=180_000)
    children = read_generation(fresh, 1)
    assert [c.origin.parents for c in children] == [("g0000-00", "g0000-02")] * 2
    assert {op.param("mix") for c in children for op in c.origin.operations if op.name == "crossover"} == {"1.0"}
    assert len(fresh.pictures_by_id(1)) == 2 and fresh.scores_file(1).is_file()
