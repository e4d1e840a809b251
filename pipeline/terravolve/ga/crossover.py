"""Crossover of two parents' 8-bit gene codes into two children (paper §5.4.1).

Every kind draws a *swap mask* per gene: the bits a child takes from the other
parent (child 1 = parent A's bits outside the mask, parent B's inside; child 2
the opposite). Bits are numbered by value, bit b being worth 2**b, so reading a
code most significant bit first, "the bits after a cut" are the low ones.

- ``per-gene`` (the paper's, default): one cut point c in 1..7 inside each gene;
  its low c bits are swapped (recorded as ``cuts``, one per gene, ``-`` when static).
- ``single-point``: the evolved genes' codes read as one chromosome, genes in
  canonical order, most significant bit first (160 bits when nothing is static);
  one cut at position p in 1..L-1 and every bit from p on is swapped (``cut``).
  A profile's extra genes (genes.EXTRA_GENES) are part of the chromosome, after the 20.
- ``uniform``: every evolved bit swapped with probability 1/2 (``mask``: the
  swap mask of each gene in hex).

Static genes are never touched.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from terravolve.core.errors import GenomeError
from terravolve.model.genes import CODE_BITS, CODE_MAX, GeneSpec, format_value
from terravolve.model.genome import Genome, Operation, Origin

Codes = npt.NDArray[np.uint8]
Mask = npt.NDArray[np.bool_]
Params = tuple[tuple[str, str], ...]
#: A crossover kind: (rng, evolved genes) → (swap mask per gene, parameters for the origin).
CrossoverFn = Callable[[np.random.Generator, Mask], tuple[Codes, Params]]

DEFAULT_KIND = "per-gene"
DEFAULT_RATE = 1.0  # the paper crosses every selected pair
STATIC_MARK = "-"


@dataclass(frozen=True)
class CrossoverInfo:
    """What one crossover did: its kind, whether it happened, the bits it swapped."""

    kind: str
    applied: bool
    swap: Codes
    params: Params

    def operation(self) -> Operation:
        """The origin record of this crossover."""
        applied: Params = () if self.applied else (("applied", "false"),)
        return Operation("crossover", (("kind", self.kind), *applied, *self.params))


def _bits_to_codes(bits: npt.NDArray[np.bool_]) -> Codes:
    """Pack (genes, 8) booleans, most significant bit first, into one code per gene."""
    return np.packbits(bits.astype(np.uint8), axis=1).reshape(-1)


def per_gene(rng: np.random.Generator, evolved: Mask) -> tuple[Codes, Params]:
    """One cut c in 1..7 per gene: the low c bits of every evolved gene are swapped."""
    cuts = rng.integers(1, CODE_BITS, size=len(evolved))
    swap = np.where(evolved, (1 << cuts) - 1, 0).astype(np.uint8)
    text = ",".join(str(c) if e else STATIC_MARK for c, e in zip(cuts.tolist(), evolved.tolist(), strict=True))
    return swap, (("cuts", text),)


def _tail_mask(evolved: Mask, cut: int) -> Codes:
    """Swap mask of the evolved chromosome's bits from position ``cut`` on."""
    length = CODE_BITS * int(evolved.sum())
    tail = np.arange(length) >= cut
    bits = np.zeros((len(evolved), CODE_BITS), dtype=bool)
    bits[evolved] = tail.reshape(-1, CODE_BITS)
    return _bits_to_codes(bits)


def single_point(rng: np.random.Generator, evolved: Mask) -> tuple[Codes, Params]:
    """One cut p in 1..L-1 over the L evolved bits; the bits from p on are swapped."""
    length = CODE_BITS * int(evolved.sum())
    if length == 0:
        return np.zeros(len(evolved), dtype=np.uint8), (("cut", STATIC_MARK),)
    cut = int(rng.integers(1, length))
    return _tail_mask(evolved, cut), (("cut", str(cut)),)


