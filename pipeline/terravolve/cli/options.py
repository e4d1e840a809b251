"""Options shared by several commands."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from terravolve.render.settings import (
    EXPORT_QUALITY,
    EXPORT_SIZE,
    MAX_PICTURE_PIXELS,
    QUALITY_NAMES,
    format_size,
    size_of_text,
)
from terravolve.score import DEFAULT_MEASURE


def _find_run(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path:
    from terravolve.core.paths import find_run

    if value is not None:
        return value
    found = find_run(Path.cwd())
    return Path(".") if found == Path.cwd().absolute() else found


def complete_profile(ctx: click.Context, param: click.Parameter, incomplete: str) -> list[str]:
    """The shipped profiles' names, and the run's own (genomes/profiles/), for --profile."""
    from terravolve.core.paths import Layout, shipped_profiles_dir

    folders = [shipped_profiles_dir(), Layout(_run_root(ctx)).profiles_dir]
    names = sorted({p.stem for folder in folders if folder.is_dir() for p in folder.glob("*.toml")})
    return [name for name in names if name.startswith(incomplete)]


def _run_root(ctx: click.Context) -> Path:
    """The run folder a command line names so far (for completion): --root, or the one we are in."""
    from terravolve.core.paths import find_run

    given = ctx.params.get("root")
    return given if isinstance(given, Path) else find_run(Path.cwd())


def complete_generation(ctx: click.Context, param: click.Parameter, incomplete: str) -> list[str]:
    """Shell completion of a GEN argument: the run's generation numbers."""
    from terravolve.core.paths import Layout

    numbers = [str(n) for n in Layout(_run_root(ctx)).generations()]
    return [n for n in numbers if n.startswith(incomplete)]


def complete_id(ctx: click.Context, param: click.Parameter, incomplete: str) -> list[str]:
    """Shell completion of a genome id (or a generation number): ids of the latest generation
    first, then of the generation the typed prefix names."""
    from terravolve.core.paths import Layout, parse_generation

    layout = Layout(_run_root(ctx))
    numbers = layout.generations()
    if not numbers:
        return []
    wanted = {numbers[-1]}
    if incomplete.startswith("g") and len(incomplete) >= 5 and incomplete[1:5].isdigit():
        wanted.add(parse_generation(incomplete[1:5]))
    ids = [gid for n in sorted(wanted) if n in numbers for gid in layout.genome_ids(n)]
    return [gid for gid in ids if gid.startswith(incomplete)] + complete_generation(ctx, param, incomplete)


root_option = click.option(
    "--root", "--run", "root", type=click.Path(file_okay=False, path_type=Path), default=None,
    callback=_find_run, is_eager=True,
    help="The run folder (holds genomes/ and renders/)  [default: the run the current folder is in].")
json_option = click.option("--json", "as_json", is_flag=True, help="Print JSON for scripts.")
#: init's --root: a new run goes where it is asked, by default right here.
new_root_option = click.option(
    "--root", type=click.Path(file_okay=False, path_type=Path), default=Path("."), show_default=True,
    help="The folder of the new run (holds genomes/ and renders/).")

def generation_files(layout: Layout, generation: int) -> dict[str, object]:
    """What a step wrote for a generation, for --json: its genome files, and those of its
    pictures, scores, render table and the ranking it was bred from that exist."""
    files: dict[str, object] = {"generation": generation,
                                "genomes": [str(layout.genome_file(gid)) for gid in layout.genome_ids(generation)]}
    pictures = layout.all_pictures(generation)
    if pictures:
        files["pictures"] = [str(p) for p in pictures]
    for key, path in (("scores", layout.scores_file(generation)), ("renders", layout.render_manifest(generation))):
        if path.is_file():
            files[key] = str(path)
    if generation > 0 and layout.bred_ranking_file(generation - 1).is_file():
        files["bred_from"] = str(layout.bred_ranking_file(generation - 1))
    return files


def echo_json(data: object) -> None:
    """Print ``data`` as the command's JSON (--json)."""
    import json

    click.echo(json.dumps(data, indent=2))


def say(message: str) -> None:
    """Print a command's summary line, unless ``terravolve -q`` asked for errors only."""
    ctx = click.get_current_context(silent=True)
    if ctx is None or not ctx.find_root().meta.get("terravolve.quiet"):
        click.echo(message)


def globally_quiet() -> bool:
    """True under ``terravolve -q COMMAND``."""
    ctx = click.get_current_context(silent=True)
    return bool(ctx is not None and ctx.find_root().meta.get("terravolve.quiet"))


verbosity_options = [
    click.option("-v", "--verbose", count=True, help="Say more."),
    click.option("-q", "--quiet", is_flag=True, help="Say nothing but errors."),
]


