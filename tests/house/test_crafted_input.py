"""Crafted and oversized input files: every one is refused with exit 3 and one line naming the
file, never a traceback, and the run folder is left as it was (issue 13, items 9 and 10)."""

from __future__ import annotations

import os
import re
import shutil
import struct
import tempfile
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.errors import DamagedFileError
from terravolve.core.paths import Layout
from terravolve.run.settings import init_run
from tests.helpers.runs import place_pictures, snapshot

Setup = Callable[[Layout], list[str]]


def _genome(layout: Layout, index: int = 0) -> Path:
    return layout.genome_files(0)[index]


def _edit_gene(layout: Layout, gene: str, replacement: str) -> Path:
    """Replace the <gene name=GENE …/> element of the first genome with ``replacement``."""
    path = _genome(layout)
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    lines = [f'    {replacement}\n' if f'name="{gene}"' in line else line for line in lines]
    path.write_text("".join(lines), encoding="utf-8")
    return path


def _paint(layout: Layout) -> list[Path]:
    return list(place_pictures(layout, grey_step=40).values())


def _ranked(layout: Layout) -> None:
    layout.person_ranking_file(0).parent.mkdir(parents=True, exist_ok=True)
    layout.person_ranking_file(0).write_text("\n".join(layout.genome_ids(0)) + "\n", encoding="utf-8")


def png_header_only(width: int, height: int, padding: int = 2_000_000) -> bytes:
    """A whole PNG of a few MB whose header declares ``width`` x ``height`` pixels.

    ``padding`` bytes of an ancillary chunk make the file large enough to pass
    OpenImageIO's own check (a header claiming far more than the file size could hold).
    """
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"zzPd", np.random.default_rng(1).bytes(padding)) + chunk(b"IDAT", zlib.compress(b"\0" * 1000)) + chunk(b"IEND", b""))


# -- genomes ------------------------------------------------------------------------------------

