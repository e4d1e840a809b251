"""The studio's family tree (a view reached from a picture's page) and its diversity line."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import defusedxml.ElementTree as SafeET
import pytest
from starlette.testclient import TestClient

from terravolve.core.paths import Layout
from terravolve.ga.diversity import gene_diversity
from terravolve.model.genome_xml import read_genome
from terravolve.report.lineage import ancestry, descendants

if TYPE_CHECKING:
    from playwright.sync_api import Browser

SVG = "{http://www.w3.org/2000/svg}"


def _bred(layout: Layout) -> str:
    return next(g.id for g in (read_genome(p) for p in layout.genome_files(1)) if len(g.origin.parents) == 2)


def _svg_of(html: str) -> SafeET.Element:
    found = re.search(r"<svg .*?</svg>", html, re.S)
    assert found is not None, "no tree on the page"
    return SafeET.fromstring(found.group(0))


def test_the_tree_view_draws_the_ancestry_with_thumbnails(authed: TestClient, studio_run: Layout) -> None:
    gid = _bred(studio_run)
    genome_page = authed.get(f"/genome/{gid}").text
    assert f'href="/lineage/{gid}"' in genome_page
    response = authed.get(f"/lineage/{gid}")
    assert response.status_code == 200
    nodes = _svg_of(response.text).findall(f".//{SVG}g[@class='node']")
    family = ancestry(studio_run, gid)
    assert sorted(n.get("data-id") for n in nodes) == sorted(family.steps) and len(nodes) == 3
    for node in nodes:
        image = node.find(f"{SVG}a/{SVG}image")
        assert image is not None and str(image.get("href")).startswith(f"/thumbnail/{node.get('data-id')}")
        assert authed.get(str(image.get("href"))).status_code == 200
    down = authed.get("/lineage/g0000-00?descendants=1")
    assert down.status_code == 200
    assert len(_svg_of(down.text).findall(f".//{SVG}g[@class='node']")) == len(descendants(studio_run, "g0000-00").steps)


def test_the_tree_view_of_no_genome_is_not_found(authed: TestClient) -> None:
    assert authed.get("/lineage/g0042-00").status_code == 404
    assert authed.get("/lineage/..%2Fetc").status_code == 404


def test_the_generation_page_shows_its_diversity(authed: TestClient, studio_run: Layout) -> None:
    html = authed.get("/generation/0").text
    expected = gene_diversity([read_genome(p) for p in studio_run.genome_files(0)])
    assert expected is not None
    assert re.search(rf'id="diversity">diversity: genes {expected:.3f} .*pictures 0\.\d{{3}}', html)


@pytest.mark.browser
def test_the_tree_opens_from_a_picture_and_a_node_opens_its_picture(served: str, studio_run: Layout,
                                                                    browser: Browser) -> None:
    gid = _bred(studio_run)
    parent = read_genome(studio_run.genome_file(gid)).origin.parents[1]
    page = browser.new_page()
    thumbnails: dict[str, int] = {}
    page.on("response", lambda r: thumbnails.__setitem__(r.url, r.status) if "/thumbnail/" in r.url else None)
    page.goto(served)
    page.goto(served.split("?")[0].rsplit("/", 1)[0] + f"/genome/{gid}")
    page.click("#lineage-link")
    page.wait_for_selector(f'.lineage-view g.node[data-id="{parent}"]')
    assert page.locator(".lineage-view g.node").count() == 3
    page.wait_for_load_state("networkidle")
    assert len(thumbnails) == 3 and set(thumbnails.values()) == {200}, thumbnails  # every node's picture shows
    page.click(f'.lineage-view g.node[data-id="{parent}"] a')
    page.wait_for_url(re.compile(rf"/genome/{parent}$"))
    page.wait_for_selector("img.picture")
    assert page.evaluate("() => document.querySelector('img.picture').naturalWidth") > 0
