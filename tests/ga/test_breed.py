"""Breeding a generation: reproducible files, honest origins, elites, refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terravolve.core.errors import GenomeError, LayoutError, RankingError, TerravolveError
from terravolve.core.paths import Layout
from terravolve.ga.breed import BreedSettings, breed_genomes, derive_seed, replay_origin
from terravolve.ga.crossover import apply_swap, recorded_swap
from terravolve.ga.mutation import parse_flips
from terravolve.ga.selection import DEFAULT_PRESSURE
from terravolve.model.genes import GeneSpec
from terravolve.model.genome import random_genomes
from terravolve.model.genome_xml import read_genome, write_genome
from terravolve.model.profile import load_profile
from terravolve.rank.ranking import effective_ranking, read_bred_ranking
from terravolve.run.autopilot import breed_next
from terravolve.run.breeding import (
    breed,
    default_elite,
    default_seed,
    next_free_ids,
    read_generation,
    resolve_breed_settings,
    select_parents,
)
from terravolve.run.settings import init_run
from tests.helpers.runs import make_run, place_pictures, rename, write_scores


def _files(layout: Layout, generation: int) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in layout.genome_files(generation)}


def test_same_inputs_and_seed_give_byte_identical_files(tmp_path: Path) -> None:
    layouts = [make_run(tmp_path / name, population=10, seed=4) for name in ("a", "b")]
    for layout in layouts:
        breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=1234, elite=1))
    assert _files(layouts[0], 1) == _files(layouts[1], 1)
    assert len(_files(layouts[0], 1)) == 10
    other = make_run(tmp_path / "c", population=10, seed=4)
    breed(other, 0, effective_ranking(other, 0), resolve_breed_settings(other, 0, seed=1235, elite=1))
    assert _files(other, 1) != _files(layouts[0], 1)


def test_default_seed_is_derived_from_the_run(tmp_path: Path) -> None:
    layouts = [make_run(tmp_path / name, population=6, seed=9) for name in ("a", "b")]
    for layout in layouts:
        breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0))
    assert _files(layouts[0], 1) == _files(layouts[1], 1)
    assert default_seed(layouts[0], 0) == derive_seed(9, 0) != derive_seed(9, 1) != derive_seed(10, 0)
    child = read_genome(layouts[0].genome_file("g0001-03"))
    assert child.origin.seed == derive_seed(9, 0)


def test_children_name_real_parents_and_the_bits_that_changed(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=16, seed=2)
    parents = {g.id: g for g in read_generation(layout, 0)}
    offspring = breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=5, elite=2, mutation_rate=0.05))
    assert [g.id for g in offspring] == [f"g0001-{i:02d}" for i in range(16)]
    assert [g.id for g in read_generation(layout, 1)] == [g.id for g in offspring]
    flipped_total = 0
    for child in offspring:
        assert set(child.origin.parents) <= set(parents)
        assert (replay_origin(child, parents) == child.code_array()).all()
        if child.origin.kind == "elite":
            continue
        own, other = (parents[p] for p in child.origin.parents)
        assert child.origin.kind == "bred" and child.origin.seed == 5 and own.id != other.id
        names = [op.name for op in child.origin.operations]
        assert names == ["selection", "crossover", "mutation"]
        crossed = apply_swap(own.code_array(), other.code_array(),
                             recorded_swap(child.origin.operations[1], child.evolved_mask()))
        changed = np.unpackbits((crossed ^ child.code_array())[:, None], axis=1, bitorder="little")
        bits = child.origin.operations[2].param("bits")
        assert bits is not None
        flips = parse_flips(bits)
        assert sorted(zip(*np.nonzero(changed), strict=True)) == flips
        flipped_total += len(flips)
    assert flipped_total > 0


def test_elites_are_the_best_copied_unchanged(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=8, seed=3)
    pictures = place_pictures(layout)
    rename(pictures["g0000-05"], "1-")
    rename(pictures["g0000-02"], "2-")
    offspring = breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=1, elite=2))
    for elite, original in zip(offspring[:2], ("g0000-05", "g0000-02"), strict=True):
        source = read_genome(layout.genome_file(original))
        assert elite.origin.kind == "elite" and elite.origin.parents == (original,)
        assert elite.codes == source.codes and elite.specs == source.specs
        assert elite.generation == 1
    assert all(g.origin.kind == "bred" for g in offspring[2:])


def test_default_elite_comes_from_the_run_settings(tmp_path: Path) -> None:
    experiment = make_run(tmp_path / "exp", population=6)
    assert default_elite(experiment) == 0  # the paper's experiments keep no elite
    offspring = breed(experiment, 0, effective_ranking(experiment, 0), resolve_breed_settings(experiment, 0))
    assert all(g.origin.kind == "bred" for g in offspring)
    profile = tmp_path / "mine.toml"
    source = load_profile("experiment1").source
    assert source is not None
    text = (source.read_text())
    profile.write_text(text.replace("elite = 0", ""))
    layout, _, _ = init_run(tmp_path / "mine", str(profile), 6, 1)
    assert default_elite(layout) == 1
    assert [g.origin.kind for g in breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0))].count("elite") == 1


def test_user_ranked_parents_are_drawn_most(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=16, seed=6)
    layout.person_ranking_file(0).parent.mkdir(parents=True)
    layout.person_ranking_file(0).write_text("g0000-09\ng0000-13\ng0000-04\n")
    ranking = effective_ranking(layout, 0)
    genomes = read_generation(layout, 0)
    ranked = [next(g for g in genomes if g.id == gid) for gid in ranking.ids]
    top = {"g0000-09", "g0000-13", "g0000-04"}
    drawn = [p for seed in range(60) for child in breed_genomes(ranked, 1, BreedSettings(seed, 0))
             for p in child.origin.parents]
    assert sum(p in top for p in drawn) / len(drawn) > 1.5 * 3 / 16


def test_static_genes_and_bounds_survive(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=6, profile="experiment2")
    offspring = breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=3, mutation_rate=1.0))
    profile = load_profile("experiment2")
    for child in offspring:
        assert child.specs == read_genome(layout.genome_file("g0000-00")).specs
        assert all(child.code(s.name) == 0 for s in profile.specs if s.static)
        assert all(s.minimum <= v <= s.maximum for s, v in zip(child.specs, child.values.values(), strict=True))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(0, 2**32 - 1), st.sampled_from(["per-gene", "single-point", "uniform"]),
       st.floats(0, 1), st.sampled_from(["experiment1", "experiment2", "explorer"]), st.data())
def test_every_child_is_valid_and_parents_untouched(population: int, seed: int, kind: str, rate: float,
                                                    profile_name: str, data: st.DataObject) -> None:
    profile = load_profile(profile_name)
    ranked = random_genomes(profile, 2, population, seed=seed % 1000)
    before = [g.codes for g in ranked]
    elite = data.draw(st.integers(0, population))
    offspring = breed_genomes(ranked, 3, BreedSettings(seed, elite, crossover_kind=kind, crossover_rate=rate,
                              mutation_rate=data.draw(st.one_of(st.none(), st.floats(0, 1)))))
    assert len(offspring) == population and [g.codes for g in ranked] == before
    assert len({g.id for g in offspring}) == population
    for child in offspring:
        assert child.generation == 3 and child.specs == profile.specs
        assert all(0 <= c <= 255 for c in child.codes)
        assert all(child.code(s.name) == 0 for s in profile.specs if s.static)
        assert (replay_origin(child, {g.id: g for g in ranked}) == child.code_array()).all()


def test_records_the_ranking_it_was_bred_from(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    write_scores(layout, 0, {"g0000-02": 5.0})
    ranking = effective_ranking(layout, 0, scores={"g0000-02": 5.0}, measure_name="gcf")
    bred = breed_next(layout, 0, settings=resolve_breed_settings(layout, 0, seed=1))
    assert bred.ranking == ranking and read_bred_ranking(layout, 0) == ranking
    assert [g.id for g in bred.genomes] == [g.id for g in read_generation(layout, 1)]


def test_breed_alone_writes_genomes_but_no_decision(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=1))
    assert len(layout.genome_files(1)) == 4 and read_bred_ranking(layout, 0) is None


def test_breed_settings_resolve_the_defaults(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4, seed=9)
    assert resolve_breed_settings(layout, 2) == BreedSettings(derive_seed(9, 2), 0, DEFAULT_PRESSURE)
    assert resolve_breed_settings(layout, 2, seed=7, elite=1, pressure=1.5) == BreedSettings(7, 1, 1.5)


def test_select_parents_are_the_pairs_breed_draws(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=7, seed=5)
    pairs = select_parents(layout, 0, elite=1)
    offspring = breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, elite=1))
    assert len(pairs) == 3 and [c.origin.parents for c in offspring[1::2]] == pairs


def test_refuses_to_overwrite_unless_forced(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    ranking = effective_ranking(layout, 0)
    breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=1))
    first = _files(layout, 1)
    with pytest.raises(LayoutError, match="exists already"):
        breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=2))
    assert _files(layout, 1) == first
    breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=2), force=True)
    assert _files(layout, 1) != first
    breed(layout, 1, effective_ranking(layout, 1), resolve_breed_settings(layout, 1, seed=1))
    with pytest.raises(LayoutError, match="bred from"):
        breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=3), force=True)


def test_refuses_parents_whose_bounds_differ(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    odd = read_genome(layout.genome_file("g0000-01"))
    specs = tuple(GeneSpec(s.name, s.minimum, s.maximum + 1) if s.name == "terrain_height" else s
                  for s in odd.specs)
    write_genome(odd.__class__(odd.id, 0, odd.profile, specs, odd.codes, odd.origin), layout.generation_dir(0))
    with pytest.raises(GenomeError, match="g0000-01.xml.*terrain_height"):
        breed(layout, 0, effective_ranking(layout, 0), resolve_breed_settings(layout, 0, seed=1))
    with pytest.raises(GenomeError, match="g0000-01.xml.*terrain_height"):
        breed_next(layout, 0, settings=resolve_breed_settings(layout, 0, seed=1))
    assert not layout.generation_dir(1).exists() and not layout.bred_ranking_file(0).exists()


def test_refuses_a_ranking_of_other_genomes(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=4)
    ranking = effective_ranking(layout, 0)
    layout.genome_file("g0000-03").unlink()
    with pytest.raises(RankingError):
        breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=1))
    assert not layout.generation_dir(1).exists()


def test_odd_population_and_elite_bounds(tmp_path: Path) -> None:
    layout = make_run(tmp_path, population=5)
    ranking = effective_ranking(layout, 0)
    assert len(breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=1, elite=0))) == 5
    with pytest.raises(TerravolveError, match="elite 6"):
        breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=1, elite=6), force=True)
    assert [g.origin.kind for g in breed(layout, 0, ranking, resolve_breed_settings(layout, 0, seed=1, elite=5), force=True)] == ["elite"] * 5


def test_next_free_ids(tmp_path: Path) -> None:
    assert next_free_ids(tmp_path / "none", 4, 2) == ["g0004-00", "g0004-01"]
    (tmp_path / "g0004-07.xml").write_text("")
    (tmp_path / "g0003-20.xml").write_text("")
    assert next_free_ids(tmp_path, 4, 2) == ["g0004-08", "g0004-09"]
