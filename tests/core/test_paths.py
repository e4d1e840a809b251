"""Tests of terravolve.core.paths: ids, generation names, finding the run, and where every file goes."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.errors import GenomeError, LayoutError
from terravolve.core.paths import (
    Layout,
    find_run,
    genome_id,
    id_of_picture_name,
    is_genome_id,
    parse_generation,
    parse_genome_id,
    parse_ranked_picture,
    rendered_light,
)
from terravolve.run.settings import init_run


def test_genome_ids_round_trip_and_refuse_nonsense() -> None:
    assert genome_id(3, 7) == "g0003-07" and genome_id(0, 123) == "g0000-123"
    assert parse_genome_id("g0003-07") == (3, 7) and parse_genome_id("g0000-123") == (0, 123)
    for bad in ("g3-07", "g0003-7", "g0003_07", "G0003-07", "g0003-07.xml", ""):
        assert not is_genome_id(bad)
        with pytest.raises(GenomeError, match="is not a genome id"):
            parse_genome_id(bad)
    for generation, index in ((10000, 0), (-1, 0), (0, -1)):
        with pytest.raises(ValueError):
            genome_id(generation, index)


@pytest.mark.parametrize("text, gid", [
    ("g0003-07", "g0003-07"), ("g0003-07.png", "g0003-07"), ("1-g0003-07.png", "g0003-07"),
    ("1-g0003-07", "g0003-07"), ("2_g0003-07.png", "g0003-07"), ("12.g0003-11.png", "g0003-11"),
    ("renders/gen-0003/1-g0003-07.png", "g0003-07"), ("/abs/path/g0003-07.png", "g0003-07"),
    ("3", None), ("gen-0003", None), ("g0003-7.png", None), ("1-nonsense.png", None),
    ("g0003-07.pov", None), ("1-1-g0003-07.png", None), ("", None)])
def test_id_of_picture_name(text: str, gid: str | None) -> None:
    assert id_of_picture_name(text) == gid


def test_ranked_picture_names() -> None:
    assert parse_ranked_picture("1-g0003-07.png") == (1, "g0003-07")
    assert parse_ranked_picture("10_g0003-07.png") == (10, "g0003-07")
    assert parse_ranked_picture("2-whatever.png") == (2, "whatever")  # the ranking stage names the bad id
    assert parse_ranked_picture("g0003-07.png") is None  # a plain name has no rank
    assert parse_ranked_picture("1-g0003-07.jpg") is None


@pytest.mark.parametrize("text, number", [("3", 3), ("0003", 3), ("gen-0003", 3), ("0", 0), ("9999", 9999)])
def test_parse_generation(text: str, number: int) -> None:
    assert parse_generation(text) == number


@pytest.mark.parametrize("text", ["gen-3", "-1", "x", "10000", "", "gen-00003", "3.0"])
def test_parse_generation_refuses(text: str) -> None:
    with pytest.raises(LayoutError, match="is not a generation"):
        parse_generation(text)


def test_find_run_from_a_folder_inside_it(tmp_path: Path) -> None:
    root = tmp_path / "my run"
    init_run(root, "experiment1", 2, 1)
    inside = root / "renders" / "gen-0000" / ".work"
    inside.mkdir(parents=True)
    assert find_run(inside) == root
    assert find_run(root / "genomes" / "gen-0000") == root
    assert find_run(root) == root
    nested = root / "renders" / "other run"  # the nearest run wins, as git's nearest repository
    init_run(nested, "experiment1", 2, 1)
    assert find_run(nested / "genomes") == nested


def test_find_run_without_a_run_is_the_start_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    start = tmp_path / "a" / "b"
    start.mkdir(parents=True)
    (tmp_path / "a" / "genomes").mkdir()  # a genomes folder without run.toml marks no run
    assert find_run(start) == start
    monkeypatch.chdir(start)
    assert find_run(Path(".")) == start and find_run(Path(".")).is_absolute()


def test_scenes_logs_and_keys_are_hidden_in_the_work_folder(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    work = tmp_path / "renders" / "gen-0003" / ".work"
    assert layout.work_dir(3) == work
    assert layout.scene_file("g0003-07") == work / "g0003-07.pov"
    assert layout.log_file("g0003-07") == work / "g0003-07.log"
    assert layout.key_file("g0003-07") == work / "g0003-07.key"
    assert layout.povray_dir(3) == work / "povray"
    assert layout.scores_cache_file(3) == work / "scores-cache.json"
    assert layout.shard_manifest(3, 2, 8) == work / "shard-02-of-08.tsv"
    assert layout.slurm_script(3) == work / "render-array.sbatch"
    assert layout.slurm_log_pattern(3) == work / "slurm-%A_%a.out"


def test_what_a_person_reads_is_in_the_generations_render_folder(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    folder = tmp_path / "renders" / "gen-0003"
    assert layout.render_dir(3) == folder
    assert layout.picture_file("g0003-07") == folder / "g0003-07.png"
    assert layout.scores_file(3) == folder / "scores.tsv"
    assert layout.person_ranking_file(3) == folder / "ranking.txt"
    assert layout.bred_ranking_file(3) == folder / "ranking.tsv"
    assert layout.render_manifest(3) == folder / "renders.tsv"
    assert layout.autopilot_record(3) == folder / "autopilot.toml"
    private = folder / ".g0003-07.out-host-12-x"
    assert rendered_light(private, folder / "g0003-07.png") == private / "g0003-07.hdr"


def test_genomes_settings_and_report_paths(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    assert layout.genome_file("g0012-03") == tmp_path / "genomes" / "gen-0012" / "g0012-03.xml"
    assert layout.settings_file == tmp_path / "genomes" / "run.toml"
    assert layout.profiles_dir == tmp_path / "genomes" / "profiles"
    assert layout.autopilot_file == tmp_path / "renders" / "autopilot.toml"
    report = tmp_path / "renders" / "report"
    assert (layout.report_dir, layout.gallery_page, layout.fitness_plot, layout.history_table) == (
        report, report / "index.html", report / "fitness.png", report / "history.tsv")
    assert layout.contact_sheet(2) == report / "gen-0002.png"
    with pytest.raises(GenomeError):
        layout.picture_file("nonsense")


def test_generations_are_the_genome_folders(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    assert layout.generations() == []
    with pytest.raises(LayoutError, match="no generation yet") as caught:
        layout.latest_generation()
    assert caught.value.path == layout.genomes_dir
    for name in ("gen-0002", "gen-0000", "gen-0010", "gen-1", "profiles"):
        (layout.genomes_dir / name).mkdir(parents=True)
    (layout.genomes_dir / "gen-0011").write_text("a file, not a folder", encoding="utf-8")
    assert layout.generations() == [0, 2, 10]
    assert layout.latest_generation() == 10
    assert layout.resolve_generation(None) == 10 and layout.resolve_generation("gen-0002") == 2
    with pytest.raises(LayoutError, match="generation 5 does not exist"):
        layout.genome_files(5)


def test_genome_ids_skip_other_xml_files(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 3, 1)
    (layout.generation_dir(0) / "notes.xml").write_text("<notes/>", encoding="utf-8")
    assert layout.genome_ids(0) == ["g0000-00", "g0000-01", "g0000-02"]
    assert [p.name for p in layout.genome_files(0)][-1] == "notes.xml"


def test_pictures_by_id_finds_renamed_pictures(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    assert layout.pictures_by_id(0) == {} and layout.all_pictures(0) == []
    folder = layout.render_dir(0)
    folder.mkdir(parents=True)
    # a hidden name is a picture being written (or left half-written by a killed process)
    for name in ("g0000-00.png", "1-g0000-01.png", "2-g0000-00.png", "cover.png", "g0000-02.txt",
                 ".g0000-02.png.tmp-x1y2.png"):
        (folder / name).write_bytes(b"")
    assert layout.pictures_by_id(0) == {"g0000-00": folder / "g0000-00.png",  # the plain name wins
                                        "g0000-01": folder / "1-g0000-01.png"}
    assert [p.name for p in layout.all_pictures(0)] == ["1-g0000-01.png", "2-g0000-00.png", "cover.png",
                                                        "g0000-00.png"]
    (folder / "3-g0000-01.png").write_bytes(b"")
    with pytest.raises(LayoutError, match="several pictures of g0000-01: 1-g0000-01.png, 3-g0000-01.png"):
        layout.pictures_by_id(0)


def test_key_files_are_every_generations_cache_keys(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    for gid in ("g0000-01", "g0002-00"):
        layout.key_file(gid).parent.mkdir(parents=True, exist_ok=True)
        layout.key_file(gid).write_text("key", encoding="utf-8")
    (layout.renders_dir / "report").mkdir()
    (layout.renders_dir / "report" / "x.key").write_text("not a render", encoding="utf-8")
    assert layout.key_files() == [layout.key_file("g0000-01"), layout.key_file("g0002-00")]
