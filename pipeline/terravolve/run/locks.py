"""Gene locks: the genes a person locked for a run (``genomes/locks.toml``), which every breeding
of the run (breed, next, the autopilot, children, a chosen pair) copies unchanged."""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Sequence

import tomli_w

from terravolve.core import atomic
from terravolve.core.errors import DamagedFileError, LayoutError, SettingsError
from terravolve.core.paths import Layout
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome


def run_genome(layout: Layout) -> Genome:
    """A genome of the run's latest generation: its genes are the run's."""
    latest = layout.latest_generation()
    files = layout.genome_files(latest)
    if not files:
        raise LayoutError(f"generation {latest} holds no genomes", layout.generation_dir(latest))
    return read_genome(files[0])


def read_locks(layout: Layout) -> tuple[str, ...]:
    """The locked genes, in the run's gene order (none without a locks file).

    Raises:
        DamagedFileError: the file is not TOML with ``genes`` a list of the run's gene names (exit 3).
    """
    path = layout.locks_file
    try:
        data = tomllib.loads(atomic.read_text(path))
    except FileNotFoundError:
        return ()
    except tomllib.TOMLDecodeError as exc:
        raise DamagedFileError(f"not valid TOML: {exc}", path) from None
    except UnicodeDecodeError:
        raise DamagedFileError("is not UTF-8 text", path) from None
    except (RecursionError, ValueError) as exc:  # nested too deep, a number of thousands of digits
        raise DamagedFileError(f"cannot be read as locks ({type(exc).__name__})", path) from None
    genes = data.get("genes", [])
    if not isinstance(genes, list) or not all(isinstance(g, str) for g in genes) or set(data) - {"genes"}:
        raise DamagedFileError('must hold one key, genes = ["gene", …]', path)
    names = run_genome(layout).gene_names
    unknown = [g for g in genes if g not in names]
    if unknown:
        raise DamagedFileError(f"names no gene of this run: {', '.join(unknown)}", path)
    return tuple(name for name in names if name in genes)


def write_locks(layout: Layout, genes: Sequence[str]) -> None:
    """Write the locks file (atomically); no genes removes it."""
    if not genes:
        layout.locks_file.unlink(missing_ok=True)
        return
    atomic.write_text(layout.locks_file, "# genes locked by `terravolve lock`: every breeding copies them unchanged\n"
                      + tomli_w.dumps({"genes": list(genes)}))


def _check_genes(genome: Genome, names: Iterable[str]) -> list[str]:
    wanted = list(dict.fromkeys(names))
    unknown = [n for n in wanted if n not in genome.gene_names]
    if unknown:
        raise SettingsError(f"no gene {', '.join(unknown)} in profile {genome.profile} "
                            f"(its genes: {', '.join(genome.gene_names)})")
    return wanted


def lock(layout: Layout, names: Iterable[str]) -> tuple[str, ...]:
    """Lock genes for every later breeding of the run; returns every locked gene.

    Raises:
        SettingsError: an unknown or static gene, or locking every gene that evolves (exit 3).
    """
    genome = run_genome(layout)
    wanted = _check_genes(genome, names)
    static = [n for n in wanted if genome.specs[genome.gene_names.index(n)].static]
    if static:
        raise SettingsError(f"gene {', '.join(static)} is static in profile {genome.profile}: "
                            "it never changes, so it needs no lock")
    locked = set(read_locks(layout)) | set(wanted)
    if all(name in locked for name, spec in zip(genome.gene_names, genome.specs, strict=True) if not spec.static):
        raise SettingsError("that would lock every gene that evolves: nothing could change "
                            "(unlock one, or lock fewer)", layout.locks_file)
    result = tuple(n for n in genome.gene_names if n in locked)
    write_locks(layout, result)
    return result


def unlock(layout: Layout, names: Iterable[str]) -> tuple[str, ...]:
    """Unlock genes (unlocking one not locked is no error); returns the genes still locked.

    Raises:
        SettingsError: an unknown gene (exit 3).
    """
    wanted = set(_check_genes(run_genome(layout), names))
    result = tuple(n for n in read_locks(layout) if n not in wanted)
    write_locks(layout, result)
    return result
