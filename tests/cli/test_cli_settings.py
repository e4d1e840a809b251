"""`terravolve settings`, --json on the commands that write files, and the small messages:
report's count of files, history's line length, branch --to's exit code."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from tests.helpers.cli import invoke
from tests.helpers.runs import make_run, place_pictures, snapshot


def test_settings_shows_and_changes_the_run_s_size_and_quality(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    shown = invoke("settings", "--root", layout.root)
    assert shown.exit_code == 0 and "size        320x240" in shown.output and "(none recorded yet" in shown.output
    changed = invoke("settings", "--size", "64x48", "--quality", "final", "--json", "--root", layout.root)
    assert changed.exit_code == 0, changed.output
    answer = json.loads(changed.output)
    assert answer["changed"] is True and answer["written"] == [str(layout.settings_file)]
    assert (answer["size"], answer["quality"]) == ("64x48", "final")
    text = layout.settings_file.read_text(encoding="utf-8")
    assert 'size = "64x48"' in text and 'quality = "final"' in text
    again = invoke("settings", "--size", "64x48", "--json", "--root", layout.root)
    assert json.loads(again.output)["changed"] is False


def test_settings_refuse_to_re_render_a_generation_the_person_ranked(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    invoke("settings", "--size", "48x36", "--root", layout.root)
    place_pictures(layout, 0, grey_step=40)  # pictures not rendered at the new settings
    assert invoke("rank", "g0000-02", "--root", layout.root).exit_code == 0
    before = snapshot(layout.genomes_dir)
    refused = invoke("settings", "--size", "80x60", "--root", layout.root)
    assert refused.exit_code == 3, refused.output
    assert "generation 0 has your ranking" in refused.output and "breed it first" in refused.output
    assert len(refused.output.splitlines()) == 1
    assert snapshot(layout.genomes_dir) == before


def test_init_breed_and_branch_list_what_they_wrote_in_json(tmp_path: Path) -> None:
    root = tmp_path / "run"
    made = invoke("init", "--population", "4", "--seed", "3", "--json", "--root", root)
    assert made.exit_code == 0, made.output
    answer = json.loads(made.output)
    layout = Layout(root)
    assert answer["genomes"] == [str(layout.genome_file(g)) for g in layout.genome_ids(0)] and len(answer["genomes"]) == 4
    assert answer["settings"] == str(layout.settings_file) and answer["seed"] == 3
    for gid, path in place_pictures(layout, 0).items():
        write_png(path, np.full((36, 48, 3), int(gid[-2:]) * 50, dtype=np.uint8))
    assert invoke("rank", "g0000-01", "g0000-03", "--root", root).exit_code == 0
    bred = json.loads(invoke("breed", "--json", "--root", root).output)
    assert bred["generation"] == 1 and bred["from"] == 0 and bred["decided_by"]
    assert bred["genomes"] == [str(layout.genome_file(g)) for g in layout.genome_ids(1)]
    assert bred["bred_from"] == str(layout.bred_ranking_file(0))
    branched = invoke("branch", "g0001-00", "--to", tmp_path / "new", "--json", "--root", root)
    assert branched.exit_code == 0, branched.output
    new = json.loads(branched.output)
    assert new["run"] == str(tmp_path / "new") and len(new["genomes"]) == 4 and new["chosen"] == 1
    assert all(Path(p).is_file() for p in new["genomes"])


def test_branch_to_a_folder_in_use_is_a_usage_error(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    full = tmp_path / "full"
    full.mkdir()
    (full / "mine.txt").write_text("x\n")
    result = invoke("branch", "g0000-01", "--to", full, "--root", layout.root)
    assert result.exit_code == 2
    assert result.output == f"terravolve: error: --to {full}: exists and is not empty; name a new folder for the branch\n"


def test_report_counts_the_files_it_is_made_of_and_lists_them_in_json(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4)
    place_pictures(layout, 0, grey_step=50)
    assert invoke("score", "--root", layout.root).exit_code == 0
    assert invoke("rank", "g0000-01", "--root", layout.root).exit_code == 0
    assert invoke("breed", "--root", layout.root).exit_code == 0
    place_pictures(layout, 1, grey_step=30)
    assert invoke("score", "--root", layout.root).exit_code == 0
    assert invoke("rank", "g0001-02", "--root", layout.root).exit_code == 0  # two ranked: the agreement plot too
    first = json.loads(invoke("report", "--json", "--root", layout.root).output)
    files = first["written"] + first["up_to_date"]
    assert first["up_to_date"] == [] and all(Path(p).is_file() for p in files)
    assert str(layout.gallery_page) in files and str(layout.history_table) in files
    again = invoke("report", "--root", layout.root).output.splitlines()[0]
    assert again.endswith(f"(0 of {len(files)} files written, the rest up to date)"), again
    history = invoke("history", "--root", layout.root).output.splitlines()
    assert history and max(len(line) for line in history) <= 100, history


def test_scene_crossover_mutate_and_cluster_slurm_list_what_they_wrote(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=3)
    scenes = json.loads(invoke("scene", "--json", "--root", layout.root).output)["written"]
    assert len(scenes) == 3 and all(Path(p).is_file() and p.endswith(".pov") for p in scenes)
    a, b = (layout.genome_file(g) for g in ("g0000-00", "g0000-01"))
    children = json.loads(invoke("crossover", a, b, "--out", tmp_path / "kids", "--seed", "1", "--json").output)
    assert len(children["written"]) == 2 and all(Path(p).is_file() for p in children["written"])
    mutant = json.loads(invoke("mutate", a, "--out", tmp_path / "mutant", "--seed", "2", "--json").output)
    assert [Path(p).parent for p in mutant["written"]] == [tmp_path / "mutant"]
    script = json.loads(invoke("cluster", "slurm", "--json", "--root", layout.root).output)
    assert script["tasks"] == 3 and Path(script["written"][0]).read_text(encoding="utf-8").startswith("#!")
