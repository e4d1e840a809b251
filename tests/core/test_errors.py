"""Tests of terravolve.core.errors: every error's exit code, and its one-line message with the path."""

from __future__ import annotations

from pathlib import Path

import pytest

from terravolve.core.errors import (
    MAX_ERROR_LINE,
    BackendError,
    GenomeError,
    ImageError,
    InputError,
    LayoutError,
    MultipleErrors,
    ProfileError,
    RankingError,
    RenderError,
    SettingsError,
    TerravolveError,
    WriteError,
    shown,
)


@pytest.mark.parametrize("kind, code", [
    (TerravolveError, 1), (LayoutError, 1), (WriteError, 1), (BackendError, 1),
    (InputError, 3), (GenomeError, 3), (ProfileError, 3), (RankingError, 3), (ImageError, 3),
    (SettingsError, 3), (RenderError, 4)])
def test_exit_codes_of_design(kind: type[TerravolveError], code: int) -> None:
    error = kind("went wrong")
    assert error.exit_code == code
    assert isinstance(error, TerravolveError) and not isinstance(error, OSError)


def test_the_message_names_the_path_first() -> None:
    error = GenomeError("malformed XML: unclosed token", "genomes/gen-0000/g0000-01.xml")
    assert error.path == Path("genomes/gen-0000/g0000-01.xml")
    assert str(error) == "genomes/gen-0000/g0000-01.xml: malformed XML: unclosed token"
    assert error.message == "malformed XML: unclosed token"
    assert error.args == (str(error),)
    plain = LayoutError("no generation yet")
    assert plain.path is None and str(plain) == "no generation yet"


def test_multiple_errors_keep_one_line_each_and_the_worst_exit_code() -> None:
    errors: list[TerravolveError] = [LayoutError("no picture", Path("a.png")),
                                     RenderError("g0000-01: failed"), ImageError("cannot read image", Path("b.png"))]
    combined = MultipleErrors(errors)
    assert combined.errors == errors
    assert combined.exit_code == 4
    assert str(combined).splitlines() == ["a.png: no picture", "g0000-01: failed", "b.png: cannot read image"]
    assert MultipleErrors([LayoutError("x"), GenomeError("y")]).exit_code == 3


def test_shown_input_is_cut_to_a_few_dozen_characters() -> None:
    assert shown("abc") == "'abc'"
    long = "9" * 5000
    text = shown(long)
    assert len(text) < 120 and text.startswith("'999") and text.endswith("… (5000 characters)")


def test_the_cli_keeps_every_error_line_short(monkeypatch: pytest.MonkeyPatch) -> None:
    from click.testing import CliRunner

    from terravolve.cli import cli

    def fail(*_args: object, **_kwargs: object) -> None:
        raise MultipleErrors([InputError("x" * 5000, "a.xml"), InputError("short", "b.xml")])

    monkeypatch.setattr("terravolve.run.settings.init_run", fail)
    result = CliRunner().invoke(cli, ["init", "--root", "somewhere"])
    assert result.exit_code == 3
    lines = result.output.splitlines()
    assert len(lines) == 2 and all(len(line) <= MAX_ERROR_LINE for line in lines)
    assert lines[0].startswith("terravolve: error: a.xml: xxx") and lines[0].endswith("…")
    assert lines[1] == "terravolve: error: b.xml: short"
