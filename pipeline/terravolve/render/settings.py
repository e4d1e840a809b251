"""How a generation is rendered: one set of settings from the command line to every job."""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from terravolve.core.errors import SettingsError
from terravolve.render.backends import BackendOptions


class Quality(StrEnum):
    """How a picture is sampled: ``draft`` for evolving, ``final`` (anti-aliased) for pictures a
    person keeps. The scene is the same at both (terravolve.render.scene.PRESETS), so a draft
    previews its final."""

    DRAFT = "draft"
    FINAL = "final"


#: The picture size of evolving: 320x240, as the paper's.
DEFAULT_SIZE = (320, 240)
DEFAULT_QUALITY = Quality.DRAFT
#: The qualities' names, for the command line's choices.
QUALITY_NAMES = tuple(quality.value for quality in Quality)
DEFAULT_BACKEND = "loky"
#: An export's size and quality unless told otherwise (never the run's).
EXPORT_SIZE = (1920, 1080)
EXPORT_QUALITY = Quality.FINAL
#: POV-Ray runs again this many times after a non-zero exit (a timeout is final).
DEFAULT_RETRIES = 1


def quality_of(name: str) -> Quality:
    """The quality called ``name``: the one place a quality's name is checked.

    Raises:
        SettingsError: no quality has that name (exit 3).
    """
    try:
        return Quality(name)
    except ValueError:
        raise SettingsError(f"unknown quality {name!r} (known: {', '.join(QUALITY_NAMES)})") from None


def format_size(size: tuple[int, int]) -> str:
    """(320, 240) → ``320x240``."""
    return f"{size[0]}x{size[1]}"


#: The largest picture a render makes: 50 megapixels (an 8K UHD picture, 7680x4320, is 33),
#: and no side over 32768 pixels. Checked before anything is rendered.
MAX_PICTURE_PIXELS = 50_000_000
MAX_PICTURE_SIDE = 32768
#: A size as written: ASCII digits, ``x``, ASCII digits.
SIZE_TEXT = re.compile(r"([0-9]{1,6})x([0-9]{1,6})")


#: An export's time limit when none is asked for: seconds a megapixel, by quality, and at least
#: EXPORT_TIMEOUT_MIN. Measured on 2 shared cores at load 11: a draft took about 400 s a
#: megapixel on two threads; a final costs about three times a draft. The limit leaves four
#: times that (a 1920x1080 final: 3.5 hours), so only a runaway render reaches it.
EXPORT_SECONDS_PER_MEGAPIXEL = {Quality.DRAFT: 1800.0, Quality.FINAL: 6000.0}
EXPORT_TIMEOUT_MIN = 600.0


def default_export_timeout(size: tuple[int, int], quality: str) -> float:
    """The time limit of an export of ``size`` in ``quality`` when none is given (seconds)."""
    megapixels = size[0] * size[1] / 1_000_000
    return max(EXPORT_TIMEOUT_MIN, round(megapixels * EXPORT_SECONDS_PER_MEGAPIXEL[quality_of(quality)]))


def size_of_text(text: str) -> tuple[int, int] | None:
    """``320x240`` → (320, 240); None when the text is no such size (or too large a picture)."""
    match = SIZE_TEXT.fullmatch(text.lower())
    if match is None:
        return None
    width, height = int(match[1]), int(match[2])
    return (width, height) if size_problem((width, height)) is None else None


def size_problem(size: tuple[int, int]) -> str | None:
    """What is wrong with a picture size, or None: empty, a side over MAX_PICTURE_SIDE, or more
    than MAX_PICTURE_PIXELS pixels."""
    width, height = size
    if width < 1 or height < 1:
        return f"picture size {width}x{height} is empty"
    if max(width, height) > MAX_PICTURE_SIDE or width * height > MAX_PICTURE_PIXELS:
        return (f"picture size {width}x{height} is too large (at most {MAX_PICTURE_PIXELS // 1_000_000} "
                f"megapixels, {MAX_PICTURE_SIDE} pixels a side)")
    return None


@dataclass(frozen=True)
class RenderSettings:
    """Size, quality, parallelism and limits of a generation's renders.

    The CLI builds one from its options; ``render``, ``next`` and the autopilot
    pass it whole to the render stage, and the autopilot uses the same for every
    generation of a run.
    """

    size: tuple[int, int] = DEFAULT_SIZE
    #: A Quality (a name given is checked and turned into one).
    quality: str = DEFAULT_QUALITY
    #: POV-Rays at once (None: one per core, plus two).
    jobs: int | None = None
    #: Seconds one picture may take before POV-Ray is killed (None: no limit).
    timeout: float | None = None
    backend: str = DEFAULT_BACKEND
    #: Where the backend runs (a Dask scheduler); scoring always stays on this machine.
    options: BackendOptions = BackendOptions()
    retries: int = DEFAULT_RETRIES
    #: POV-Ray runs inside the bubblewrap sandbox (False: ``--no-sandbox``, unconfined).
    sandbox: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "quality", quality_of(self.quality))
        problem = size_problem(self.size)
        if problem is not None:
            raise SettingsError(problem)
        if self.jobs is not None and self.jobs < 1:
            raise SettingsError(f"renders at once must be at least 1, not {self.jobs}")
        if self.timeout is not None and not self.timeout > 0:
            raise SettingsError(f"a render's time limit must be positive, not {self.timeout}")
        if self.retries < 0:
            raise SettingsError(f"retries cannot be negative, not {self.retries}")
