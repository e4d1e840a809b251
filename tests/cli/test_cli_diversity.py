"""The diversity guard from the command line (breed's flag, the run's setting) and the diversity
per generation in ``history`` and ``history --json``."""

from __future__ import annotations

import itertools
import json

import pytest

from terravolve.core.paths import Layout
from terravolve.ga.diversity import gene_diversity, is_immigrant
from terravolve.model.genome_xml import read_genome, write_genome
from tests.helpers.cli import invoke
from tests.helpers.runs import make_run, place_pictures, write_scores


def _collapsed_run(layout: Layout) -> Layout:
    """Generation 0 made sixteen copies of its first genome, scored by gcf."""
    genomes = [read_genome(p) for p in layout.genome_files(0)]
    for genome in genomes:
        write_genome(genome.derive(genome.id, genomes[0].codes, genome.origin), layout.generation_dir(0))
    write_scores(layout, 0, {g.id: float(i) for i, g in enumerate(genomes)})
    return layout


@pytest.fixture
def collapsed(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    return _collapsed_run(make_run(tmp_path_factory.mktemp("guard") / "run", population=16,
                                   profile="landscape", seed=5))


def _immigrants(layout: Layout, generation: int = 1) -> list[str]:
    return [g.id for g in (read_genome(p) for p in layout.genome_files(generation)) if is_immigrant(g)]


def test_breed_leaves_the_guard_off_unless_asked(collapsed: Layout) -> None:
    result = invoke("breed", "--root", collapsed.root)
    assert result.exit_code == 0, result.output
    assert _immigrants(collapsed) == [] and "diversity guard" not in result.output
    again = invoke("breed", "0", "--root", collapsed.root, "--force", "--diversity-guard")
    assert again.exit_code == 0, again.output
    immigrants = _immigrants(collapsed)
    assert 1 <= len(immigrants) <= 4 and f"{len(immigrants)} near-duplicates replaced" in again.output
    assert "g0001-00" not in immigrants  # the elite


def test_the_run_setting_switches_it_and_the_flag_wins(collapsed: Layout) -> None:
    with collapsed.settings_file.open("a", encoding="utf-8") as handle:
        handle.write("diversity_guard = true\ndiversity_threshold = 0.3\n")
    assert invoke("breed", "--root", collapsed.root).exit_code == 0
    assert _immigrants(collapsed)
    for genome in (read_genome(p) for p in collapsed.genome_files(1)):
        if is_immigrant(genome):
            assert genome.origin.operations[0].param("threshold") == "0.3"
    assert invoke("breed", "0", "--root", collapsed.root, "--force", "--no-diversity-guard").exit_code == 0
    assert _immigrants(collapsed) == []


def test_a_damaged_guard_setting_is_refused_naming_the_file(collapsed: Layout) -> None:
    with collapsed.settings_file.open("a", encoding="utf-8") as handle:
        handle.write('diversity_threshold = "high"\n')
    result = invoke("breed", "--root", collapsed.root, "--diversity-guard")
    assert result.exit_code == 3
    assert "run.toml" in result.output and "diversity_threshold" in result.output
    assert not collapsed.generation_dir(1).exists()


def test_history_shows_the_gene_and_picture_diversity(tmp_path_factory: pytest.TempPathFactory) -> None:
    layout = make_run(tmp_path_factory.mktemp("history") / "run", population=6, seed=2)
    place_pictures(layout, 0, grey_step=40)
    rows = json.loads(invoke("history", "--root", layout.root, "--json").output)
    genomes = [read_genome(p) for p in layout.genome_files(0)]
    diversity = rows[0]["diversity"]
    assert diversity["genes"] == pytest.approx(gene_diversity(genomes))
    # flat greys 0, 40, …, 200: a pair's thumbnails differ by 40/255 times the index difference
    expected = sum(abs(a - b) for a, b in itertools.combinations(range(6), 2)) / 15 * 40 / 255
    assert diversity["pictures"] == pytest.approx(expected, abs=1e-9)
    assert diversity["immigrants"] == 0
    text = invoke("history", "--root", layout.root).output
    assert "diversity g/p" in text and f"{gene_diversity(genomes):.3f}/{expected:.3f}" in text


def test_history_of_a_generation_without_pictures_has_no_picture_diversity(collapsed: Layout) -> None:
    assert invoke("breed", "--root", collapsed.root, "--diversity-guard").exit_code == 0
    rows = json.loads(invoke("history", "--root", collapsed.root, "--json").output)
    assert rows[0]["diversity"]["genes"] == 0.0 and rows[0]["diversity"]["pictures"] is None
    assert rows[1]["diversity"]["immigrants"] == len(_immigrants(collapsed)) > 0
    assert rows[1]["diversity"]["genes"] > rows[0]["diversity"]["genes"]


def test_the_guard_is_on_for_the_autopilot_unless_the_run_says_off(collapsed: Layout) -> None:
    from terravolve.ga.diversity import DEFAULT_THRESHOLD
    from terravolve.run.breeding import resolve_breed_settings

    assert resolve_breed_settings(collapsed, 0, autopilot=True).diversity_threshold == DEFAULT_THRESHOLD
    assert resolve_breed_settings(collapsed, 0).diversity_threshold is None
    assert resolve_breed_settings(collapsed, 0, autopilot=True, guard=False).diversity_threshold is None
    with collapsed.settings_file.open("a", encoding="utf-8") as handle:
        handle.write("diversity_guard = false\n")
    assert resolve_breed_settings(collapsed, 0, autopilot=True).diversity_threshold is None
    assert resolve_breed_settings(collapsed, 0, guard=True).diversity_threshold == DEFAULT_THRESHOLD
