"""Branching: a new run started from chosen genomes (``terravolve branch``, ``init --from``).

Generation 0 of the new run is bred from k chosen genomes, given best first:

* the k chosen are copied first, re-identified ``g0000-00`` … ``g0000-(k-1)``, each
  with an origin of kind ``branch`` naming the genome it copies: its id and the
  run folder it is a genome of (or the genome file, outside any run);
* the rest of the population are their children, bred as ``breed`` breeds: parent
  pairs from the rank-based wheel over the k copies in the order given, each pair
  crossed, both children mutated (ga.breed.bred_children). Their parents are the
  copies, so the lineage is followed inside the new run, and from a copy to the
  run it branched from. The seed derives from the new run's seed (recorded in
  run.toml), so the same command with the same ``--seed`` writes the same files.

``branch`` writes a whole new run folder (``--to``): built in a temporary folder
beside it and renamed into place, so an error leaves nothing behind. ``init
--from`` writes generation 0 of the run in the current folder, as ``init`` does.
A genome can only branch into another run folder: a run is one line of
generations (``gen-NNNN``, ids ``gNNNN-MM``, each bred from the previous one's
ranking), and every stage reads it as one.
"""

from __future__ import annotations

import secrets
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.errors import GenomeError, LayoutError, ProfileError, SettingsError
from terravolve.core.paths import Layout, find_run, genome_id
from terravolve.ga.breed import BreedSettings, bred_children, derive_seed
from terravolve.ga.crossover import bounds_mismatch, specs_mismatch
from terravolve.model.genome import Genome, Origin
from terravolve.model.genome_xml import read_genome
from terravolve.model.profile import Profile, load_profile
from terravolve.model.sharecode import genome_from_share_code, share_code
from terravolve.rank.favourites import genome_ids_of
from terravolve.run.settings import (
    DEFAULT_POPULATION,
    RunSettings,
    check_first_generation,
    check_population,
    profile_file_setting,
    read_settings,
    write_first_generation,
)

#: Distinguishes the seed of a branch's children from the run's other uses of its seed.
BRANCH_STREAM = 7
#: Population of a run started from fewer genomes when no --population is given.


@dataclass(frozen=True)
class Chosen:
    """A genome a branch starts from, its file (as given), and the run folder it is a genome of
    (absolute), else None; or, for a genome given by its share code, that code (``file`` is then
    the folder it was opened in, for messages)."""

    genome: Genome
    file: Path
    run: Path | None
    code: str | None = None


def chosen_codes(codes: Sequence[str], root: Path) -> list[Chosen]:
    """The genomes share codes hold (model.sharecode), as chosen genomes.

    Raises:
        GenomeError: a code that does not check (a character mistyped), of an unknown profile (exit 3).
    """
    chosen = []
    for text in codes:
        genome = genome_from_share_code(text, genome_id(0, 0), root)
        chosen.append(Chosen(genome, root, None, share_code(genome)))
    return chosen


@dataclass(frozen=True)
class Branch:
    """What a branch wrote: the new run, its settings and its generation 0."""

    layout: Layout
    settings: RunSettings
    genomes: list[Genome]
    chosen: int


def _plain_path(path: Path, what: str) -> str:
    """The text of an absolute path for a genome's origin; LayoutError when it holds a control
    character (an XML attribute cannot carry one)."""
    text = str(path)
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise LayoutError(f"{what} path holds a control character; move it to a plain path", path)
    return text


