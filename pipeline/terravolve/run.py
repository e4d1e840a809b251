"""A run's settings file and its first generation (``terravolve init``)."""

from __future__ import annotations

import secrets
import tomllib
from dataclasses import dataclass
from pathlib import Path

import tomli_w

from terravolve import atomic
from terravolve.errors import LayoutError, shown
from terravolve.genome import random_genomes
from terravolve.genome_xml import write_genome
from terravolve.paths import Layout
from terravolve.profile import Profile, load_profile


@dataclass(frozen=True)
class RunSettings:
    """What ``init`` was asked for; later stages read it from genomes/run.toml."""

    profile: str
    profile_file: str
    seed: int
    population: int
    elite: int | None = None

    def to_toml(self) -> str:
        data = {"profile": self.profile, "profile_file": self.profile_file,
                "seed": self.seed, "population": self.population}
        if self.elite is not None:
            data["elite"] = self.elite
        return "# Terravolve run settings, written by `terravolve init`.\n" + tomli_w.dumps(data)


def read_settings(layout: Layout) -> RunSettings:
    path = layout.settings_file
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LayoutError("no run settings here (run `terravolve init` first)", path) from None
    except tomllib.TOMLDecodeError as exc:
        raise LayoutError(f"not valid TOML: {exc}", path) from None
    try:
        values = {name: data[name] for name in ("profile", "profile_file", "seed", "population")}
    except KeyError as exc:
        raise LayoutError(f"missing setting {exc.args[0]!r}", path) from None
    for name in ("seed", "population"):
        if isinstance(values[name], bool) or not isinstance(values[name], int):
            raise LayoutError(f"setting {name!r} must be a whole number, not {shown(values[name])}", path)
    elite = data.get("elite")
    if elite is not None and (isinstance(elite, bool) or not isinstance(elite, int) or elite < 0):
        raise LayoutError(f"setting 'elite' must be a whole number >= 0, not {shown(elite)}", path)
    return RunSettings(str(values["profile"]), str(values["profile_file"]), values["seed"],
                       values["population"], elite)


def init_run(root: Path, profile_name: str, population: int, seed: int | None,
             force: bool = False) -> tuple[Layout, Profile, RunSettings]:
    """Write generation 0 and the settings file; nothing is written on error."""
    layout = Layout(root)
    profile = load_profile(profile_name, root)
    if population < 2:
        raise LayoutError(f"a population needs at least 2 genomes, not {population}")
    if seed is None:
        seed = secrets.randbits(32)
    first = layout.generation_dir(0)
    if first.exists() and not force:
        raise LayoutError("generation 0 exists already (pass --force to replace it)", first)
    later = [g for g in layout.generations() if g > 0]
    if later and force:
        raise LayoutError(f"generations up to {later[-1]} were bred from it; start a new --root instead",
                          first)
    source = str(profile.source.resolve()) if profile.source else profile_name
    settings = RunSettings(profile.name, source, seed, population, profile.elite)
    genomes = random_genomes(profile, 0, population, seed)
    with atomic.staged_dir(first, replace=force) as folder:
        for genome in genomes:
            write_genome(genome, folder)
    atomic.write_text(layout.settings_file, settings.to_toml())
    return layout, profile, settings
