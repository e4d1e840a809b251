"""Tests of terravolve.report.gallery: the gallery page, its links, and in a real browser."""

from __future__ import annotations

import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from terravolve.core.paths import Layout
from terravolve.report.build import write_report
from tests.helpers.browser import find_chromium
from tests.helpers.report import page_of, rgb


def test_every_link_and_picture_of_the_page_resolves(reported_run: Layout) -> None:
    page = page_of(reported_run)
    for href in page.links:
        if href.startswith("#"):
            assert href[1:] in page.ids, href
        else:
            assert (reported_run.report_dir / href).is_file(), href
    assert len(page.images) > 48
    for src in page.images:
        assert (reported_run.report_dir / src).is_file(), src
    assert not any(src.startswith(("http:", "https:", "/")) for src in page.images + page.links)


def test_every_child_links_to_its_parents(reported_run: Layout) -> None:
    from terravolve.model.genome_xml import read_genome

    page = page_of(reported_run)
    for generation in (1, 2):
        for path in reported_run.genome_files(generation):
            parents = read_genome(path).origin.parents
            assert parents, path
            assert set(parents) <= set(page.figures[path.stem]), path.stem
            for parent in parents:
                assert page.ids[parent]["class"].startswith("genome")


def test_renaming_a_picture_after_the_report_breaks_no_link(own_run: Layout) -> None:
    """The page links each picture by id (report/pictures/): a person who ranks by renaming
    in the file manager after `report` still sees every picture; the next report follows."""
    latest = own_run.generations()[-1]
    picture = own_run.picture_file(own_run.genome_files(latest)[0].stem)
    before = page_of(own_run)
    renamed = picture.with_name(f"1-{picture.name}")
    picture.rename(renamed)
    for src in before.images:
        assert (own_run.report_dir / src).is_file(), src
    assert renamed.stat().st_ino == own_run.report_picture(picture.stem).stat().st_ino
    # a new picture under the same id (a re-render) is what the next report links
    renamed.unlink()
    picture.write_bytes(own_run.contact_sheet(latest).read_bytes())
    write_report(own_run)
    assert own_run.report_picture(picture.stem).read_bytes() == picture.read_bytes()
    for src in page_of(own_run).images:
        assert (own_run.report_dir / src).is_file(), src


def test_text_from_files_is_escaped(own_run: Layout) -> None:
    own_run.person_ranking_file(2).write_text("<script>alert(1)</script>\n", encoding="utf-8")
    write_report(own_run)
    text = own_run.gallery_page.read_text(encoding="utf-8")
    assert "<script>alert" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text


def chromium() -> str:
    return find_chromium("gallery")


def headless(browser: str, profile: Path, *args: str) -> subprocess.CompletedProcess[str]:
    command = [browser, "--headless", "--no-sandbox", "--disable-gpu",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--no-first-run", "--hide-scrollbars", f"--user-data-dir={profile}", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.browser
def test_the_gallery_opens_in_a_browser_with_every_picture_loaded(reported_run: Layout, tmp_path: Path) -> None:
    browser = chromium()
    url = reported_run.gallery_page.resolve().as_uri()
    result = headless(browser, tmp_path / "profile", "--virtual-time-budget=10000", "--dump-dom", url)
    assert result.returncode == 0, result.stderr[-2000:]

    class Body(HTMLParser):
        attrs: dict[str, str] = {}
        loaded: list[str] = []

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            values = {k: v or "" for k, v in attrs}
            if tag == "body":
                Body.attrs = values
            if tag == "img":
                Body.loaded.append(values.get("data-loaded", "unchecked"))

    Body().feed(result.stdout)
    expected = len(page_of(reported_run).images)
    assert Body.attrs.get("data-images") == str(expected), "the page's load check did not run"
    assert Body.attrs.get("data-broken") == "0"
    assert Body.loaded == ["yes"] * expected

    shot = tmp_path / "gallery.png"
    result = headless(browser, tmp_path / "profile", "--window-size=1280,2400",
                      f"--screenshot={shot}", url)
    assert result.returncode == 0 and shot.is_file(), result.stderr[-2000:]
    pixels = rgb(shot)
    assert pixels.shape[:2] == (2400, 1280)
    assert pixels.std() > 20  # pictures and text, not a blank page
    print(f"screenshot of the gallery: {shot}")