def first_generation(chosen: Sequence[Chosen], population: int, seed: int,
                     *, mutation_rate: float | None = None) -> list[Genome]:
    """Generation 0 from chosen genomes, best first: their copies, then their children.

    Args:
        chosen: the genomes to start from (one at least), best first.
        population: how many genomes generation 0 holds (at least len(chosen)).
        seed: the new run's seed; the children's seed derives from it.
        mutation_rate: per-bit flip probability of the children; None: one flip per
            child on average.

    Raises:
        GenomeError: two chosen genomes have different gene bounds (they cannot be crossed).
    """
    first = chosen[0]
    for other in chosen[1:]:
        problem = bounds_mismatch(first.genome, other.genome)
        if problem:
            raise GenomeError(f"cannot breed it with {first.file}: {problem}", other.file)
    copies = []
    for index, item in enumerate(chosen):
        if item.code is not None:  # opened from a share code: the origin its reading recorded
            copies.append(item.genome.derive(genome_id(0, index), item.genome.codes, item.genome.origin))
            continue
        run = None if item.run is None else _plain_path(item.run, "the run's")
        file = None if item.run is not None else _plain_path(item.file.resolve(), "the genome file's")
        origin = Origin("branch", None, (item.genome.id,), (), run, file)
        copies.append(item.genome.derive(genome_id(0, index), item.genome.codes, origin))
    settings = BreedSettings(derive_seed(seed, 0, BRANCH_STREAM), 0, mutation_rate=mutation_rate)
    children = bred_children(copies, 0, len(copies), population - len(copies), settings)
    return copies + children


def _population(population: int | None, default: int, chosen: int) -> int:
    if population is None:
        return max(default, chosen)
    if population < chosen:
        raise SettingsError(f"a population of {population} is fewer than the {chosen} genomes "
                            "it starts from")
    return population


def check_new_run_folder(target: Path, source: Layout) -> None:
    """LayoutError unless ``target`` can become a new run: missing or an empty folder (no link),
    and not inside the run it branches from."""
    if target.is_symlink():
        raise LayoutError("is a symbolic link; name a new folder for the branch", target)
    if target.exists():
        if not target.is_dir():
            raise LayoutError("exists and is not a folder; name a new folder for the branch", target)
        if any(target.iterdir()):
            raise LayoutError("exists and is not empty; name a new folder for the branch", target)
    inside, run = target.resolve(), source.root.resolve()
    if inside == run or run in inside.parents:
        raise LayoutError(f"is inside the run it branches from ({run}); name a folder outside it",
                          target)


def branch_run(layout: Layout, names: Sequence[str], target: Path, *, population: int | None = None,
               seed: int | None = None, mutation_rate: float | None = None, codes: Sequence[str] = ()) -> Branch:
    """Start a new run in ``target`` from genomes of any generation of this run.

    Args:
        layout: the run branched from.
        names: the chosen genomes, best first: ids, or picture names (keepers.genome_ids_of).
        target: the new run's folder: missing or empty, outside this run.
        population: the new run's population; None: this run's (or the number chosen, if more).
        seed: the new run's seed; None: a fresh one.
        mutation_rate: as for first_generation.
        codes: share codes of genomes to start from too, after ``names`` (``branch --code``).

    Raises:
        GenomeError: an argument names no genome of the run, a bad genome file, a share code
            that does not check or holds a genome of another profile than the run's (exit 3).
        LayoutError: ``target`` cannot be the new run (exit 1).
    """
    ids = genome_ids_of(layout, names)
    if not ids and not codes:
        raise LayoutError("name at least one genome (or share code) to branch from")
    settings = read_settings(layout)
    check_new_run_folder(target, layout)
    run = layout.root.resolve()
    chosen = [Chosen(read_genome(layout.genome_file(gid)), layout.genome_file(gid), run) for gid in ids]
    for item in chosen_codes(codes, layout.root):
        if item.genome.profile != settings.profile:
            raise GenomeError(f"the code {item.code} holds a genome of profile {item.genome.profile}, not of "
                              f"this run's {settings.profile}: start a run of it with "
                              "`terravolve init --from-code CODE`")
        chosen.append(item)
    size = _population(population, settings.population, len(chosen))
    check_population(size, settings.elite, layout.settings_file)
    new_seed = secrets.randbits(32) if seed is None else seed
    genomes = first_generation(chosen, size, new_seed, mutation_rate=mutation_rate)
    new = replace(settings, seed=new_seed, population=size,
                  branched_from=tuple(_plain_path(layout.genome_file(gid).resolve(), "the genome's")
                                      for gid in ids))
    with atomic.staged_dir(target) as folder:
        write_first_generation(Layout(folder), new, genomes)
    return Branch(Layout(target), new, genomes, len(chosen))


