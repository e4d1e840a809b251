"""Run a terravolve command and watch every process it starts, and any it leaves behind.

The command runs under a small Python parent made a child subreaper (prctl), so that a
process the command leaves orphaned is re-parented to the watcher instead of init: after
the command exits, whatever is still the watcher's descendant outlived it. While the command
runs, its descendants are polled (every few milliseconds) and each one seen is counted, with
its command line: a worker pool lives long enough to be seen many times over.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

WATCHER = r"""
import ctypes, json, subprocess, sys, time
import psutil

PR_SET_CHILD_SUBREAPER = 36
ctypes.CDLL(None, use_errno=True).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)
command = json.loads(sys.argv[1])
child = subprocess.Popen(command, stdout=subprocess.DEVNULL)
me = psutil.Process()
seen = {}
while child.poll() is None:
    try:
        for process in psutil.Process(child.pid).children(recursive=True):
            try:
                seen[process.pid] = " ".join(process.cmdline())[:200]
            except psutil.Error:
                pass
    except psutil.Error:
        pass
    time.sleep(0.003)
# a process ended as the command ends has up to 10 s to be gone (a loaded machine is slow
# to reap); one the command leaves behind stays far longer (an idle pool worker: minutes)
deadline = time.monotonic() + 10
while me.children(recursive=True) and time.monotonic() < deadline:
    time.sleep(0.05)
left = []
for process in me.children(recursive=True):
    try:
        left.append(" ".join(process.cmdline())[:200])
        process.kill()
    except psutil.Error:
        pass
psutil.wait_procs(me.children(), timeout=5)
print(json.dumps({"code": child.returncode, "started": sorted(seen.values()), "left": left}))
"""


@dataclass(frozen=True)
class Watched:
    """What a watched command did: its exit code, the processes it started, those still alive after it."""

    code: int
    started: list[str]
    left: list[str]


def watch_command(*args: str | Path) -> Watched:
    """Run ``python -m terravolve ARGS`` watched (see the module's docstring)."""
    command = [sys.executable, "-m", "terravolve", *map(str, args)]
    out = subprocess.run([sys.executable, "-c", WATCHER, json.dumps(command)], capture_output=True, text=True,
                         check=True, timeout=600).stdout
    found = json.loads(out.splitlines()[-1])
    return Watched(found["code"], found["started"], found["left"])
