"""Tests of terravolve.model.genome: a genome's checks, its decoded values, its JSON form, derived genomes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from terravolve.core.errors import GenomeError
from terravolve.model.genes import GENE_NAMES, decode_gene
from terravolve.model.genome import Genome, Operation, Origin, random_genomes
from terravolve.model.profile import Profile
from tests.helpers.runs import make_genome


def test_to_dict_is_identity_origin_and_every_gene(experiment1: Profile) -> None:
    origin = Origin("bred", seed=5, parents=("g0001-02", "g0001-06"),
                    operations=(Operation("crossover", (("kind", "uniform"), ("mask", "00ff"))),
                                Operation("mutation", (("rate", "0.05"), ("bits", "3:7")))))
    base = make_genome(experiment1, "g0002-04", 200, sun_elevation=0)
    genome = base.derive(base.id, base.codes, origin)
    data = genome.to_dict()
    assert json.loads(json.dumps(data)) == data  # plain JSON, as show --json prints it
    assert (data["id"], data["generation"], data["profile"]) == ("g0002-04", 2, "experiment1")
    assert data["origin"] == {"kind": "bred", "seed": 5, "parents": ["g0001-02", "g0001-06"],
                              "operations": [{"name": "crossover", "kind": "uniform", "mask": "00ff"},
                                             {"name": "mutation", "rate": "0.05", "bits": "3:7"}]}
    genes = data["genes"]
    assert isinstance(genes, list) and [g["name"] for g in genes] == list(GENE_NAMES)
    for gene, spec in zip(genes, experiment1.specs, strict=True):
        assert (gene["minimum"], gene["maximum"], gene["static"], gene["unit"]) == (
            spec.minimum, spec.maximum, spec.static, spec.unit)
        assert gene["code"] == (0 if spec.static else 0 if spec.name == "sun_elevation" else 200)
        assert gene["value"] == decode_gene(gene["code"], spec)


def test_values_and_codes_by_name(experiment1: Profile) -> None:
    genome = make_genome(experiment1, "g0000-00", 0, sun_elevation=255)
    spec = experiment1.spec("sun_elevation")
    assert genome.code("sun_elevation") == 255
    assert genome.values["sun_elevation"] == spec.maximum
    assert list(genome.values) == list(GENE_NAMES)
    assert genome.code_array().dtype == np.uint8 and genome.code_array().tolist() == list(genome.codes)
    assert genome.evolved_mask().tolist() == [not s.static for s in experiment1.specs]


def test_a_genome_checks_its_id_genes_and_codes(experiment2: Profile) -> None:
    specs, codes = experiment2.specs, make_genome(experiment2, "g0000-00").codes
    Genome("g0000-00", 0, "experiment2", specs, codes)
    with pytest.raises(GenomeError, match="is not a genome id"):
        Genome("genome-1", 0, "experiment2", specs, codes)
    with pytest.raises(GenomeError, match="canonical order"):
        Genome("g0000-00", 0, "experiment2", tuple(reversed(specs)), codes)
    with pytest.raises(GenomeError, match="19 codes for 20 genes"):
        Genome("g0000-00", 0, "experiment2", specs, codes[:-1])
    sun = GENE_NAMES.index("sun_elevation")
    with pytest.raises(GenomeError, match="gene sun_elevation: code 256 is outside 0..255"):
        Genome("g0000-00", 0, "experiment2", specs, codes[:sun] + (256,) + codes[sun + 1:])
    sand = GENE_NAMES.index("sand_r")  # static in experiment2
    assert specs[sand].static
    with pytest.raises(GenomeError, match="gene sand_r is static: its code must be 0"):
        Genome("g0000-00", 0, "experiment2", specs, codes[:sand] + (1,) + codes[sand + 1:])


def test_derive_makes_a_new_genome_and_leaves_the_old(experiment1: Profile) -> None:
    parent = make_genome(experiment1, "g0001-03", 10)
    origin = Origin("elite", None, ("g0001-03",))
    child = parent.derive("g0002-00", np.array(parent.codes, dtype=np.uint8), origin)
    assert (child.id, child.generation, child.origin) == ("g0002-00", 2, origin)
    assert child.codes == parent.codes and all(type(c) is int for c in child.codes)
    assert child.specs == parent.specs and child.profile == parent.profile
    assert (parent.id, parent.generation, parent.origin.kind) == ("g0001-03", 1, "manual")
    with pytest.raises(GenomeError):
        parent.derive("g0002-01", [300] * len(GENE_NAMES), origin)


def test_random_genomes_follow_the_seed_and_keep_static_genes_at_zero(experiment2: Profile) -> None:
    first = random_genomes(experiment2, 2, 6, seed=4)
    assert first == random_genomes(experiment2, 2, 6, seed=4)
    assert first != random_genomes(experiment2, 2, 6, seed=5)
    assert [g.id for g in first] == [f"g0002-0{i}" for i in range(6)]
    assert all(g.origin == Origin("random", seed=4) and g.generation == 2 for g in first)
    static = [s.name for s in experiment2.specs if s.static]
    assert all(g.code(name) == 0 for g in first for name in static)
    with pytest.raises(ValueError):
        random_genomes(experiment2, 0, 0, seed=1)


def test_an_operations_parameters_by_name() -> None:
    operation = Operation("mutation", (("rate", "0.1"), ("bits", "")))
    assert operation.param("rate") == "0.1" and operation.param("bits") == ""
    assert operation.param("seed") is None
