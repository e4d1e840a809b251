"""Tests of terravolve.model.validate: every problem of genome files and generation folders, all at once."""

from __future__ import annotations

import shutil
from pathlib import Path

from terravolve.core.errors import GenomeError
from terravolve.core.paths import Layout
from terravolve.model.validate import validate_paths


def test_a_generation_folder_is_valid(run_root_layout: Layout) -> None:
    genomes, problems = validate_paths([run_root_layout.generation_dir(0)])
    assert problems == []
    assert [g.id for g in genomes] == run_root_layout.genome_ids(0)


def test_a_genome_in_a_folder_of_another_generation_is_reported(run_root_layout: Layout) -> None:
    wrong = run_root_layout.generation_dir(1)
    wrong.mkdir()
    shutil.copy(run_root_layout.genome_file("g0000-03"), wrong / "g0000-03.xml")
    genomes, problems = validate_paths([wrong])
    assert genomes == []
    [problem] = problems
    assert isinstance(problem, GenomeError) and problem.path == wrong / "g0000-03.xml"
    assert problem.message == "genome of generation 0 in folder gen-0001"
    # Named on its own, the file is a valid genome: only a folder says which generation it is.
    assert validate_paths([wrong / "g0000-03.xml"])[1] == []


def test_every_problem_is_collected_and_the_good_genomes_kept(run_root_layout: Layout, tmp_path: Path) -> None:
    folder = run_root_layout.generation_dir(0)
    (folder / "g0000-01.xml").write_text("not xml", encoding="utf-8")
    (folder / "g0000-02.xml").write_text("<genome", encoding="utf-8")
    empty = tmp_path / "empty"
    empty.mkdir()
    missing = tmp_path / "nowhere.xml"
    genomes, problems = validate_paths([folder, empty, missing, folder / "g0000-05.xml"])
    assert [str(p.path) for p in problems] == [str(folder / "g0000-01.xml"), str(folder / "g0000-02.xml"),
                                               str(empty), str(missing)]
    assert "malformed XML" in problems[0].message
    assert problems[2].message == "folder holds no genome files"
    assert problems[3].message == "no such file or folder"
    assert len(genomes) == 14 + 1 and genomes[-1].id == "g0000-05"
    assert all(p.exit_code == 3 for p in problems)
