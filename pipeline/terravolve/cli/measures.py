"""Commands that measure any picture (gcf, complexity) and list the measures (measures)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from terravolve.cli.options import json_option


def _measure_images(images: tuple[Path, ...], name: str, levels: bool, as_json: bool) -> None:
    """Print one line (or JSON object) per image; report unreadable ones after the rest."""
    from terravolve.core.errors import MultipleErrors, TerravolveError
    from terravolve.core.images import read_grey8
    from terravolve.score.measures import MEASURES
    from terravolve.score.pixels import gcf_levels

    results: list[dict[str, object]] = []
    problems: list[TerravolveError] = []
    for path in images:
        try:
            grey = read_grey8(path)
        except TerravolveError as exc:
            problems.append(exc)
            continue
        value = MEASURES[name](grey)
        contrasts = [float(c) for c in gcf_levels(grey)] if levels else []
        result: dict[str, object] = {"path": str(path), name: value}
        if levels:
            result["levels"] = contrasts
        results.append(result)
        if not as_json:
            click.echo("\t".join([str(path), *(f"{v:.6f}" for v in [value, *contrasts])]))
    if as_json:
        click.echo(json.dumps(results, indent=2))
    if problems:
        raise MultipleErrors(problems)

images_argument = click.argument(
    "images", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))

@click.command()
@images_argument
@click.option("--levels", is_flag=True, help="Also print the nine per-level contrasts C1..C9.")
@json_option
def gcf(images: tuple[Path, ...], levels: bool, as_json: bool) -> None:
    """Print the Global Contrast Factor of images.

    One line per image: path, then value (with --levels, then C1..C9).

    GCF depends on the image size: compare only images of one size.
    """
    _measure_images(images, "gcf", levels, as_json)

@click.command()
@images_argument
@json_option
def complexity(images: tuple[Path, ...], as_json: bool) -> None:
    """Print the compression (Kolmogorov) complexity of images.

    One line per image: path, then value.

    The value is the zstd level-1 compressed size of the 8-bit grey image over
    its raw size: near 0 for flat images, about 1 for noise.
    """
    _measure_images(images, "kolmogorov", False, as_json)


@click.command("measures")
@json_option
def list_measures(as_json: bool) -> None:
    """List every measure --measure accepts: name, version, source, what it is.

    Measures of other distributions register through the entry-point group
    terravolve.measures (a terravolve.score.measures.Measure, or a function of the grey image). --measure also takes a weighted sum
    of normalised measures, e.g. gcf+0.5*colourfulness.
    """
    from terravolve.rank.taste import MODEL_VERSION
    from terravolve.score.measures import COMBINATIONS, LEARNED, MEASURES, measure_description

    rows = [{"name": m.name, "version": m.version, "source": m.source, "input": "rgb" if m.colour else "grey",
             "description": measure_description(m.name)} for m in MEASURES.values()]
    rows += [{"name": name, "version": str(MODEL_VERSION), "source": "terravolve", "input": "run",
              "description": measure_description(name)} for name in LEARNED]
    rows += [{"name": name, "version": "", "source": "terravolve", "input": "",
              "description": measure_description(name)} for name in COMBINATIONS]
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    for row in rows:
        click.echo("\t".join([row["name"], row["version"] or "-", row["source"], row["description"]]))


COMMANDS = [gcf, complexity, list_measures]
