"""A run's settings file and its first generation (``terravolve init``)."""

from __future__ import annotations

import os
import secrets
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import tomli_w

from terravolve.core import atomic
from terravolve.core.errors import DamagedFileError, LayoutError, ProfileError, SettingsError, shown
from terravolve.core.paths import Layout
from terravolve.model.genome import Genome, random_genomes
from terravolve.model.genome_xml import write_genome
from terravolve.model.profile import Profile, load_profile
from terravolve.render.settings import DEFAULT_QUALITY, DEFAULT_SIZE, QUALITY_NAMES, format_size, size_of_text
from terravolve.run import MAX_POPULATION, MAX_SEED
from terravolve.run.records import recorded_quality


@dataclass(frozen=True)
class RunSettings:
    """What ``init`` was asked for; later stages read it from genomes/run.toml.

    ``size`` and ``quality`` are the run's render settings: the defaults of every
    later command, recorded by the first command that renders (older files have
    none until then). ``branched_from`` names the genome files generation 0 was
    started from (``terravolve branch``, ``init --from``), by absolute path.
    ``diversity_guard`` switches the diversity guard on or off for every breeding (None: on
    for the autopilot, off for the person's), ``diversity_threshold`` sets its threshold.
    """

    profile: str
    profile_file: str
    seed: int
    population: int
    elite: int | None = None
    size: tuple[int, int] | None = None
    quality: str | None = None
    branched_from: tuple[str, ...] = ()
    diversity_guard: bool | None = None
    diversity_threshold: float | None = None

    def to_toml(self) -> str:
        data: dict[str, object] = {"profile": self.profile, "profile_file": self.profile_file,
                                   "seed": self.seed, "population": self.population}
        if self.elite is not None:
            data["elite"] = self.elite
        if self.size is not None:
            data["size"] = format_size(self.size)
        if self.quality is not None:
            data["quality"] = self.quality
        if self.branched_from:
            data["branched_from"] = list(self.branched_from)
        if self.diversity_guard is not None:
            data["diversity_guard"] = self.diversity_guard
        if self.diversity_threshold is not None:
            data["diversity_threshold"] = self.diversity_threshold
        return ("# Terravolve run settings, written by `terravolve init` (or `branch`); size and quality by the\n"
                "# first command that renders. Every later command renders with these.\n"
                + tomli_w.dumps(data))


#: Genomes a generation when none is asked for: the paper's 16.
DEFAULT_POPULATION = 16
#: The profile of a new run when none is asked for: natural ranges (genomes/profiles/landscape.toml);
#: the paper's own are experiment1 and experiment2. A run's profile is recorded in run.toml.
DEFAULT_PROFILE = "landscape"


def has_settings(layout: Layout) -> bool:
    """Whether the folder has run settings: anything at genomes/run.toml counts, so that a FIFO,
    a folder or a link there is read (and refused, exit 3), never taken for "no settings"."""
    return os.path.lexists(layout.settings_file)


def read_settings(layout: Layout) -> RunSettings:
    path = layout.settings_file
    try:
        data = tomllib.loads(atomic.read_text(path))
    except FileNotFoundError:
        raise LayoutError("no run settings here (run `terravolve init` first)", path) from None
    except tomllib.TOMLDecodeError as exc:
        raise DamagedFileError(f"not valid TOML: {exc}", path) from None
    except UnicodeDecodeError as exc:
        raise DamagedFileError(f"not UTF-8 text (byte {exc.start}: {exc.reason})", path) from None
    except (RecursionError, ValueError) as exc:  # nested too deep, a number of thousands of digits
        raise DamagedFileError(f"cannot be read as run settings ({type(exc).__name__})", path) from None
    try:
        values = {name: data[name] for name in ("profile", "profile_file", "seed", "population")}
    except KeyError as exc:
        raise LayoutError(f"missing setting {exc.args[0]!r}", path) from None
    for name, low, high in (("seed", 0, MAX_SEED), ("population", 2, MAX_POPULATION)):
        value = values[name]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise DamagedFileError(f"setting {name!r} must be a whole number in {low}..{high}, "
                                f"not {shown(value)}", path)
    for name in ("profile", "profile_file"):
        if not isinstance(values[name], str):
            raise DamagedFileError(f"setting {name!r} must be text, not {shown(values[name])}", path)
    elite = data.get("elite")
    if elite is not None and (isinstance(elite, bool) or not isinstance(elite, int)
                              or not 0 <= elite <= values["population"]):
        raise DamagedFileError(f"setting 'elite' must be a whole number in 0..{values['population']} "
                            f"(the population), not {shown(elite)}", path)
    size = data.get("size")
    if size is not None and (not isinstance(size, str) or size_of_text(size) is None):
        raise DamagedFileError(f"setting 'size' must be a size like \"320x240\", not {shown(size)}", path)
    quality = data.get("quality")
    if quality is not None and quality not in QUALITY_NAMES:
        raise DamagedFileError(f"setting 'quality' must be one of {', '.join(QUALITY_NAMES)}, "
                               f"not {shown(quality)}", path)
    branched_from = data.get("branched_from", [])
    if not isinstance(branched_from, list) or not all(isinstance(f, str) for f in branched_from):
        raise DamagedFileError(f"setting 'branched_from' must be a list of genome files, "
                               f"not {shown(branched_from)}", path)
    guard = data.get("diversity_guard")
    if guard is not None and not isinstance(guard, bool):
        raise DamagedFileError(f"setting 'diversity_guard' must be true or false, not {shown(guard)}", path)
    threshold = data.get("diversity_threshold")
    if threshold is not None and (isinstance(threshold, bool) or not isinstance(threshold, int | float)
                                  or not 0.0 <= threshold <= 1.0):
        raise DamagedFileError(f"setting 'diversity_threshold' must be a number in 0..1, not {shown(threshold)}",
                               path)
    return RunSettings(str(values["profile"]), str(values["profile_file"]), values["seed"],
                       values["population"], elite, size_of_text(size) if size is not None else None,
                       quality, tuple(branched_from), guard,
                       None if threshold is None else float(threshold))