def _chosen_file(path: Path) -> Chosen:
    """A genome file given to ``init --from``, read without following a link, and its run."""
    genome = read_genome(path, follow=False)
    file = path.resolve()
    root = find_run(file.parent)
    source = Layout(root)
    in_run = source.settings_file.is_file() and source.genome_file(genome.id).resolve() == file
    return Chosen(genome, path, root.resolve() if in_run else None)


def _profile_of(chosen: Sequence[Chosen], profile_name: str | None, root: Path) -> Profile:
    """The profile the chosen genomes must be of: the one given, else the one they name."""
    if profile_name is None:
        names = {c.genome.profile for c in chosen}
        if len(names) > 1:
            other = next(c for c in chosen if c.genome.profile != chosen[0].genome.profile)
            raise ProfileError(f"is of profile {other.genome.profile!r}, not {chosen[0].genome.profile!r} "
                               f"as {chosen[0].file}: a run's genomes share one profile", other.file)
        profile_name = chosen[0].genome.profile
    try:
        profile = load_profile(profile_name, root)
    except ProfileError as exc:
        raise ProfileError(f"its profile: {exc} (pass --profile NAME|PATH)", chosen[0].file) from None
    for item in chosen:
        if item.genome.profile != profile.name:
            raise ProfileError(f"is of profile {item.genome.profile!r}, not {profile.name!r}", item.file)
        problem = specs_mismatch(profile.specs, item.genome.specs, f"profile {profile.name}", "this file")
        if problem:
            raise ProfileError(f"does not match its profile: {problem}", item.file)
    return profile


def init_from(root: Path, files: Sequence[Path], *, profile_name: str | None = None,
              population: int | None = None, seed: int | None = None,
              mutation_rate: float | None = None, force: bool = False, codes: Sequence[str] = ()) -> Branch:
    """Generation 0 of the run in ``root`` from genome files of any run, or hand-written ones.

    Args:
        root: the new run's folder (as for init).
        files: the genome files, best first.
        profile_name: a profile name or path; None: the one the genomes name (they must agree).
        population: None: 16, or the number of files if more.
        seed, mutation_rate: as for branch_run.
        force: replace an existing generation 0 (never one that was bred from).
        codes: share codes of genomes to start from too, after the files (``init --from-code``).

    Raises:
        GenomeError: a file is no genome file (a FIFO, a link, bad XML…), a share code that
            does not check (exit 3).
        ProfileError: a genome is of another profile than the one given or named (exit 3).
    """
    if not files and not codes:
        raise LayoutError("name at least one genome file (or share code) to start from")
    unique = list(dict.fromkeys(files))
    chosen = [_chosen_file(path) for path in unique] + chosen_codes(list(dict.fromkeys(codes)), root)
    here = root.resolve()
    for item in chosen:
        if item.run == here:
            raise LayoutError("is a genome of this run: start a new run from it with "
                              "`terravolve branch ID --to NEW_RUN`", item.file)
    profile = _profile_of(chosen, profile_name, root)
    size = _population(population, DEFAULT_POPULATION, len(chosen))
    check_population(size, profile.elite, profile.source)
    layout = Layout(root)
    check_first_generation(layout, force)
    new_seed = secrets.randbits(32) if seed is None else seed
    genomes = first_generation(chosen, size, new_seed, mutation_rate=mutation_rate)
    settings = RunSettings(profile.name, profile_file_setting(profile, profile.name), new_seed, size,
                           profile.elite,
                           branched_from=tuple(_plain_path(c.file.resolve(), "the genome file's")
                                                 for c in chosen if c.code is None))
    write_first_generation(layout, settings, genomes, force=force)
    return Branch(layout, settings, genomes, len(chosen))
