"""How a generation is rendered: one set of settings from the command line to every job."""

from __future__ import annotations

from dataclasses import dataclass

from terravolve.render.backends import BackendOptions

#: The picture size of evolving: 320x240, as the paper's.
DEFAULT_SIZE = (320, 240)
DEFAULT_QUALITY = "draft"
#: terravolve.render.scene.QUALITIES' names (a test checks they agree; kept here so --help stays instant).
QUALITY_NAMES = ("draft", "final")
DEFAULT_BACKEND = "loky"
#: POV-Ray runs again this many times after a non-zero exit (a timeout is final).
DEFAULT_RETRIES = 1


def format_size(size: tuple[int, int]) -> str:
    """(320, 240) → ``320x240``."""
    return f"{size[0]}x{size[1]}"


def size_of_text(text: str) -> tuple[int, int] | None:
    """``320x240`` → (320, 240); None when the text is no such size."""
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit() or int(width) < 1 or int(height) < 1:
        return None
    return int(width), int(height)


@dataclass(frozen=True)
class RenderSettings:
    """Size, quality, parallelism and limits of a generation's renders.

    The CLI builds one from its options; ``render``, ``next`` and the autopilot
    pass it whole to the render stage, and the autopilot uses the same for every
    generation of a run.
    """

    size: tuple[int, int] = DEFAULT_SIZE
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