class LazyChoice(click.Choice):  # type: ignore[type-arg]
    """A click.Choice whose names come from a registry imported only when needed.

    Keeps ``terravolve --help`` from importing numpy for a list of names.
    """

    def __init__(self, load: Callable[[], Iterable[str]], case_sensitive: bool = True) -> None:
        self._load = load
        self._names: tuple[str, ...] | None = None
        self.case_sensitive = case_sensitive

    @property
    def choices(self) -> tuple[str, ...]:
        if self._names is None:
            self._names = tuple(self._load())
        return self._names

    @choices.setter
    def choices(self, names: Iterable[str]) -> None:
        self._names = tuple(names)


def _measure_names() -> list[str]:
    from terravolve.score.measures import measure_names

    return measure_names()


class MeasureChoice(LazyChoice):
    """A measure's name, or a weighted combination of per-image measures (``gcf+0.5*colourfulness``)."""

    def __init__(self) -> None:
        super().__init__(_measure_names)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, str) and ("+" in value or "*" in value):
            from terravolve.score.measures import canonical_measure, components

            try:
                components(value)
            except KeyError as exc:
                self.fail(str(exc.args[0]), param, ctx)
            return canonical_measure(value)
        return super().convert(value, param, ctx)

    def get_metavar(self, param: click.Parameter, ctx: click.Context | None = None) -> str:
        return "MEASURE"


measure_option = click.option(
    "--measure", type=MeasureChoice(), default=DEFAULT_MEASURE, show_default=True,
    help="The measure that ranks the pictures (both: mean of the normalised gcf and kolmogorov; "
         "or a weighted sum of normalised measures, e.g. gcf+0.5*colourfulness).")


BACKEND_NAMES = ("loky", "dask", "serial")  # terravolve.render.backends.BACKENDS (a test checks they agree)


def parse_size(text: str) -> tuple[int, int]:
    """``320x240`` → (320, 240)."""
    size = size_of_text(text)
    if size is None:
        raise click.BadParameter(f"{text!r} is not a size like 320x240 of at most "
                                 f"{MAX_PICTURE_PIXELS // 1_000_000} megapixels")
    return size


def _size(ctx: click.Context, param: click.Parameter, value: str | None) -> tuple[int, int] | None:
    return None if value is None else parse_size(value)


#: Without --size and --quality a command renders with the run's (genomes/run.toml).
size_option = click.option("--size", default=None, callback=_size,
                           help="Picture size, WIDTHxHEIGHT  [default: the run's, in genomes/run.toml; "
                                "320x240 for a run that has none yet].")
quality_option = click.option(
    "--quality", type=click.Choice(QUALITY_NAMES), default=None,
    help="draft for evolving (fast), final for pictures to keep (anti-aliased)  "
         "[default: the run's, in genomes/run.toml; draft for a run that has none yet].")
timeout_option = click.option(
    "--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
    help="Seconds one picture may take before POV-Ray is killed (default: no limit; for export, "
         "1800 s a megapixel in draft and 6000 in final, at least 600).")
#: terravolve.render.sandbox.NO_SANDBOX_ENV (a test checks they agree; kept here so --help stays instant)
NO_SANDBOX_ENV = "TERRAVOLVE_NO_SANDBOX"
no_sandbox_option = click.option(
    "--no-sandbox", is_flag=True, envvar=NO_SANDBOX_ENV, show_envvar=True,
    help="Run POV-Ray unconfined, without the bubblewrap sandbox (only for scenes you trust: "
         "where bubblewrap is missing or cannot run).")

_RENDER_OPTIONS = [
    click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
                 help="POV-Rays at once, one thread each (default: one per core, plus two)."),
    size_option,
    quality_option,
    timeout_option,
    no_sandbox_option,
    click.option("--backend", type=click.Choice(BACKEND_NAMES), default="loky", show_default=True,
                 help="How the renders run in parallel: loky on this machine, dask on a Dask "
                      "cluster (a local one of --jobs workers unless --scheduler/--scheduler-file)."),
    click.option("--scheduler", metavar="tcp://HOST:PORT", default=None,
                 help="The Dask scheduler to render on (with --backend dask)."),
    click.option("--scheduler-file", type=click.Path(dir_okay=False, path_type=Path), default=None,
                 help="The Dask scheduler file (dask scheduler --scheduler-file) to render on."),
    click.option("--worker-wait", type=click.FloatRange(min=0, min_open=True), default=None,
                 metavar="SECONDS",
                 help="Seconds a Dask cluster may have no worker at all (none yet, or the last one "
                      "gone) before the renders left are given up as failed  [default: 120]."),
    click.option("-q", "--quiet", is_flag=True, callback=lambda ctx, param, value: value or globally_quiet(),
                 help="No progress bar and no summary; errors only."),
]