def nan_range(command: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        path = _edit_gene(layout, "sun_elevation",
                          '<gene name="sun_elevation" code="3" value="nan" min="nan" max="nan" />')
        return {"validate": ["validate", str(path)], "show": ["show", str(path)],
                "scene": ["scene", "0", "--root", str(layout.root)]}[command]
    return setup


def static_value(value: str, command: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        path = _edit_gene(layout, "sun_elevation",
                          f'<gene name="sun_elevation" code="0" value="{value}" static="true" />')
        if command == "breed":
            _ranked(layout)
            return ["breed", "0", "--root", str(layout.root)]
        return {"validate": ["validate", str(path)], "show": ["show", str(path)],
                "scene": ["scene", "0", "--root", str(layout.root)]}[command]
    return setup


def huge_range(command: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        path = _edit_gene(layout, "sun_elevation",
                          '<gene name="sun_elevation" code="0" value="-1e308" min="-1e308" max="1e308" />')
        if command == "breed":
            _ranked(layout)
            return ["breed", "0", "--root", str(layout.root)]
        return {"validate": ["validate", str(path)], "scene": ["scene", "0", "--root", str(layout.root)]}[command]
    return setup


def padded_genome(layout: Layout) -> list[str]:
    path = _genome(layout)
    text = path.read_text(encoding="utf-8")
    path.write_text(text.replace("<genes>", "<!--" + "x" * (1 << 20) + "--><genes>"), encoding="utf-8")
    return ["validate", str(path)]


def unknown_element(where: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        path = _genome(layout)
        text = path.read_text(encoding="utf-8")
        text = {"genes": text.replace("<genes>", '<genes><lava name="lava_flow" code="1" value="1" />'),
                "root": text.replace("<genes>", "<weather /><genes>"),
                "origin": re.sub(r"<origin ([^>]*?) ?/>", r"<origin \1><note /></origin>", text),
                "gene": text.replace('name="sun_elevation"', 'name="sun_elevation" colour="red"'),
                "genome": text.replace("<genome ", '<genome flavour="lava" '),
                "static": text.replace('name="sun_elevation"', 'name="sun_elevation" static="yes"'),
                }[where]
        path.write_text(text, encoding="utf-8")
        return ["validate", str(path)]
    return setup


# -- profiles -----------------------------------------------------------------------------------

def profile(text: str | bytes, *extra: str) -> Setup:
    """Init from experiment1 with its sun_elevation line (or, for ``elite = …``, its elite line)
    replaced by ``text``; bytes are the whole file."""
    def setup(layout: Layout) -> list[str]:
        path = layout.root.parent / "crafted.toml"
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            shipped = (Path(__file__).resolve().parents[2] / "genomes" / "profiles" / "experiment1.toml").read_text()
            key = text.split()[0]
            path.write_text("\n".join(text if line.startswith(f"{key} ") else line
                                      for line in shipped.splitlines()) + "\n", encoding="utf-8")
        return ["init", "--root", str(layout.root / "new"), "--profile", str(path), *extra]
    return setup


# -- rankings, scores, run settings, pictures ---------------------------------------------------

def xattr(name: str, value: bytes) -> Setup:
    def setup(layout: Layout) -> list[str]:
        picture = _paint(layout)[1]
        try:
            os.setxattr(picture, name, value)
        except OSError:
            pytest.skip("no user extended attributes on this file system")
        return ["rank", "0", "--root", str(layout.root)]
    return setup


def random_scores(command: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        _paint(layout)
        layout.scores_file(0).write_bytes(np.random.default_rng(5).bytes(4000))
        return [command, "--root", str(layout.root)]
    return setup


def autopilot(text: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        layout.autopilot_file.parent.mkdir(parents=True, exist_ok=True)
        layout.autopilot_file.write_text(text, encoding="utf-8")
        return ["evolve", "-n", "1", "--size", "48x36", "--root", str(layout.root)]
    return setup


def run_setting(key: str, value: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        path = layout.settings_file
        lines = [f"{key} = {value}" if line.startswith(f"{key} ") else line
                 for line in path.read_text(encoding="utf-8").splitlines()]
        if not any(line.startswith(f"{key} ") for line in lines):
            lines.append(f"{key} = {value}")
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        _ranked(layout)
        return ["breed", "0", "--root", str(layout.root)]
    return setup


def huge_png(command: str) -> Setup:
    def setup(layout: Layout) -> list[str]:
        pictures = _paint(layout)
        pictures[0].write_bytes(png_header_only(60000, 60000))
        if command == "gcf":
            return ["gcf", str(pictures[0])]
        return ["score", "0", "--root", str(layout.root)]
    return setup


CASES: dict[str, tuple[Setup, str]] = {
    # name: (setup, a word the one error line must hold besides the file's name)
    "genome-nan-range-validate": (nan_range("validate"), "sun_elevation"),
    "genome-nan-range-show": (nan_range("show"), "sun_elevation"),
    "genome-nan-range-scene": (nan_range("scene"), "sun_elevation"),
    "genome-static-nan-validate": (static_value("nan", "validate"), "sun_elevation"),
    "genome-static-inf-validate": (static_value("inf", "validate"), "sun_elevation"),
    "genome-static-inf-show": (static_value("inf", "show"), "sun_elevation"),
    "genome-static-inf-scene": (static_value("inf", "scene"), "sun_elevation"),
    "genome-static-inf-breed": (static_value("inf", "breed"), "sun_elevation"),
    "genome-range-1e308-validate": (huge_range("validate"), "sun_elevation"),
    "genome-range-1e308-breed": (huge_range("breed"), "sun_elevation"),
    "genome-range-1e308-scene": (huge_range("scene"), "sun_elevation"),
    "genome-padded-comment": (padded_genome, "KiB"),
    "genome-unknown-element-in-genes": (unknown_element("genes"), "lava"),
    "genome-unknown-element-in-genome": (unknown_element("root"), "weather"),
    "genome-unknown-element-in-origin": (unknown_element("origin"), "note"),
    "genome-unknown-gene-attribute": (unknown_element("gene"), "colour"),
    "genome-unknown-genome-attribute": (unknown_element("genome"), "flavour"),
    "genome-static-not-true": (unknown_element("static"), "static"),
    "profile-min-nan": (profile("sun_elevation = { min = nan, max = 90 }"), "sun_elevation"),
    "profile-static-inf": (profile("sun_elevation = { static = inf }"), "sun_elevation"),
    "profile-range-1e308": (profile("sun_elevation = { min = -1e308, max = 1e308 }"), "sun_elevation"),
    "profile-not-utf8": (profile(b"name = \"\xff\xfe\"\n[genes]\n"), "UTF-8"),
    "profile-elite-above-population": (profile("elite = 100", "--population", "4"), "elite"),
    "init-population-huge": (lambda layout: ["init", "--root", str(layout.root / "new"),
                                             "--population", "100000000000"], "population"),
    "rating-superscript-two": (xattr("user.baloo.rating", "²".encode()), "rating"),
    "rank-tag-4400-digits": (xattr("user.xdg.tags", b"rank" + b"7" * 4400), "rank"),
    "scores-random-bytes-report": (random_scores("report"), "scores.tsv"),
    "scores-random-bytes-history": (random_scores("history"), "scores.tsv"),
    "autopilot-start-list": (autopilot('start = [1]\ntarget = 2\nmeasure = "gcf"\n'), "start"),
    "autopilot-nested-3000": (autopilot("a = " + "[" * 3000 + "]" * 3000 + "\n"), "autopilot"),
    "autopilot-5000-digits": (autopilot("start = " + "9" * 5000 + "\n"), "autopilot"),
    "run-seed-5000-digits": (run_setting("seed", "9" * 5000), "settings"),
    "run-nested-3000": (run_setting("extra", "[" * 3000 + "]" * 3000), "settings"),
    "run-seed-text": (run_setting("seed", '"abc"'), "seed"),
    "run-seed-negative": (run_setting("seed", "-5"), "seed"),
    "run-elite-text": (run_setting("elite", '"two"'), "elite"),
    "run-elite-above-population": (run_setting("elite", "100"), "elite"),
    "png-60000-square-gcf": (huge_png("gcf"), "megapixels"),
    "png-60000-square-score": (huge_png("score"), "megapixels"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_crafted_input_is_refused_on_one_line(tmp_path: Path, name: str,
                                             request: pytest.FixtureRequest) -> None:
    setup, word = CASES[name]
    if name.startswith("rank-tag") and Path("/dev/shm").is_dir():
        # ext4 holds at most about 4 KB of extended attributes a file; tmpfs holds the 4404 bytes
        tmp_path = Path(tempfile.mkdtemp(dir="/dev/shm"))
        request.addfinalizer(lambda: shutil.rmtree(tmp_path, ignore_errors=True))
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 8)
    args = setup(layout)
    before = snapshot(tmp_path)
    result = CliRunner().invoke(cli, args)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        f"{name}: {type(result.exception).__name__}: {result.exception}"
    assert result.exit_code == 3, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("terravolve: error:")]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    assert len(lines[0]) < 400, lines[0]
    assert word.lower() in lines[0].lower(), lines[0]
    assert snapshot(tmp_path) == before, "the run folder changed"


# --- a FIFO where a settings or table file should be: refused at once, never waited on ----------

@pytest.mark.parametrize(("relative", "command"), [
    ("genomes/run.toml", ["breed", "0", "--root", "{root}"]),
    ("renders/autopilot.toml", ["evolve", "--root", "{root}", "-n", "1"]),
    ("renders/gen-0000/scores.tsv", ["history", "--root", "{root}"]),
    ("profile.toml", ["init", "--root", "{root}/other", "--profile", "{root}/profile.toml"]),
])
def test_a_fifo_where_a_file_should_be_is_refused_at_once(tmp_path: Path, relative: str,
                                                         command: list[str]) -> None:
    import os

    from tests.helpers.cli import invoke_process

    root = tmp_path / "run"
    assert invoke_process("init", "--root", root, "--population", "2", "--seed", "1").returncode == 0
    fifo = root / relative
    fifo.parent.mkdir(parents=True, exist_ok=True)
    fifo.unlink(missing_ok=True)
    os.mkfifo(fifo)
    result = invoke_process(*(part.format(root=root) for part in command), timeout=60)
    assert result.returncode == 3, result.stderr
    [line] = result.stderr.splitlines()
    assert line.endswith(f"{fifo}: is a FIFO, not a regular file"), line


def test_a_scores_file_listing_an_id_twice_or_one_of_no_genome_is_damaged(tmp_path: Path) -> None:
    from terravolve.score.scores import read_scores

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 8)
    _paint(layout)
    assert CliRunner().invoke(cli, ["score", "0", "--root", str(layout.root)]).exit_code == 0
    text = layout.scores_file(0).read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith("g0000-")]
    for changed in (text + rows[0] + "\n", text.replace("g0000-03", "g0000-09"),
                    text.replace("g0000-03", "g0001-03")):
        layout.scores_file(0).write_text(changed, encoding="utf-8")
        result = CliRunner().invoke(cli, ["rank", "0", "--root", str(layout.root)])
        assert result.exit_code == 3, result.output
        assert "scores.tsv" in result.output and "Traceback" not in result.output
        with pytest.raises(DamagedFileError):
            read_scores(layout, 0)


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_ranking_txt_that_is_no_file_is_refused_not_ignored(tmp_path: Path, kind: str) -> None:
    import os

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 8)
    path = layout.person_ranking_file(0)
    path.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(path) if kind == "fifo" else path.mkdir()
    result = CliRunner().invoke(cli, ["rank", "0", "--root", str(layout.root)])
    assert result.exit_code == 3, result.output
    assert "ranking.txt" in result.output and "not a regular file" in result.output


def test_a_taste_model_with_nan_weights_is_fitted_again(tmp_path: Path) -> None:
    import json

    from terravolve.rank.taste import _read_model

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 8)
    layout.taste_file.parent.mkdir(parents=True, exist_ok=True)
    layout.taste_file.write_text(json.dumps({"version": 1, "weights": {"gcf": float("nan")}, "generations": [0],
                                             "pairs": 1, "digest": "x"}), encoding="utf-8")
    assert _read_model(layout) is None