def run_render_settings(layout: Layout, size: tuple[int, int] | None, quality: str | None,
                        *, same_as_run: bool = False) -> tuple[tuple[int, int], str]:
    """The size and quality a command renders with.

    A given value wins, else the run's (genomes/run.toml), else the defaults
    (320x240 draft; in a run of an older version, which recorded none, those its
    latest pictures were rendered with: rendered_settings). Nothing is written:
    the render stage records what it rendered with (record_render_settings).

    Args:
        same_as_run: the command keeps the run's settings (``next``, ``evolve``): a given
            size or quality other than the recorded one is refused, since it would
            mix picture sizes in a run (GCF depends on the size).

    Raises:
        SettingsError: with ``same_as_run``, a size or quality other than the run's (exit 3).
        LayoutError: unreadable run settings.
    """
    if not has_settings(layout):  # no run here (a folder of genomes only): nothing to keep
        return size or DEFAULT_SIZE, quality or DEFAULT_QUALITY
    run = read_settings(layout)
    if same_as_run:
        for name, given, recorded in (("size", size, run.size), ("quality", quality, run.quality)):
            if given is not None and recorded is not None and given != recorded:
                shown = format_size(recorded) if isinstance(recorded, tuple) else recorded
                asked = format_size(given) if isinstance(given, tuple) else given
                raise SettingsError(
                    f"this run renders at {name} {shown}, not {asked}: next and evolve keep a run's "
                    f"size and quality (drop --{name}, or change {name} here)", layout.settings_file)
    rendered_size, rendered_quality = (None, None) if run.size and run.quality else rendered_settings(layout)
    chosen = (size or run.size or rendered_size or DEFAULT_SIZE,
              quality or run.quality or rendered_quality or DEFAULT_QUALITY)
    return chosen


def record_render_settings(layout: Layout, size: tuple[int, int], quality: str) -> bool:
    """Record the size and quality of a render as the run's, in run.toml, when it has none yet.

    The first command that renders sets them; later ones only read them. Returns
    whether run.toml was written (never when the folder has none).
    """
    if not has_settings(layout):
        return False
    run = read_settings(layout)
    if run.size is not None and run.quality is not None:
        return False
    atomic.write_text(layout.settings_file,
                      replace(run, size=run.size or size, quality=run.quality or quality).to_toml())
    return True


def check_population(population: int, elite: int | None, elite_source: Path | None) -> None:
    """LayoutError, SettingsError or ProfileError when a run cannot have this population."""
    if population < 2:
        raise LayoutError(f"a population needs at least 2 genomes, not {population}")
    if population > MAX_POPULATION:
        raise SettingsError(f"a population of {population} genomes is more than the "
                            f"{MAX_POPULATION} a run can hold")
    if elite is not None and elite > population:
        raise ProfileError(f"elite {elite} is more than the population, {population}", elite_source)


def check_first_generation(layout: Layout, force: bool) -> None:
    """LayoutError when generation 0 may not be written: it exists (without ``force``), or
    later generations were bred from it."""
    first = layout.generation_dir(0)
    if first.exists() and not force:
        raise LayoutError("generation 0 exists already (pass --force to replace it)", first)
    later = [g for g in layout.generations() if g > 0]
    if later and force:
        raise LayoutError(f"generations up to {later[-1]} were bred from it; start a new --root instead",
                          first)


def profile_file_setting(profile: Profile, name: str) -> str:
    """What run.toml records as the profile's file: its absolute path, else the name given."""
    return str(profile.source.resolve()) if profile.source else name


def write_first_generation(layout: Layout, settings: RunSettings, genomes: list[Genome],
                           *, force: bool = False) -> None:
    """Write generation 0 (staged, then moved in place), then the settings file."""
    with atomic.staged_dir(layout.generation_dir(0), replace=force) as folder:
        for genome in genomes:
            write_genome(genome, folder)
    atomic.write_text(layout.settings_file, settings.to_toml())


def init_run(root: Path, profile_name: str, population: int, seed: int | None,
             *, force: bool = False) -> tuple[Layout, Profile, RunSettings]:
    """Write generation 0 and the settings file; nothing is written on error."""
    layout = Layout(root)
    profile = load_profile(profile_name, root)
    check_population(population, profile.elite, profile.source)
    if seed is None:
        seed = secrets.randbits(32)
    check_first_generation(layout, force)
    settings = RunSettings(profile.name, profile_file_setting(profile, profile_name), seed,
                           population, profile.elite)
    write_first_generation(layout, settings, random_genomes(profile, 0, population, seed), force=force)
    return layout, profile, settings


def rendered_settings(layout: Layout) -> tuple[tuple[int, int] | None, str | None]:
    """The size of the latest pictures of a run and the quality the autopilot last rendered
    with (renders/gen-N/autopilot.toml); None for what cannot be told."""
    from terravolve.core.errors import TerravolveError
    from terravolve.core.images import image_size

    size: tuple[int, int] | None = None
    quality: str | None = None
    for generation in reversed(layout.generations()):
        if size is None:
            for picture in layout.all_pictures(generation):
                try:
                    size = image_size(picture)
                    break
                except TerravolveError:
                    continue
        if quality is None:
            quality = recorded_quality(layout, generation)
        if size is not None and quality is not None:
            break
    return size, quality