@dataclass(frozen=True)
class RenderRequest:
    """The render options as given on the command line, gathered into one value (the command's
    ``render`` parameter); render_settings (or export_settings) turns it into RenderSettings."""

    jobs: int | None
    size: tuple[int, int] | None
    quality: str | None
    timeout: float | None
    no_sandbox: bool
    backend: str
    scheduler: str | None
    scheduler_file: Path | None
    worker_wait: float | None


_REQUEST_FIELDS = tuple(field.name for field in fields(RenderRequest))


def _gathered(command: Callable[..., None]) -> Callable[..., None]:
    """``command`` called with its render options gathered into one ``render`` RenderRequest."""
    @functools.wraps(command)
    def gather(*args: Any, **kwargs: Any) -> None:
        request = RenderRequest(**{name: kwargs.pop(name) for name in _REQUEST_FIELDS})
        command(*args, render=request, **kwargs)
    return gather


def render_options(command: Callable[..., None]) -> Callable[..., None]:
    """--jobs, --size, --quality, --timeout, --no-sandbox, --backend, --scheduler(-file) and
    --worker-wait, passed to the command as one ``render`` RenderRequest; and -q (``quiet``)."""
    command = _gathered(command)
    for option in reversed(_RENDER_OPTIONS):
        command = option(command)
    return command


#: export's --size and --quality (never the run's).
EXPORT_SIZE_TEXT = format_size(EXPORT_SIZE)
EXPORT_QUALITY_NAME = EXPORT_QUALITY.value
_EXPORT_OPTIONS = [
    click.option("--size", default=EXPORT_SIZE_TEXT, show_default=True, callback=_size,
                 help="Picture size, WIDTHxHEIGHT.")
    if option is size_option else
    click.option("--quality", type=click.Choice(QUALITY_NAMES), default=EXPORT_QUALITY_NAME, show_default=True,
                 help="final: anti-aliased; draft: as the run's pictures are sampled.")
    if option is quality_option else option
    for option in _RENDER_OPTIONS]


def export_options(command: Callable[..., None]) -> Callable[..., None]:
    """The render options with export's own --size and --quality defaults (1920x1080 final)."""
    command = _gathered(command)
    for option in reversed(_EXPORT_OPTIONS):
        command = option(command)
    return command


if TYPE_CHECKING:
    from terravolve.core.paths import Layout
    from terravolve.render.backends import BackendOptions
    from terravolve.render.settings import RenderSettings


def backend_options(backend: str, scheduler: str | None, scheduler_file: Path | None,
                    worker_wait: float | None = None) -> BackendOptions:
    """The backend's options from --scheduler, --scheduler-file and --worker-wait (which need --backend dask)."""
    from terravolve.render.backends import BackendOptions

    if scheduler is not None and scheduler_file is not None:
        raise click.UsageError("give --scheduler or --scheduler-file, not both")
    if (scheduler is not None or scheduler_file is not None) and backend != "dask":
        raise click.UsageError("--scheduler and --scheduler-file need --backend dask")
    if worker_wait is not None and backend != "dask":
        raise click.UsageError("--worker-wait needs --backend dask")
    options = BackendOptions(scheduler=scheduler,
                             scheduler_file=scheduler_file.resolve() if scheduler_file else None)
    return options if worker_wait is None else replace(options, worker_wait=worker_wait)


def render_settings(root: Path, request: RenderRequest, *, same_as_run: bool = False) -> RenderSettings:
    """The RenderSettings of the render options in the run at ``root``: built once, here.

    Size and quality default to the run's (terravolve.run.settings.run_render_settings;
    ``same_as_run`` refuses others).
    """
    from terravolve.core.paths import Layout
    from terravolve.run.settings import run_render_settings

    size, quality = run_render_settings(Layout(root), request.size, request.quality, same_as_run=same_as_run)
    return export_settings(replace(request, size=size, quality=quality))


def export_settings(request: RenderRequest) -> RenderSettings:
    """The RenderSettings of the render options as given (export's: never the run's)."""
    from terravolve.render.settings import RenderSettings

    assert request.size is not None and request.quality is not None, "export's options have defaults"
    options = backend_options(request.backend, request.scheduler, request.scheduler_file, request.worker_wait)
    return RenderSettings(request.size, request.quality, request.jobs, request.timeout, request.backend,
                          options, sandbox=not request.no_sandbox)


#: The --measure of rank, select and breed: orders what the person left unranked.
order_measure_option = click.option(
    "--measure", type=MeasureChoice(), default=None,
    help="Order the genomes the person did not rank by this measure "
         "(default: the one renders/gen-N/scores.tsv was scored with).")


guard_option = click.option(
    "--diversity-guard/--no-diversity-guard", "guard", default=None,
    help="Replace the nearest duplicates by random immigrants when the bred generation's gene "
         "diversity falls below the threshold (default: the run's diversity_guard setting, else on "
         "for evolve, off for breed and next).")
