"""Tests of terravolve.run.settings: init writes generation 0 and run.toml, and refuses to overwrite."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from terravolve.core.errors import LayoutError, ProfileError, SettingsError
from terravolve.core.images import write_png
from terravolve.core.paths import Layout
from terravolve.model.genome_xml import read_genome
from terravolve.run.settings import (
    RunSettings,
    init_run,
    read_settings,
    record_render_settings,
    rendered_settings,
    run_render_settings,
)
from tests.helpers.runs import snapshot


def test_init_writes_the_first_generation_and_the_settings(tmp_path: Path) -> None:
    layout, profile, settings = init_run(tmp_path / "run", "experiment2", 5, 42)
    assert layout == Layout(tmp_path / "run") and profile.name == "experiment2"
    assert profile.source is not None
    assert settings == RunSettings("experiment2", str(profile.source.resolve()), 42, 5, 0)
    assert read_settings(layout) == settings
    assert layout.genome_ids(0) == [f"g0000-0{i}" for i in range(5)]
    genomes = [read_genome(p) for p in layout.genome_files(0)]
    assert all(g.profile == "experiment2" and g.origin.kind == "random" and g.origin.seed == 42 for g in genomes)
    assert sorted(p.name for p in layout.genomes_dir.iterdir()) == ["gen-0000", "run.toml"]
    assert not layout.renders_dir.exists()


def test_without_a_seed_a_fresh_one_is_recorded(tmp_path: Path) -> None:
    layout, _, settings = init_run(tmp_path / "run", "experiment1", 2, None)
    assert 0 <= settings.seed < 2**32
    assert read_settings(layout).seed == settings.seed
    assert read_genome(layout.genome_file("g0000-00")).origin.seed == settings.seed


def test_init_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    root = tmp_path / "run"
    layout, _, _ = init_run(root, "experiment1", 4, 1)
    before = snapshot(root)
    with pytest.raises(LayoutError, match="generation 0 exists already") as caught:
        init_run(root, "experiment1", 4, 2)
    assert caught.value.path == layout.generation_dir(0) and "--force" in str(caught.value)
    assert snapshot(root) == before
    init_run(root, "experiment1", 3, 2, force=True)
    assert layout.genome_ids(0) == ["g0000-00", "g0000-01", "g0000-02"]  # replaced, not added to
    assert read_settings(layout).seed == 2 and snapshot(root) != before


def test_force_is_refused_once_generations_were_bred(tmp_path: Path) -> None:
    root = tmp_path / "run"
    layout, _, _ = init_run(root, "experiment1", 4, 1)
    layout.generation_dir(2).mkdir()
    before = snapshot(root)
    with pytest.raises(LayoutError, match="generations up to 2 were bred from it"):
        init_run(root, "experiment1", 4, 2, force=True)
    assert snapshot(root) == before


def test_bad_arguments_write_nothing(tmp_path: Path) -> None:
    with pytest.raises(LayoutError, match="at least 2 genomes, not 1"):
        init_run(tmp_path / "a", "experiment1", 1, 1)
    with pytest.raises(ProfileError):
        init_run(tmp_path / "b", "no-such-profile", 4, 1)
    assert list(tmp_path.iterdir()) == []


def test_read_settings_names_a_missing_or_damaged_file(tmp_path: Path) -> None:
    layout = Layout(tmp_path)
    with pytest.raises(LayoutError, match="terravolve init") as caught:
        read_settings(layout)
    assert caught.value.path == layout.settings_file
    layout.genomes_dir.mkdir()
    layout.settings_file.write_text("profile = \n", encoding="utf-8")
    with pytest.raises(LayoutError, match="not valid TOML"):
        read_settings(layout)
    layout.settings_file.write_text('profile = "experiment1"\nprofile_file = "x"\npopulation = 4\n',
                                    encoding="utf-8")
    with pytest.raises(LayoutError, match="missing setting 'seed'"):
        read_settings(layout)


def test_read_settings_names_a_setting_of_the_wrong_kind(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 1)
    text = layout.settings_file.read_text(encoding="utf-8")
    layout.settings_file.write_text(text.replace("seed = 1", 'seed = "one"'), encoding="utf-8")
    with pytest.raises(LayoutError, match="seed"):
        read_settings(layout)


def test_settings_toml_has_elite_only_when_the_profile_sets_it() -> None:
    assert "elite" not in RunSettings("p", "p.toml", 1, 4).to_toml()
    assert "elite = 2" in RunSettings("p", "p.toml", 1, 4, 2).to_toml()
    assert RunSettings("p", "p.toml", 1, 4).to_toml().startswith("# Terravolve run settings")


def test_the_first_render_records_the_runs_size_and_quality_and_later_ones_keep_them(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 1)
    assert read_settings(layout).size is None and read_settings(layout).quality is None  # as older runs
    assert run_render_settings(layout, None, None) == ((320, 240), "draft")
    assert record_render_settings(layout, (80, 60), "draft")
    assert 'size = "80x60"' in layout.settings_file.read_text(encoding="utf-8")
    assert not record_render_settings(layout, (64, 48), "final")  # recorded once, never changed
    settings = read_settings(layout)
    assert (settings.size, settings.quality, settings.seed) == ((80, 60), "draft", 1)
    assert run_render_settings(layout, None, None) == ((80, 60), "draft")
    assert run_render_settings(layout, (64, 48), "final") == ((64, 48), "final")  # render's override
    assert run_render_settings(layout, (80, 60), None, same_as_run=True) == ((80, 60), "draft")
    for size, quality, name in (((320, 240), None, "size"), (None, "final", "quality")):
        with pytest.raises(SettingsError, match=f"this run renders at {name} ") as caught:
            run_render_settings(layout, size, quality, same_as_run=True)
        assert caught.value.exit_code == 3 and caught.value.path == layout.settings_file


def test_a_run_of_an_older_version_renders_at_the_size_of_its_pictures(tmp_path: Path) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 1)
    write_png(layout.picture_file("g0000-01"), np.zeros((36, 48, 3), np.uint8))
    layout.autopilot_record(0).write_text('decided_by = "gcf"\nquality = "final"\n', encoding="utf-8")
    assert rendered_settings(layout) == ((48, 36), "final")
    assert run_render_settings(layout, None, None, same_as_run=True) == ((48, 36), "final")


@pytest.mark.parametrize("line, message", [('size = "big"', "setting 'size'"), ("size = 320", "setting 'size'"),
                                           ('quality = "best"', "setting 'quality'")])
def test_read_settings_refuses_a_bad_size_or_quality(tmp_path: Path, line: str, message: str) -> None:
    layout, _, _ = init_run(tmp_path / "run", "experiment1", 4, 1)
    with layout.settings_file.open("a", encoding="utf-8") as handle:
        handle.write(line + "\n")
    with pytest.raises(LayoutError, match=message):
        read_settings(layout)


@pytest.mark.parametrize("kind", ["fifo", "folder", "deep", "huge"])
def test_run_settings_that_cannot_be_read_stop_a_render_with_one_line(tmp_path: Path, kind: str) -> None:
    import os
    import subprocess
    import sys

    layout, _, _ = init_run(tmp_path / "run", "experiment1", 2, 1)
    settings = layout.settings_file
    settings.unlink()
    if kind == "fifo":
        os.mkfifo(settings)
    elif kind == "folder":
        settings.mkdir()
    elif kind == "deep":
        settings.write_text("a = " + "[" * 3000 + "]" * 3000 + "\n", encoding="utf-8")
    else:
        settings.write_text("seed = " + "9" * 5000 + "\n", encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "terravolve", "render", "--root", str(layout.root), "-q"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 3, done.stderr
    assert done.stderr.count("\n") == 1 and "run.toml" in done.stderr and "Traceback" not in done.stderr
    assert not layout.all_pictures(0)  # nothing rendered with made-up settings
