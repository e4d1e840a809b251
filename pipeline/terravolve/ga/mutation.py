"""Bit-flip mutation of 8-bit gene codes (paper §5.4.2).

Each bit of each evolved gene flips independently with a probability, the
*rate*. By default the rate is 1 / (8 × number of evolved genes), so a child
has on average one flipped bit over its evolved genes (0.00625 when all 20
of the paper's genes evolve), like the paper's single flip "at a random selection point",
while leaving the number of flips random. Bit b is the one worth 2**b.
Static genes are never touched.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
import numpy.typing as npt

from terravolve.ga.crossover import Codes, as_codes, evolved_genes
from terravolve.model.genes import CODE_BITS, GENE_NAMES
from terravolve.model.genome import Genome, Operation, Origin


def locked_mask(genome: Genome, locked: Collection[str]) -> npt.NDArray[np.bool_]:
    """True for the genome's genes named in ``locked`` (names it lacks are ignored)."""
    return np.array([name in locked for name in genome.gene_names], dtype=bool)


#: A flipped bit: (index of the gene in the genome's canonical order, bit number, 0 = least significant).
Flip = tuple[int, int]


def default_rate(n_evolved: int) -> float:
    """The per-bit rate giving one flipped bit per child on average (0 if nothing evolves)."""
    return 1.0 / (CODE_BITS * n_evolved) if n_evolved else 0.0


def mutate(codes: npt.ArrayLike, rng: np.random.Generator, rate: float | None = None,
           mask_static: npt.ArrayLike | None = None) -> tuple[Codes, list[Flip]]:
    """Flip each evolved bit with probability ``rate``; the input is not modified.

    Args:
        codes: the gene codes (0..255 each).
        rng: the generator of every random choice; one draw of
            ``rng.random((genes, 8))`` whatever the rate.
        rate: per-bit flip probability in [0, 1]; None for default_rate.
        mask_static: True for static genes (never flipped); None when all evolve.

    Returns:
        The new codes and the flipped (gene, bit) pairs, in gene then bit order.
    """
    original = as_codes(codes)
    evolved = evolved_genes(original.size, mask_static)
    if rate is None:
        rate = default_rate(int(evolved.sum()))
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"mutation rate must lie in [0, 1], not {rate:g}")
    # Column j of the draw is bit j (value 2**j).
    flips = (rng.random((original.size, CODE_BITS)) < rate) & evolved[:, None]
    genes, bits = np.nonzero(flips)
    flipped = list(zip(genes.tolist(), bits.tolist(), strict=True))
    return apply_flips(original, flipped), flipped


def apply_flips(codes: npt.ArrayLike, flips: list[Flip]) -> Codes:
    """Codes with the given bits flipped (a fresh array)."""
    result = as_codes(codes)
    for gene, bit in flips:
        result[gene] ^= np.uint8(1 << bit)
    return result


def format_flips(flips: list[Flip], names: Sequence[str] = GENE_NAMES) -> str:
    """The origin's text of flipped bits: ``sun_heading:2,water_level:7``.

    ``names`` are the genome's genes, in the order the flips' indexes count.
    """
    return ",".join(f"{names[gene]}:{bit}" for gene, bit in flips)


def parse_flips(text: str, names: Sequence[str] = GENE_NAMES) -> list[Flip]:
    """The flipped bits of an origin's text (format_flips's inverse, over the genome's ``names``).

    Raises:
        ValueError: when the text names an unknown gene or a bit outside 0..7.
    """
    flips: list[Flip] = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, _, bit_text = item.partition(":")
        if name not in names or not bit_text.isdigit() or int(bit_text) >= CODE_BITS:
            raise ValueError(f"{item!r} is not gene:bit")
        flips.append((list(names).index(name), int(bit_text)))
    return flips


def mutation_operation(flips: list[Flip], rate: float, *, seed: int | None = None,
                       names: Sequence[str] = GENE_NAMES) -> Operation:
    """The origin record of one mutation: its rate, the flipped bits (of genes ``names``), its own seed if any."""
    params: tuple[tuple[str, str], ...] = (("rate", repr(float(rate))), ("bits", format_flips(flips, names)))
    if seed is not None:
        params += (("seed", str(seed)),)
    return Operation("mutation", params)


def mutate_genome(genome: Genome, rng: np.random.Generator, *, rate: float | None = None,
                  gid: str | None = None, seed: int | None = None, locked: Collection[str] = ()) -> Genome:
    """A mutated copy of a genome, its origin extended by the mutation.

    Args:
        genome: the genome to mutate (not modified).
        rng: the generator of every random choice.
        rate: per-bit flip probability; None for default_rate.
        gid: the new genome's id; None keeps the id (the usual step after a
            crossover, whose children are not yet mutated).
        seed: the seed of ``rng`` when it is not the origin's own (recorded).
        locked: genes the person locked (genomes/locks.toml): never flipped, as static ones;
            the default rate counts only the genes left to evolve.

    Returns:
        With the same id: the origin with the mutation appended (an elite copy
        becomes ``bred``). With a new id: a ``bred`` genome whose parent is ``genome``.
    """
    evolved = genome.evolved_mask() & ~locked_mask(genome, locked)
    resolved = default_rate(int(evolved.sum())) if rate is None else rate
    codes, flips = mutate(genome.code_array(), rng, resolved, ~evolved)
    old = genome.origin
    if gid is None or gid == genome.id:
        # One seed per origin; a mutation drawn from another generator records its own.
        if old.seed is None:
            origin_seed, own_seed = seed, None
        else:
            origin_seed, own_seed = old.seed, (None if seed == old.seed else seed)
        operation = mutation_operation(flips, resolved, seed=own_seed, names=genome.gene_names)
        origin = Origin("bred" if old.kind == "elite" else old.kind, origin_seed, old.parents,
                        (*old.operations, operation))
        return genome.derive(genome.id, codes, origin)
    return genome.derive(gid, codes, Origin("bred", seed, (genome.id,),
                                            (mutation_operation(flips, resolved, names=genome.gene_names),)))
