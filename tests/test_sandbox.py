"""Tests of terravolve.render.sandbox: bubblewrap's confinement, its probe, the private output folders."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from terravolve.errors import SandboxError
from terravolve.paths import private_output_prefix, private_outputs
from terravolve.render import sandbox


def _in_sandbox(tmp_path: Path, *command: str) -> subprocess.CompletedProcess[str]:
    readable, writable = tmp_path / "scenes", tmp_path / "out"
    readable.mkdir(exist_ok=True)
    writable.mkdir(exist_ok=True)
    return subprocess.run(sandbox.bwrap_command(list(command), [readable], writable), env={"HOME": "/nowhere"},
                          capture_output=True, text=True, timeout=60)


def test_the_sandbox_has_no_network_no_host_files_and_a_clean_environment(tmp_path: Path) -> None:
    env = _in_sandbox(tmp_path, "env")
    assert sorted(line.split("=")[0] for line in env.stdout.splitlines()) == ["HOME", "PATH", "PWD"]
    net = _in_sandbox(tmp_path, "bash", "-c", "echo > /dev/tcp/1.1.1.1/53")
    assert net.returncode != 0 and "unreachable" in net.stderr
    listed = _in_sandbox(tmp_path, "ls", "/", "/etc", "/tmp", "/dev")
    assert "home" not in listed.stdout.split() and "root" not in listed.stdout.split()
    assert "passwd" not in listed.stdout.split() and "hostname" not in listed.stdout.split()
    assert "sda" not in listed.stdout.split() and "null" in listed.stdout.split()
    writes = _in_sandbox(tmp_path, "bash", "-c", f"touch /usr/x {tmp_path / 'scenes'}/x; touch {tmp_path / 'out'}/x")
    assert writes.stderr.count("Read-only file system") == 2
    assert [p.name for p in tmp_path.rglob("x")] == ["x"] and (tmp_path / "out" / "x").exists()


def test_the_command_line_binds_read_only_but_for_the_private_folder(tmp_path: Path) -> None:
    command = sandbox.bwrap_command(["povray", "+Ia.pov"], [tmp_path / "scenes"], tmp_path / "out")
    assert Path(command[0]).name == "bwrap" and command[-2:] == ["/usr/bin/povray", "+Ia.pov"]
    for flag in ("--unshare-all", "--die-with-parent"):
        assert flag in command
    pairs = list(zip(command, command[1:], command[2:]))
    assert ("--cap-drop", "ALL", "--ro-bind") in pairs and ("--tmpfs", "/tmp", "--setenv") in pairs
    assert [(a, b) for flag, a, b in pairs if flag == "--bind"] == [(str(tmp_path / "out"),) * 2]
    read_only = {a for flag, a, b in pairs if flag == "--ro-bind"}
    assert str(tmp_path / "scenes") in read_only and "/usr" in read_only
    assert not read_only & {"/", "/etc", "/home", "/root", "/tmp", str(tmp_path)}


def test_a_private_folder_left_by_a_killed_render_is_removed(tmp_path: Path) -> None:
    gone = subprocess.Popen(["true"])
    gone.wait()
    host = sandbox.host_label()

    def folder(gid: str, pid: int) -> Path:
        path = tmp_path / f"{private_output_prefix(gid, host, pid)}x{pid}"
        path.mkdir()
        (path / ".picture.partial.pov-state").write_bytes(b"state")
        return path

    abandoned, live, other = folder("g0000-00", gone.pid), folder("g0000-00", os.getpid()), folder("g0000-01", gone.pid)
    with sandbox.private_folder(tmp_path, "g0000-00") as mine:
        assert mine in private_outputs(tmp_path, "g0000-00") and not any(mine.iterdir())
    assert not abandoned.exists() and not mine.exists()
    assert live.exists() and other.exists()


def test_a_bubblewrap_that_cannot_run_is_named_with_its_reason(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    broken = tmp_path / "bwrap"
    broken.write_text("#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setattr(sandbox, "BWRAP", str(broken))
    with pytest.raises(SandboxError, match=r"cannot run here \(bwrap: No permissions to create new namespace\)"
                       r".*--no-sandbox"):
        sandbox.require_sandbox()
