"""The gcf and complexity commands, through click's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from terravolve.core.images import read_grey8, write_png
from terravolve.score.pixels import gcf, gcf_levels, kolmogorov
from tests.helpers.cli import invoke_catching as invoke
from tests.helpers.pictures import noise


def test_gcf_prints_path_and_value(images: list[Path]) -> None:
    result = invoke("gcf", *images)
    assert result.exit_code == 0, result.output
    lines = [line.split("\t") for line in result.output.splitlines()]
    assert [line[0] for line in lines] == [str(p) for p in images]
    for path, line in zip(images, lines, strict=True):
        assert len(line) == 2
        assert float(line[1]) == pytest.approx(gcf(read_grey8(path)), abs=1e-6)


def test_gcf_levels(images: list[Path]) -> None:
    result = invoke("gcf", "--levels", images[0])
    fields = result.output.strip().split("\t")
    assert len(fields) == 11
    assert [float(f) for f in fields[2:]] == pytest.approx(
        gcf_levels(read_grey8(images[0])).tolist(), abs=1e-6)


def test_gcf_json(images: list[Path]) -> None:
    result = invoke("gcf", "--json", "--levels", *images)
    data = json.loads(result.output)
    assert [d["path"] for d in data] == [str(p) for p in images]
    assert data[1]["gcf"] == gcf(read_grey8(images[1]))
    assert len(data[1]["levels"]) == 9


def test_complexity_prints_path_and_value(images: list[Path]) -> None:
    result = invoke("complexity", *images)
    assert result.exit_code == 0, result.output
    for path, line in zip(images, result.output.splitlines(), strict=True):
        name, value = line.split("\t")
        assert name == str(path)
        assert float(value) == pytest.approx(kolmogorov(read_grey8(path)), abs=1e-6)
    data = json.loads(invoke("complexity", "--json", images[0]).output)
    assert data == [{"path": str(images[0]), "kolmogorov": kolmogorov(read_grey8(images[0]))}]


@pytest.mark.parametrize("command", ["gcf", "complexity"])
def test_bad_images_exit_3_naming_them_after_the_good_ones(tmp_path: Path, images: list[Path],
                                                           command: str) -> None:
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    truncated = tmp_path / "cut.png"
    truncated.write_bytes(images[0].read_bytes()[:50])
    result = invoke(command, empty, images[0], truncated)
    assert result.exit_code == 3
    assert f"{images[0]}\t" in result.output
    assert f"{empty}: cannot read image" in result.output
    assert f"{truncated}: cannot read image" in result.output


def test_gcf_needs_an_image() -> None:
    assert invoke("gcf").exit_code == 2


def test_gcf_of_a_16_bit_png_equals_its_8_bit_original(tmp_path: Path) -> None:
    rgb = noise(3, (30, 40, 3))
    write_png(tmp_path / "8.png", rgb)
    write_png(tmp_path / "16.png", rgb.astype(np.uint16) * 257)
    values = [line.split("\t")[1] for line in
              invoke("gcf", tmp_path / "8.png", tmp_path / "16.png").output.splitlines()]
    assert values[0] == values[1]


def test_measures_lists_every_measure_with_version_and_source() -> None:
    from terravolve.score.measures import COMBINATIONS, LEARNED, MEASURES

    result = invoke("measures")
    assert result.exit_code == 0, result.output
    rows = [line.split("\t") for line in result.output.splitlines()]
    assert [row[0] for row in rows] == [*MEASURES, *LEARNED, *COMBINATIONS]
    assert rows[0][:3] == ["gcf", MEASURES["gcf"].version, "terravolve"]
    listed = json.loads(invoke("measures", "--json").output)
    assert {row["name"]: row["input"] for row in listed}["colourfulness"] == "rgb"


def test_a_plugin_measure_ranks_through_the_cli(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    plugin = tmp_path / "plugin"
    plugin.mkdir()
    (plugin / "my_measures.py").write_text(
        "import numpy as np\ndef brightness(grey):\n    '''Mean grey value.'''\n    return float(np.mean(grey))\n",
        encoding="utf-8")
    info = plugin / "my_measures-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-measures\nVersion: 1.0\n", encoding="utf-8")
    (info / "entry_points.txt").write_text("[terravolve.measures]\nbrightness = my_measures:brightness\n",
                                           encoding="utf-8")
    root = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), *sys.path])}

    def terravolve(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "terravolve", *args], env=env, capture_output=True,
                              text=True, timeout=120)

    listed = terravolve("measures")
    assert "brightness\tmy-measures-1.0\tmy-measures\tMean grey value." in listed.stdout, listed.stderr
    assert terravolve("init", "--root", str(root), "--population", "3", "--seed", "2").returncode == 0
    pictures = root / "renders" / "gen-0000"
    pictures.mkdir(parents=True)
    for i, value in enumerate((10, 200, 90)):
        write_png(pictures / f"g0000-0{i}.png", np.full((12, 16), value, dtype=np.uint8))
    scored = terravolve("score", "--root", str(root), "--measure", "brightness+0.5*gcf")
    assert scored.returncode == 0, scored.stderr
    text = (pictures / "scores.tsv").read_text(encoding="utf-8")
    assert "# measure: brightness+0.5*gcf" in text
    best = [line.split("\t")[0] for line in text.splitlines() if line.startswith("g0000")]
    assert best == ["g0000-01", "g0000-02", "g0000-00"]  # flat pictures: gcf ties, brightness decides
    refused = terravolve("score", "--root", str(root), "--measure", "brightness+lava")
    assert refused.returncode == 2 and "unknown measure 'lava'" in refused.stderr
