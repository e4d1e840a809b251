"""Run a checkout's command line as an installed Terravolve runs: the checkout's own library,
scene and page templates and shipped profiles, whatever Terravolve the interpreter has installed.

An editable install maps ``terravolve.templates`` and ``terravolve.profiles`` to its own
checkout, so a baseline put on PYTHONPATH alone would render with this checkout's templates (and
fail on a template variable it does not set). The benches that compare checkouts run each one
through ``command`` with ``environment``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: Loads the data packages from the checkout given first, then runs the command line.
LAUNCHER = """
import importlib.util, sys
tree = sys.argv[1]
for name, folder in (("terravolve.templates", "templates"), ("terravolve.profiles", "genomes/profiles")):
    spec = importlib.util.spec_from_file_location(name, f"{tree}/{folder}/__init__.py",
                                                  submodule_search_locations=[f"{tree}/{folder}"])
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
sys.argv = ["terravolve", *sys.argv[2:]]
from terravolve.__main__ import main
main()
"""


def command(tree: Path, *args: str) -> list[str]:
    """The argument list that runs ``terravolve ARGS`` with ``tree``'s code, templates and profiles."""
    return [sys.executable, "-c", LAUNCHER, str(tree.resolve()), *args]


def environment(tree: Path, **extra: str) -> dict[str, str]:
    """The environment for ``command``: ``tree``'s library first, bytecode written as an install has it."""
    env = {**os.environ, "PYTHONPATH": str(tree.resolve() / "pipeline"), **extra}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env
