"""Options shared by several commands."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import click

root_option = click.option(
    "--root", type=click.Path(file_okay=False, path_type=Path), default=Path("."),
    show_default=True, help="The run folder (holds genomes/ and renders/).")

verbosity_options = [
    click.option("-v", "--verbose", count=True, help="Say more."),
    click.option("-q", "--quiet", is_flag=True, help="Say nothing but errors."),
]


class LazyChoice(click.Choice):  # type: ignore[type-arg]
    """A click.Choice whose names come from a registry imported only when needed.

    Keeps ``evoscape --help`` from importing numpy for a list of names.
    """

    def __init__(self, load: Callable[[], Iterable[str]], case_sensitive: bool = True) -> None:
        self._load = load
        self._names: tuple[str, ...] | None = None
        self.case_sensitive = case_sensitive

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        if self._names is None:
            self._names = tuple(self._load())
        return self._names

    @choices.setter
    def choices(self, names: Iterable[str]) -> None:
        self._names = tuple(names)


def _measure_names() -> list[str]:
    from ..measures import measure_names

    return measure_names()


measure_option = click.option(
    "--measure", type=LazyChoice(_measure_names), default="gcf", show_default=True,
    help="The measure that ranks the pictures (both: mean of the normalised gcf and kolmogorov).")
