"""What POV-Ray's own log says a frame cost: the CPU-seconds of its parse, bounding and trace.

The render stage runs POV-Ray inside bubblewrap, whose inner process is not a
child this process waits for, so ``getrusage(RUSAGE_CHILDREN)`` misses it;
POV-Ray counts its threads' CPU time itself and prints it at the end of the log.
CPU-seconds are what a frame costs on one core whatever else the machine runs
(wall seconds under load are not), and they leave out the front end's idle waits.
"""

from __future__ import annotations

import re
from pathlib import Path

_CPU = re.compile(r"with\s+([0-9.]+)\s+CPU-seconds total")
_VM_CALLS = re.compile(r"Function VM calls:\s+(\d+)")


def cpu_seconds(log: Path) -> float:
    """The sum of the CPU-seconds POV-Ray reports for every phase in ``log`` (0 if none)."""
    text = log.read_text(encoding="utf-8", errors="replace")
    return sum(float(value) for value in _CPU.findall(text))


def vm_calls(log: Path) -> int | None:
    """How many times the frame ran a function (the isosurface's search is most of them): a
    count that, unlike CPU-seconds, does not vary with the machine's load; None if not reported."""
    match = _VM_CALLS.search(log.read_text(encoding="utf-8", errors="replace"))
    return None if match is None else int(match[1])
