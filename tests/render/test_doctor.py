"""terravolve doctor: what a render needs, found or missing, with the fix; exit 0 only when a render
can run (4 otherwise, as a render that cannot run)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest


def doctor(path: str, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    clean = {k: v for k, v in os.environ.items() if k != "TERRAVOLVE_NO_SANDBOX"}
    return subprocess.run([sys.executable, "-m", "terravolve", "doctor", *args],
                          env={**clean, "PATH": path, **env}, capture_output=True, text=True, timeout=120)


def bin_with(tmp_path: Path, *names: str, fake: dict[str, str] | None = None) -> str:
    """A PATH of one folder holding links to ``names`` (and scripts ``fake`` maps to their text)."""
    folder = tmp_path / "bin"
    folder.mkdir(exist_ok=True)
    for name in names:
        found = shutil.which(name)
        if found:
            (folder / name).symlink_to(found)
    for name, text in (fake or {}).items():
        script = folder / name
        script.write_text(text, encoding="utf-8")
        script.chmod(0o755)
    return str(folder)


@pytest.mark.povray
def test_with_povray_and_a_working_sandbox_a_render_can_run(tmp_path: Path) -> None:
    done = doctor(os.environ["PATH"], "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    checks = {c["name"]: c for c in report["checks"]}
    assert report["can_render"] is True
    assert checks["povray"]["ok"] and "3.7" in checks["povray"]["found"]
    assert checks["bubblewrap"]["ok"] and checks["bubblewrap"]["needed"]


def test_without_povray_it_says_so_with_the_fix_and_exits_4(tmp_path: Path) -> None:
    done = doctor(bin_with(tmp_path, "bwrap", "true"))
    assert done.returncode == 4, done.stdout + done.stderr
    line = next(line for line in done.stdout.splitlines() if " povray " in line)
    assert line.startswith("MISSING")
    assert "apt-get install povray" in done.stdout
    assert done.stdout.rstrip().endswith("a render cannot run here: see the fixes above")


def test_a_bubblewrap_that_cannot_confine_is_missing_unless_renders_are_unconfined(tmp_path: Path) -> None:
    path = bin_with(tmp_path, "povray", "true",
                    fake={"bwrap": "#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\nexit 1\n"})
    done = doctor(path, "--json")
    checks = {c["name"]: c for c in json.loads(done.stdout)["checks"]}
    assert not checks["bubblewrap"]["ok"] and "namespace" in checks["bubblewrap"]["found"]
    assert "TERRAVOLVE_NO_SANDBOX=1" in checks["bubblewrap"]["fix"]
    if checks["povray"]["ok"]:
        assert done.returncode == 4
        unconfined = doctor(path, "--json", TERRAVOLVE_NO_SANDBOX="1")
        assert unconfined.returncode == 0, unconfined.stdout
        assert json.loads(unconfined.stdout)["can_render"] is True
