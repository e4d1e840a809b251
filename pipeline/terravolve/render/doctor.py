"""What this machine can render with (``terravolve doctor``): each tool and capability the
project uses, found or not, its version, a one-line verdict and, when it is missing, the fix.

POV-Ray 3.7 and a bubblewrap that can confine a process here are what a render needs (or
POV-Ray alone with TERRAVOLVE_NO_SANDBOX=1); ffmpeg (the video extra's or the system's) makes fly-overs,
Dask renders on a cluster, Chromium runs the browser tests. Every check runs a real program or
import, never guesses from a file's presence alone.
"""

from __future__ import annotations

import importlib.metadata
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass

from terravolve import __version__
from terravolve.core.errors import TerravolveError


@dataclass(frozen=True)
class Check:
    """One tool or capability: whether it works here, what was found, what to do if not."""

    name: str
    ok: bool
    found: str
    #: What it is for, and whether a render needs it.
    role: str
    needed: bool
    fix: str = ""

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def _python() -> Check:
    version = ".".join(map(str, sys.version_info[:3]))
    ok = sys.version_info >= (3, 11)
    return Check("python", ok, f"Python {version}, terravolve {__version__}", "runs Terravolve", True,
                 "" if ok else "install Python 3.11 or newer")


def _povray() -> Check:
    from terravolve.render.job import POVRAY, povray_version

    fix = "apt-get install povray (Debian, Ubuntu), or your system's POV-Ray 3.7 package"
    try:
        version = povray_version()
    except TerravolveError as exc:
        return Check("povray", False, str(exc).split(":", 1)[-1].strip() if shutil.which(POVRAY) else "not found",
                     "renders every picture", True, fix)
    return Check("povray", "3.7" in version, version, "renders every picture", True,
                 "" if "3.7" in version else fix)


def _sandbox() -> Check:
    from terravolve.render.sandbox import BWRAP, NO_SANDBOX_ENV, require_sandbox

    unconfined = bool(os.environ.get(NO_SANDBOX_ENV))
    role = "confines POV-Ray while it renders"
    path = shutil.which(BWRAP)
    try:
        require_sandbox()
    except TerravolveError as exc:
        why = str(exc).split(": ", 1)[-1] if path else "not found"
        fix = ("apt-get install bubblewrap" if path is None else
               "allow unprivileged user namespaces (sysctl kernel.unprivileged_userns_clone=1), or a setuid bwrap")
        fix += f"; or render unconfined with {NO_SANDBOX_ENV}=1 (only scenes you trust)"
        return Check("bubblewrap", False, why[:160], role + (f" ({NO_SANDBOX_ENV} is set: not needed)"
                                                             if unconfined else ""), not unconfined, fix)
    version = _first_line([path or BWRAP, "--version"])
    return Check("bubblewrap", True, f"{version}, confines a process here", role, not unconfined)


def _ffmpeg() -> Check:
    from terravolve.core.tools import FFMPEG_FIX, ffmpeg_path

    try:
        exe = ffmpeg_path()
    except TerravolveError:
        return Check("ffmpeg", False, "not found (neither the video extra's nor the system's)",
                     "encodes fly-over videos", False, FFMPEG_FIX)
    return Check("ffmpeg", True, f"{_first_line([exe, '-version'])} ({exe})", "encodes fly-over videos", False)


def _dask() -> Check:
    try:
        version = importlib.metadata.version("distributed")
    except importlib.metadata.PackageNotFoundError:
        return Check("dask", False, "not installed", "renders on a Dask cluster (--backend dask)", False,
                     "pip install 'terravolve[cluster]'")
    return Check("dask", True, f"distributed {version}", "renders on a Dask cluster (--backend dask)", False)


def _chromium() -> Check:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return Check("chromium", True, _first_line([path, "--version"]),
                         "the gallery's and the studio's browser tests", False)
    return Check("chromium", False, "not found", "the gallery's and the studio's browser tests", False,
                 "apt-get install chromium")


def _first_line(command: list[str]) -> str:
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"cannot run: {exc}"[:160]
    lines = [line.strip() for line in (done.stdout + done.stderr).splitlines() if line.strip()]
    return lines[0][:160] if lines else f"exit {done.returncode}"


CHECKS: tuple[Callable[[], Check], ...] = (_python, _povray, _sandbox, _ffmpeg, _dask, _chromium)


def diagnose() -> list[Check]:
    """Every check, in order: what a render needs first, then the optional tools."""
    return [check() for check in CHECKS]


def can_render(checks: list[Check]) -> bool:
    """Whether a render can run: every needed check passed."""
    return all(check.ok for check in checks if check.needed)
