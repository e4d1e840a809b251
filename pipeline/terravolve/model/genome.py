"""Genomes: immutable sets of 8-bit gene codes (the paper's 20, and a profile's extra
genes), with their bounds and origin."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from terravolve.core.errors import GenomeError
from terravolve.core.paths import genome_id, parse_genome_id
from terravolve.model.genes import (
    CODE_MAX,
    COLOURS,
    GENE_NAMES,
    HSL,
    GeneSpec,
    base_gene_names,
    canonical_names,
    colour_space,
    decode_gene,
    material_rgb,
)
from terravolve.model.profile import Profile

if TYPE_CHECKING:  # numpy is imported where arrays are made: reading a genome needs none
    import numpy as np
    import numpy.typing as npt

#: ``branch``: a copy of a genome from outside the run (``terravolve branch``, ``init --from``).
ORIGIN_KINDS = ("random", "bred", "elite", "manual", "branch")


@dataclass(frozen=True)
class Operation:
    """One operator applied to make a genome, with its parameters as text."""

    name: str
    params: tuple[tuple[str, str], ...] = ()

    def param(self, key: str) -> str | None:
        return dict(self.params).get(key)


@dataclass(frozen=True)
class Origin:
    """Where a genome came from: random, bred from parents, an elite copy, or a branch.

    A ``branch`` copies one genome from outside the run: its one parent is that
    genome's id in ``source_run`` (a run folder's absolute path), or, for a genome
    file outside any run, ``source_file`` (the file's absolute path) names it.
    """

    kind: str
    seed: int | None = None
    parents: tuple[str, ...] = ()
    operations: tuple[Operation, ...] = ()
    source_run: str | None = None
    source_file: str | None = None

    def branched_from(self) -> str | None:
        """``g0003-07 of run /runs/a`` (or ``g0003-07 of file /x/mine.xml``) for a branch, else None."""
        if self.kind != "branch" or not self.parents:
            return None
        if self.source_run is not None:
            return f"{self.parents[0]} of run {self.source_run}"
        return f"{self.parents[0]} of file {self.source_file}"


@dataclass(frozen=True)
class Genome:
    """One landscape's genes: codes in canonical gene order, bounds per gene.

    The genes are the paper's 20 (each material's colour as R, G, B or, in a profile that
    says so, as hue, saturation, lightness) and any of the extra genes (genes.EXTRA_GENES)
    its profile adds: a genome's genes are its profile's.
    """

    id: str
    generation: int
    profile: str
    specs: tuple[GeneSpec, ...]
    codes: tuple[int, ...]
    origin: Origin = field(default_factory=lambda: Origin("manual"))

    def __post_init__(self) -> None:
        parse_genome_id(self.id)
        names = self.gene_names
        base = base_gene_names(names)
        if base is None or names[:len(base)] != base or canonical_names(names) != names:
            raise GenomeError("genes must be the paper's 20 genes (each colour's three in one space), "
                              "then known extra genes, in canonical order")
        if len(self.codes) != len(names):
            raise GenomeError(f"{len(self.codes)} codes for {len(names)} genes")
        for spec, code in zip(self.specs, self.codes, strict=True):
            if not 0 <= code <= CODE_MAX:
                raise GenomeError(f"gene {spec.name}: code {code} is outside 0..{CODE_MAX}")
            if spec.static and code != 0:
                raise GenomeError(f"gene {spec.name} is static: its code must be 0")

    @property
    def gene_names(self) -> tuple[str, ...]:
        """The genome's genes, in canonical order."""
        return tuple(s.name for s in self.specs)

    @property
    def extra_genes(self) -> tuple[str, ...]:
        """The genes beyond the paper's 20 (empty for a genome of experiment1 or 2)."""
        return self.gene_names[len(GENE_NAMES):]

    @property
    def values(self) -> Mapping[str, float]:
        """Decoded value of every gene, by name."""
        return {s.name: decode_gene(c, s) for s, c in zip(self.specs, self.codes, strict=True)}

    def code(self, name: str) -> int:
        return self.codes[self.gene_names.index(name)]

    @property
    def hsl_colours(self) -> tuple[str, ...]:
        """The materials whose colour genes are hue, saturation and lightness (empty for the paper's)."""
        return tuple(m for m in COLOURS if colour_space(self.gene_names, m) == HSL)

    def colour(self, material: str) -> tuple[float, float, float]:
        """A material's colour (sand, rock, grass) as sRGB in 0..255, decoded from its three genes."""
        return material_rgb(self.values, material)

    def to_dict(self) -> dict[str, object]:
        """The genome for ``show --json``: identity, origin, and every gene with its range."""
        values = self.values
        origin: dict[str, object] = {
            "kind": self.origin.kind, "seed": self.origin.seed, "parents": list(self.origin.parents),
            "operations": [{"name": op.name, **dict(op.params)} for op in self.origin.operations]}
        for key, source in (("run", self.origin.source_run), ("file", self.origin.source_file)):
            if source is not None:  # a branch's source
                origin[key] = source
        return {
            "id": self.id, "generation": self.generation, "profile": self.profile, "origin": origin,
            "genes": [{"name": s.name, "code": code, "value": values[s.name], "minimum": s.minimum,
                       "maximum": s.maximum, "static": s.static, "unit": s.unit}
                      for s, code in zip(self.specs, self.codes, strict=True)],
        }

    def code_array(self) -> npt.NDArray[np.uint8]:
        import numpy as np

        return np.array(self.codes, dtype=np.uint8)

    def evolved_mask(self) -> npt.NDArray[np.bool_]:
        """True for genes that evolve, False for static ones."""
        import numpy as np

        return np.array([not s.static for s in self.specs])

    def derive(self, gid: str, codes: npt.ArrayLike, origin: Origin) -> Genome:
        """A new genome with these codes, the same bounds and the given origin."""
        import numpy as np

        generation, _ = parse_genome_id(gid)
        new_codes = tuple(int(c) for c in np.asarray(codes).tolist())
        return replace(self, id=gid, generation=generation, codes=new_codes, origin=origin)


def random_genomes(profile: Profile, generation: int, count: int, seed: int) -> list[Genome]:
    """``count`` genomes with uniform random codes (static genes hold code 0)."""
    if count < 1:
        raise ValueError("a population needs at least one genome")
    import numpy as np

    rng = np.random.default_rng(seed)
    codes = rng.integers(0, CODE_MAX + 1, size=(count, len(profile.specs)))
    codes[:, [s.static for s in profile.specs]] = 0
    origin = Origin("random", seed=seed)
    return [
        Genome(genome_id(generation, i), generation, profile.name, profile.specs,
               tuple(int(c) for c in row), origin)
        for i, row in enumerate(codes)
    ]