def uniform(rng: np.random.Generator, evolved: Mask) -> tuple[Codes, Params]:
    """Every evolved bit swapped with probability 1/2."""
    bits = rng.integers(0, 2, size=(len(evolved), CODE_BITS)).astype(bool) & evolved[:, None]
    swap = _bits_to_codes(bits)
    return swap, (("mask", ",".join(f"{m:02x}" for m in swap.tolist())),)


CROSSOVERS: dict[str, CrossoverFn] = {
    "per-gene": per_gene,
    "single-point": single_point,
    "uniform": uniform,
}


def _recorded_per_gene(params: dict[str, str], evolved: Mask) -> Codes:
    cuts = params["cuts"].split(",")
    return np.array([0 if c == STATIC_MARK else (1 << int(c)) - 1 for c in cuts], dtype=np.uint8)


def _recorded_single_point(params: dict[str, str], evolved: Mask) -> Codes:
    cut = params["cut"]
    if cut == STATIC_MARK:
        return np.zeros(len(evolved), dtype=np.uint8)
    return _tail_mask(evolved, int(cut))


def _recorded_uniform(params: dict[str, str], evolved: Mask) -> Codes:
    return np.array([int(m, 16) for m in params["mask"].split(",")], dtype=np.uint8)


#: How to read each kind's swap mask back from its origin record.
RECORD_READERS: dict[str, Callable[[dict[str, str], Mask], Codes]] = {
    "per-gene": _recorded_per_gene,
    "single-point": _recorded_single_point,
    "uniform": _recorded_uniform,
    # a chosen pair's crossover (ga.steering.cross_pair): whole genes, each from B with
    # probability ``mix``; its mask is recorded as uniform's
    "mix": _recorded_uniform,
}


def recorded_swap(operation: Operation, evolved: Mask) -> Codes:
    """The swap mask a crossover operation of an origin records.

    Raises:
        ValueError: when the record is not one this module writes.
    """
    params = dict(operation.params)
    kind = params.get("kind", "")
    if kind not in RECORD_READERS:
        raise ValueError(f"unknown crossover kind {kind!r}")
    if params.get("applied") == "false":
        return np.zeros(len(evolved), dtype=np.uint8)
    try:
        swap = RECORD_READERS[kind](params, evolved)
    except (KeyError, ValueError) as exc:
        raise ValueError(f"unreadable {kind} crossover record: {exc}") from None
    if swap.shape != evolved.shape:
        raise ValueError(f"{kind} crossover record has {swap.size} genes, not {evolved.size}")
    return swap


def as_codes(codes: npt.ArrayLike) -> Codes:
    """A fresh uint8 copy of gene codes, checked to lie in 0..255."""
    array = np.array(codes)
    if array.ndim != 1 or (array.size and not np.issubdtype(array.dtype, np.integer)):
        raise ValueError("codes must be a flat sequence of integers")
    if array.size and (array.min() < 0 or array.max() > CODE_MAX):
        raise ValueError(f"codes must lie in 0..{CODE_MAX}")
    return array.astype(np.uint8)


def evolved_genes(n_genes: int, mask_static: npt.ArrayLike | None) -> Mask:
    """True for genes that evolve, from a static-gene mask (None: all evolve)."""
    if mask_static is None:
        return np.ones(n_genes, dtype=bool)
    static = np.asarray(mask_static, dtype=bool)
    if static.shape != (n_genes,):
        raise ValueError(f"static mask of shape {static.shape} for {n_genes} genes")
    return ~static


def apply_swap(own: Codes, other: Codes, swap: Codes) -> Codes:
    """A child: ``own``'s bits outside ``swap``, ``other``'s inside."""
    return ((own & ~swap) | (other & swap)).astype(np.uint8)


