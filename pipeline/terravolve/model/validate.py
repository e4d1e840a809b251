"""Check genome files and generation folders, collecting every problem."""

from __future__ import annotations

from pathlib import Path

from terravolve.core.errors import GenomeError, TerravolveError
from terravolve.core.paths import GENERATION_PATTERN, genome_files_in
from terravolve.model.genome import Genome
from terravolve.model.genome_xml import read_genome


def _genome_files(path: Path) -> list[Path]:
    if path.is_dir():
        return genome_files_in(path)
    return [path]


def validate_paths(paths: list[Path]) -> tuple[list[Genome], list[TerravolveError]]:
    """Read every genome under ``paths``; return the good ones and all problems."""
    genomes: list[Genome] = []
    problems: list[TerravolveError] = []
    for path in paths:
        if not path.exists():
            problems.append(GenomeError("no such file or folder", path))
            continue
        files = _genome_files(path)
        if path.is_dir() and not files:
            problems.append(GenomeError("folder holds no genome files", path))
        folder_match = GENERATION_PATTERN.fullmatch(path.name) if path.is_dir() else None
        for file in files:
            try:
                genome = read_genome(file)
            except TerravolveError as exc:
                problems.append(exc)
                continue
            if folder_match and genome.generation != int(folder_match["generation"]):
                problems.append(GenomeError(
                    f"genome of generation {genome.generation} in folder {path.name}", file))
                continue
            genomes.append(genome)
    return genomes, problems
