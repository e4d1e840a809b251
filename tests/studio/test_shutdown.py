"""A studio stopped with SIGTERM after a breed ends as an exit: its render workers ended, nothing leaked."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from terravolve.studio.app import TOKEN_HEADER
from tests.helpers.cli import invoke


@pytest.mark.povray
def test_sigterm_after_a_breed_ends_the_studio_without_leaks(tmp_path: Path) -> None:
    root = tmp_path / "run"
    for args in (["init", "--population", "4", "--seed", "3"], ["settings", "--size", "32x24"], ["render"],
                 ["rank", "0", "g0000-01", "g0000-02"]):
        assert invoke(*args, "-q", "--root", str(root)).exit_code == 0, args
    log = tmp_path / "studio.log"
    with log.open("w") as errors:
        studio = subprocess.Popen([sys.executable, "-m", "terravolve", "studio", "--no-browser", "--port", "0", "-q",
                                   "--root", str(root)], stdout=subprocess.PIPE, stderr=errors, text=True,
                                  env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert studio.stdout is not None
        url = studio.stdout.readline().strip()
        found = re.search(r"token=([^&\s]+)", url)
        assert found is not None, url
        base, token = url.split("/?")[0], found[1]
        request = urllib.request.Request(f"{base}/breed", data=b'{"kind": "next"}', method="POST",
                                         headers={"Content-Type": "application/json", TOKEN_HEADER: token})
        assert urllib.request.urlopen(request, timeout=60).status == 202
        deadline = time.monotonic() + 240
        while True:
            with urllib.request.urlopen(f"{base}/breed/state?token={token}", timeout=60) as answer:
                state = json.load(answer)
            if not state["running"] or time.monotonic() > deadline:
                break
            time.sleep(0.3)
        assert not state["running"] and state["error"] == [] and state["result"] == 1, state
        studio.send_signal(signal.SIGTERM)
        assert studio.wait(60) == 128 + signal.SIGTERM
    finally:
        if studio.poll() is None:
            studio.kill()
            studio.wait(30)
    assert "leaked" not in log.read_text(), log.read_text()
    assert sorted(p.name for p in (root / "renders" / "gen-0001").glob("*.png")) == [
        f"g0001-0{i}.png" for i in range(4)]