def crossover(a_codes: npt.ArrayLike, b_codes: npt.ArrayLike, rng: np.random.Generator,
              kind: str = DEFAULT_KIND, mask_static: npt.ArrayLike | None = None,
              rate: float = DEFAULT_RATE) -> tuple[Codes, Codes, CrossoverInfo]:
    """Cross two parents' codes into two children; the inputs are not modified.

    Args:
        a_codes: parent A's codes (0..255 each).
        b_codes: parent B's codes, as many.
        rng: the generator of every random choice.
        kind: a key of CROSSOVERS.
        mask_static: True for static genes (never changed); None when all evolve.
        rate: probability the pair is crossed at all; otherwise the children are
            copies of A and B. One draw decides, whatever the rate.

    Returns:
        child 1 (A's bits, B's where swapped), child 2 (the opposite), and what was done.
    """
    if kind not in CROSSOVERS:
        raise ValueError(f"unknown crossover kind {kind!r} (known: {', '.join(CROSSOVERS)})")
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"crossover rate must lie in [0, 1], not {rate:g}")
    a, b = as_codes(a_codes), as_codes(b_codes)
    if a.shape != b.shape:
        raise ValueError(f"parents have {a.size} and {b.size} genes")
    evolved = evolved_genes(a.size, mask_static)
    applied = bool(rng.random() < rate)
    if applied:
        swap, params = CROSSOVERS[kind](rng, evolved)
    else:
        swap, params = np.zeros(a.size, dtype=np.uint8), ()
    info = CrossoverInfo(kind, applied, swap, params)
    return apply_swap(a, b, swap), apply_swap(b, a, swap), info


def bounds_text(spec: GeneSpec) -> str:
    """A gene's bounds for a message: ``0..90``, or ``static 194``."""
    return f"static {format_value(spec.minimum)}" if spec.static else \
        f"{format_value(spec.minimum)}..{format_value(spec.maximum)}"


def specs_mismatch(specs: Sequence[GeneSpec], others: Sequence[GeneSpec], name: str,
                   other_name: str) -> str | None:
    """The first gene whose bounds differ between two sets of specs, for a message, or None."""
    for spec, other in zip(specs, others, strict=True):
        if spec != other:
            return (f"gene {spec.name} has bounds {bounds_text(other)} in {other_name} "
                    f"but {bounds_text(spec)} in {name}")
    return None


def bounds_mismatch(a: Genome, b: Genome) -> str | None:
    """Why two genomes cannot be crossed (their genes or gene bounds differ), or None."""
    if a.gene_names != b.gene_names:
        only_a = [n for n in a.gene_names if n not in b.gene_names]
        only_b = [n for n in b.gene_names if n not in a.gene_names]
        side, names = (a.id, only_a) if only_a else (b.id, only_b)
        return f"only {side} has the gene(s) {', '.join(names)}"
    return specs_mismatch(a.specs, b.specs, a.id, b.id)


def cross_genomes(a: Genome, b: Genome, ids: tuple[str, str], rng: np.random.Generator,
                  seed: int | None, *, kind: str = DEFAULT_KIND, rate: float = DEFAULT_RATE,
                  before: tuple[Operation, ...] = (), locked: Collection[str] = ()) -> tuple[Genome, Genome]:
    """Two children of two genomes, their origins naming both parents (own parent first).

    Args:
        a: parent A (child 1 keeps its bits outside the swap mask).
        b: parent B (child 2 keeps its bits).
        ids: the children's ids.
        rng: the generator of every random choice.
        seed: the seed ``rng`` was made from, recorded in the origins.
        kind: a key of CROSSOVERS.
        rate: probability the pair is crossed at all.
        before: operations recorded ahead of the crossover (e.g. the selection).
        locked: genes the person locked: each child keeps its own parent's, as for static genes.

    Raises:
        GenomeError: when the parents' gene bounds differ.
    """
    problem = bounds_mismatch(a, b)
    if problem:
        raise GenomeError(f"cannot cross {a.id} with {b.id}: {problem}")
    fixed = ~a.evolved_mask() | np.array([name in locked for name in a.gene_names], dtype=bool)
    child_a, child_b, info = crossover(a.code_array(), b.code_array(), rng, kind, fixed, rate)
    operations = (*before, info.operation())
    return (a.derive(ids[0], child_a, Origin("bred", seed, (a.id, b.id), operations)),
            b.derive(ids[1], child_b, Origin("bred", seed, (b.id, a.id), operations)))
