"""The error hierarchy: every failure a person can cause, with its exit code.

Library code raises these; the CLI's one handler turns them into a one-line
message and the exit code of docs/architecture.md. Nothing here knows about click.
"""

from __future__ import annotations

from pathlib import Path

#: The most of a person's input (a value, a name) an error message repeats.
SHOWN_INPUT = 80
#: The longest line the CLI prints for an error; the rest is cut (a file or log names the whole).
MAX_ERROR_LINE = 600


def shown(value: object, limit: int = SHOWN_INPUT) -> str:
    """``repr(value)`` for an error message, cut to about ``limit`` characters (a 5000-digit
    code or a megabyte of text is not repeated whole)."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}… ({len(str(value))} characters)"


def short_line(line: str, limit: int = MAX_ERROR_LINE) -> str:
    """One line of an error message, cut to ``limit`` characters."""
    return line if len(line) <= limit else line[:limit - 1] + "…"


class TerravolveError(Exception):
    """Root of every error Terravolve reports to a person (exit code 1)."""

    exit_code = 1

    def __init__(self, message: str, path: Path | str | None = None) -> None:
        self.message = message
        self.path = Path(path) if path is not None else None
        super().__init__(str(self))

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path is not None else self.message


class UsageError(TerravolveError):
    """The command line asks for what cannot be, as click's usage errors (exit 2): say, a
    ``branch --to`` folder that is not empty."""

    exit_code = 2


class InputError(TerravolveError):
    """Bad input a person handed us: genome, profile, ranking or image (exit 3)."""

    exit_code = 3


class GenomeError(InputError):
    """A genome file or genome value is invalid."""


class ProfileError(InputError):
    """A profile (parameter ranges) is invalid."""


class RankingError(InputError):
    """The person's ranking of a generation is contradictory or names unknown ids."""


class ImageError(InputError):
    """An image cannot be read as a picture."""


class SettingsError(InputError):
    """A setting a caller handed over is not one we know (a quality, a size, a backend)."""


class WriteError(TerravolveError):
    """A file cannot be written: a full disk, a read-only folder, a missing permission (exit 1)."""


class LayoutError(TerravolveError):
    """The run folder is not in the state a command needs (exit 1)."""


class DamagedFileError(InputError, LayoutError):
    """A file of the run's own (run.toml, autopilot.toml, scores.tsv) is damaged or was replaced by other bytes (exit 3).

    It is bad input, as a crafted genome is; it is also a LayoutError, since the
    run folder is not in the state a command needs.
    """


class RenderError(TerravolveError):
    """One or more renders failed or timed out (exit 4)."""

    exit_code = 4


class SandboxError(RenderError):
    """POV-Ray's sandbox (bubblewrap) is missing or cannot run here (exit 4, as a missing POV-Ray)."""


class BackendError(TerravolveError):
    """The parallel engine is missing or unreachable (exit 1)."""


class BusyError(TerravolveError):
    """A step was asked for while another that changes the same run is still going (exit 1)."""


class MultipleErrors(TerravolveError):
    """Several independent problems, each reported on its own line."""

    def __init__(self, errors: list[TerravolveError]) -> None:
        self.errors = errors
        self.exit_code = max(e.exit_code for e in errors)
        super().__init__("\n".join(str(e) for e in errors))


#: How the command line prefixes each line of an error (the studio shows the same lines).
MESSAGE_PREFIX = "terravolve: error: "


def error_lines(exc: TerravolveError | str) -> list[str]:
    """The lines an error is reported as, one problem a line, as the command line prints them."""
    return [short_line(f"{MESSAGE_PREFIX}{line}") for line in str(exc).splitlines()]


class MissingExtraError(TerravolveError):
    """A part that needs an optional extra or a program this install lacks, named with its fix (exit 1)."""
