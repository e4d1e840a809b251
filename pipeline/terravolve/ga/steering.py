"""The person's steering levers, pure (no files): children of one genome, a chosen pair crossed,
one gene swept.

- ``children_of`` ("more like this"): mutation only, of one genome. Its ``strength`` is how far
  values move, not how many bits flip: every gene that evolves (and is not locked) moves by a
  step drawn from a normal distribution of standard deviation ``strength`` × STEP_SCALE codes,
  rounded and clipped to 0..255 (strength 0.1: about 13 codes, 5 % of a gene's range; 1: half
  the range, nearly a fresh genome). A bit flip moves a code by 1 (bit 0) or by 128 (bit 7):
  its effect on the picture is a lottery, so a count of flips cannot say "a little" or "a lot";
  a step size can. At least one gene moves in every child.
- ``cross_pair`` (a chosen pair): each gene (not locked) is taken whole from B with probability
  ``mix`` (0: all A, 1: all B), else from A; then the usual bit-flip mutation.
- ``sweep``: one genome with one gene set to N evenly spaced codes, 0 to 255.

Every result records what was done in its origin, as bit flips a replay can redo
(ga.breed.replay_origin): a step or a sweep is a ``mutation`` of kind ``step`` or ``sweep``
whose ``bits`` are the bits that changed; a pair's crossover is a ``crossover`` of kind ``mix``
with its swap mask. Locked genes are recorded by a ``locks`` operation (ga.breed.locks_record).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from terravolve.core.errors import GenomeError
from terravolve.core.paths import genome_id
from terravolve.ga.breed import locks_record
from terravolve.ga.crossover import CrossoverInfo, apply_swap, bounds_mismatch
from terravolve.ga.mutation import Flip, format_flips, locked_mask, mutate_genome
from terravolve.model.genes import CODE_BITS, CODE_MAX
from terravolve.model.genome import Genome, Operation, Origin

#: The step's standard deviation, in codes, at strength 1 (half the code range).
STEP_SCALE = 128.0
#: "More like this" when no strength is given: small steps (about 13 codes).
DEFAULT_STRENGTH = 0.1
#: A chosen pair's share of genes from B when no mix is given: even.
DEFAULT_MIX = 0.5
#: Codes of a sweep when no number is given.
DEFAULT_STEPS = 8
MAX_STEPS = CODE_MAX + 1
#: Results of children_of and cross_pair when no count is given.
DEFAULT_COUNT = 8


def changed_bits(before: npt.ArrayLike, after: npt.ArrayLike) -> list[Flip]:
    """The (gene, bit) pairs that differ between two codes arrays, in gene then bit order."""
    diff = np.asarray(before, dtype=np.uint8) ^ np.asarray(after, dtype=np.uint8)
    return [(gene, bit) for gene, code in enumerate(diff.tolist()) for bit in range(CODE_BITS) if code >> bit & 1]


def movable_mask(genome: Genome, locked: Sequence[str] = ()) -> npt.NDArray[np.bool_]:
    """True for the genes a lever may change: evolved and not locked.

    Raises:
        GenomeError: every gene that evolves is locked (nothing could change).
    """
    movable = genome.evolved_mask() & ~locked_mask(genome, locked)
    if not movable.any():
        raise GenomeError(f"{genome.id}: every gene that evolves is locked; unlock one "
                          "(terravolve unlock GENE)")
    return movable


def step_codes(codes: npt.ArrayLike, rng: np.random.Generator, strength: float,
               movable: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint8]:
    """Codes moved by normal steps of ``strength`` × STEP_SCALE codes (one draw per gene), at
    least one movable gene by one code; the input is not modified."""
    if not 0.0 < strength <= 1.0:
        raise ValueError(f"strength must lie in (0, 1], not {strength:g}")
    original = np.asarray(codes, dtype=np.int64)
    raw = rng.normal(0.0, strength * STEP_SCALE, size=original.size)
    steps = np.where(movable, np.rint(raw), 0).astype(np.int64)
    moved = np.clip(original + steps, 0, CODE_MAX)
    if np.array_equal(moved, original):
        # the largest draw decides which gene moves by one, and which way (away from a bound)
        gene = int(np.argmax(np.where(movable, np.abs(raw), -1.0)))
        direction = 1 if raw[gene] >= 0 else -1
        if not 0 <= original[gene] + direction <= CODE_MAX:
            direction = -direction
        moved[gene] = original[gene] + direction
    result: npt.NDArray[np.uint8] = moved.astype(np.uint8)
    return result


def step_operation(before: Genome, codes: npt.NDArray[np.uint8], strength: float) -> Operation:
    """The origin record of a child's steps: its strength, each gene's step, and the changed bits."""
    old = before.code_array().astype(np.int64)
    steps = ",".join(f"{name}:{int(new) - int(was):+d}" for name, was, new
                     in zip(before.gene_names, old.tolist(), codes.tolist(), strict=True) if new != was)
    return Operation("mutation", (("kind", "step"), ("strength", repr(float(strength))), ("steps", steps),
                                  ("bits", format_flips(changed_bits(old, codes), before.gene_names))))


def children_of(parent: Genome, generation: int, count: int, rng: np.random.Generator, *,
                strength: float = DEFAULT_STRENGTH, locked: Sequence[str] = (), seed: int | None = None,
                first_index: int = 0) -> list[Genome]:
    """``count`` children of one genome by mutation only ("more like this"; no crossover).

    Args:
        parent: the genome (not modified).
        generation: the children's generation; ids ``first_index``, ``first_index`` + 1, …
        count: how many children (one at least).
        rng: the generator of every random choice (one normal draw per gene and child).
        strength: in (0, 1]: the steps' standard deviation over STEP_SCALE codes.
        locked: genes never changed.
        seed: the seed ``rng`` was made from, recorded in the origins.

    Raises:
        GenomeError: every gene that evolves is locked.
        ValueError: a count below one or a strength outside (0, 1].
    """
    if count < 1:
        raise ValueError("children need a count of one at least")
    movable = movable_mask(parent, locked)
    locks = locks_record(parent, locked)
    children = []
    for index in range(first_index, first_index + count):
        codes = step_codes(parent.code_array(), rng, strength, movable)
        origin = Origin("bred", seed, (parent.id,), (*locks, step_operation(parent, codes, strength)))
        children.append(parent.derive(genome_id(generation, index), codes, origin))
    return children


def mix_swap(rng: np.random.Generator, movable: npt.NDArray[np.bool_], mix: float) -> npt.NDArray[np.uint8]:
    """Whole genes from B: a swap mask of 0xff for each movable gene drawn with probability ``mix``."""
    if not 0.0 <= mix <= 1.0:
        raise ValueError(f"mix must lie in [0, 1], not {mix:g}")
    taken = (rng.random(movable.size) < mix) & movable
    return np.where(taken, CODE_MAX, 0).astype(np.uint8)


def cross_pair(a: Genome, b: Genome, generation: int, count: int, rng: np.random.Generator, *,
               mix: float = DEFAULT_MIX, mutation_rate: float | None = None, locked: Sequence[str] = (),
               seed: int | None = None, first_index: int = 0) -> list[Genome]:
    """``count`` children of a chosen pair: whole genes from B with probability ``mix``, the rest
    from A, then the usual bit-flip mutation (ga.mutation; locked genes are A's, unchanged).

    Args:
        a, b: the pair (A's genes where not mixed in from B).
        generation, count, rng, locked, seed, first_index: as children_of.
        mix: in [0, 1]: each gene's probability of coming from B.
        mutation_rate: per-bit flip probability; None: one flip per child on average.

    Raises:
        GenomeError: the two genomes' genes or bounds differ, or every gene is locked.
    """
    problem = bounds_mismatch(a, b)
    if problem:
        raise GenomeError(f"cannot cross {a.id} with {b.id}: {problem}")
    if count < 1:
        raise ValueError("children need a count of one at least")
    movable = movable_mask(a, locked)
    locks = locks_record(a, locked)
    children = []
    for index in range(first_index, first_index + count):
        swap = mix_swap(rng, movable, mix)
        info = CrossoverInfo("mix", True, swap, (("mix", repr(float(mix))),
                                                 ("mask", ",".join(f"{m:02x}" for m in swap.tolist()))))
        codes = apply_swap(a.code_array(), b.code_array(), swap)
        crossed = a.derive(genome_id(generation, index), codes,
                           Origin("bred", seed, (a.id, b.id), (*locks, info.operation())))
        children.append(mutate_genome(crossed, rng, rate=mutation_rate, locked=locked))
    return children


def sweep_codes(steps: int) -> list[int]:
    """``steps`` evenly spaced codes from 0 to 255 (rounded)."""
    if not 2 <= steps <= MAX_STEPS:
        raise ValueError(f"a sweep takes 2 to {MAX_STEPS} steps, not {steps}")
    return [int(c) for c in np.rint(np.linspace(0, CODE_MAX, steps)).tolist()]


def sweep(genome: Genome, gene: str, generation: int, steps: int = DEFAULT_STEPS, *,
          locked: Sequence[str] = (), first_index: int = 0) -> list[Genome]:
    """One genome with ``gene`` set to ``steps`` evenly spaced codes, in code order (no random choice).

    Raises:
        GenomeError: no such gene, a static one, or a locked one.
    """
    if gene not in genome.gene_names:
        raise GenomeError(f"{genome.id} has no gene {gene!r} (its genes: {', '.join(genome.gene_names)})")
    spec = genome.specs[genome.gene_names.index(gene)]
    if spec.static:
        raise GenomeError(f"gene {gene} is static in profile {genome.profile}: it cannot be swept")
    if gene in locked:
        raise GenomeError(f"gene {gene} is locked: unlock it to sweep it (terravolve unlock {gene})")
    index = genome.gene_names.index(gene)
    result = []
    for offset, code in enumerate(sweep_codes(steps)):
        codes = genome.code_array()
        codes[index] = code
        operation = Operation("mutation", (("kind", "sweep"), ("gene", gene), ("code", str(code)),
                                           ("steps", str(steps)),
                                           ("bits", format_flips(changed_bits(genome.code_array(), codes),
                                                                 genome.gene_names))))
        origin = Origin("bred", None, (genome.id,), (*locks_record(genome, locked), operation))
        result.append(genome.derive(genome_id(generation, first_index + offset), codes, origin))
    return result
