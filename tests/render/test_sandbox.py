"""Tests of terravolve.render.sandbox: POV-Ray confined by bubblewrap, the scene check out of the way.

The hostile scenes go straight to ``run_povray`` (``render_one`` would refuse
them by their text first): what stops them here is the sandbox alone.
"""

from __future__ import annotations

import os
import subprocess
import uuid
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.errors import SandboxError
from terravolve.core.images import PNG_SIGNATURE
from terravolve.core.paths import Layout, private_output_prefix, private_outputs
from terravolve.render import sandbox
from terravolve.render.job import Prepared, RenderJob, _render, job_limits, record_maker, render_one, run_povray
from terravolve.render.manifest import RenderStatus


def _povray_alone(job: RenderJob, text: str) -> tuple[int, str, set[str]]:
    """POV-Ray in the sandbox on ``text``, no scene check: its exit code, its log (on one line), what it
    left in its private folder (``{out}`` in the text is that folder)."""
    with sandbox.private_folder(job.scene.parent, job.id) as folder:
        job.scene.write_text(text.replace("{out}", str(folder)), encoding="utf-8")
        code = run_povray(job, folder / "picture.hdr")
        left = {p.name for p in folder.iterdir()}
    return code, " ".join(job.log.read_text(encoding="utf-8", errors="replace").split()), left  # unwrapped


def _writes(path: Path | str, handle: str = "O") -> str:
    """Directives that write a file, hidden from the text check by a comment (as in issue 13)."""
    return (f'# /**/ fopen {handle} "{path}" write\n# /**/ write ({handle}, "x")\n'
            f"# /**/ fclose {handle}\n")


@pytest.mark.povray
def test_a_scene_writes_only_into_its_private_folder(job: RenderJob) -> None:
    target = Path(f"/tmp/pwned-{uuid.uuid4().hex}")
    code, log, left = _povray_alone(job, "#version 3.7;\n" + _writes(target) + _writes("{out}/proof.txt", "P"))
    assert code == 0, log
    assert not target.exists()  # it wrote into the sandbox's own /tmp, gone with it
    assert left == {"picture.hdr", "proof.txt"}  # the directives did run: inside, writing works
    for outside in (job.output.with_name("pwned.txt"), job.scene.with_name("pwned.txt")):
        _povray_alone(job, "#version 3.7;\n" + _writes(outside))
        assert not outside.exists()  # the scene's folder is read-only, the pictures' is not there


@pytest.mark.povray
def test_a_scene_reads_only_its_own_folder(job: RenderJob) -> None:
    beside = job.output.parent / "secret.inc"  # in the run folder, but not the scene's folder
    inside = job.scene.parent / "inside.inc"
    for path in (beside, inside):
        path.write_text("#declare Included = 1;\n", encoding="utf-8")
    for included in ("/etc/hostname", beside):
        code, log, _ = _povray_alone(job, f'#version 3.7;\n#declare F="{included}";\n#include F\n')
        assert code != 0 and "Cannot open include file" in log, log
        assert f"file{included}." in "".join(log.split())  # POV-Ray wraps its lines, even inside a path
    code, log, _ = _povray_alone(job, f'#version 3.7;\n#declare F="{inside}";\n#include F\n'
                                      '#if (Included != 1) #error "not read" #end\n')
    assert code == 0, log


@pytest.mark.povray
def test_a_scene_that_includes_functions_inc_renders(job: RenderJob) -> None:
    text = ('#version 3.7;\n#include "functions.inc"\ncamera { location <0, 1, -4> look_at 0 }\n'
            "light_source { <3, 5, -4> rgb 1 }\n"
            "isosurface { function { f_sphere(x, y, z, 1) } contained_by { box { -2, 2 } } pigment { rgb 1 } }\n")
    record = render_one(replace(job, text=text))
    assert record.status == RenderStatus.RENDERED, record.message
    assert job.output.read_bytes().startswith(PNG_SIGNATURE)
    assert not private_outputs(job.scene.parent)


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
    pairs = list(zip(command, command[1:], command[2:], strict=False))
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


def _no_bubblewrap(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(sandbox, "BWRAP", str(tmp_path / "no-such-bwrap"))


@pytest.mark.povray
def test_without_bubblewrap_render_stops_with_one_line_saying_what_to_do(
        small_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _no_bubblewrap(monkeypatch, tmp_path)
    result = CliRunner().invoke(cli, ["render", "--root", str(small_run), "--size", "32x24"])
    assert result.exit_code == 4
    [line] = result.output.splitlines()
    assert "bubblewrap is not installed" in line and "`apt-get install bubblewrap`" in line
    assert "--no-sandbox" in line and "TERRAVOLVE_NO_SANDBOX=1" in line
    assert not Layout(small_run).all_pictures(0)
    with pytest.raises(SandboxError):
        sandbox.require_sandbox()


def test_a_bubblewrap_that_cannot_run_is_named_with_its_reason(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    broken = tmp_path / "bwrap"
    broken.write_text("#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setattr(sandbox, "BWRAP", str(broken))
    with pytest.raises(SandboxError, match=r"cannot run here \(bwrap: No permissions to create new namespace\)"
                       r".*--no-sandbox"):
        sandbox.require_sandbox()


@pytest.mark.povray
@pytest.mark.parametrize("opt_out", [["--no-sandbox"], {sandbox.NO_SANDBOX_ENV: "1"}])
def test_the_opt_out_renders_without_bubblewrap(small_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                opt_out: list[str] | dict[str, str]) -> None:
    _no_bubblewrap(monkeypatch, tmp_path)
    flags, env = (opt_out, {}) if isinstance(opt_out, list) else ([], opt_out)
    # serial: POV-Ray starts from this process, where bubblewrap is missing
    result = CliRunner().invoke(cli, ["render", "--root", str(small_run), "--size", "32x24", "--backend", "serial",
                                      *flags], env=env)
    assert result.exit_code == 0, result.output
    assert "2 rendered" in result.output and len(Layout(small_run).all_pictures(0)) == 2


def test_the_cli_names_the_opt_out_variable_of_the_sandbox() -> None:
    from terravolve.cli.options import NO_SANDBOX_ENV

    assert NO_SANDBOX_ENV == sandbox.NO_SANDBOX_ENV


# -- limits: what POV-Ray may use, in the sandbox or not ---------------------------------------

def _loop(body: str, times: int) -> str:
    """A scene that runs ``body`` ``times`` times (its directives hidden from the text check)."""
    return (f"#version 3.7;\n#declare I = 0;\n#while (I < {times})\n{body}\n#declare I = I + 1;\n#end\n")


LINE = "x" * 200


@pytest.mark.povray
@pytest.mark.parametrize("sandboxed", [True, False])
def test_a_scene_that_writes_a_file_too_large_is_stopped_with_a_clear_error(job: RenderJob, sandboxed: bool) -> None:
    limits = job_limits(job)
    lines = limits.file_size // (5 * len(LINE)) * 2  # twice the limit, were it let through
    text = ('#version 3.7;\n# /**/ fopen O "{out}/big.txt" write\n'
            + _loop(f'#declare S = "{LINE}";\n# /**/ write (O, S, S, S, S, S)', lines) + "# /**/ fclose O\n")
    with sandbox.private_folder(job.scene.parent, job.id) as folder:
        job.scene.write_text(text.replace("{out}", str(folder)), encoding="utf-8")
        limited = replace(job, sandbox=sandboxed)
        record = _render(limited, folder / "picture.hdr", Prepared(job.key, {}), record_maker(limited))
        written = (folder / "big.txt").stat().st_size
    assert record.status == RenderStatus.FAILED
    assert record.message.startswith("POV-Ray was stopped by its file-size limit (")
    assert f"files of {limits.file_size // sandbox.MIB} MiB" in record.message and str(job.log) in record.message
    assert written <= limits.file_size
    assert record.attempts == 1  # a limit is final: not tried again


@pytest.mark.povray
def test_a_scene_that_writes_too_many_files_is_stopped(job: RenderJob) -> None:
    limits = job_limits(job)
    text = _loop('#declare F = concat("{out}/f", str(I, 0, 0), ".txt");\n'
                 "# /**/ fopen O F write\n# /**/ write (O, \"x\")\n# /**/ fclose O", limits.folder_files * 20)
    with sandbox.private_folder(job.scene.parent, job.id) as folder:
        job.scene.write_text(text.replace("{out}", str(folder)), encoding="utf-8")
        record = _render(job, folder / "picture.hdr", Prepared(job.key, {}), record_maker(job))
    assert record.status == RenderStatus.FAILED
    assert record.message.startswith("POV-Ray was stopped: its private folder held more than "
                                     f"{limits.folder_files} files (its limits: "), record.message
    assert not private_outputs(job.scene.parent)


def test_the_limits_fit_the_picture_asked_for() -> None:
    small, full = sandbox.povray_limits((64, 48), 1, None), sandbox.povray_limits((1920, 1080), 2, 600)
    assert small.cpu_seconds is None and full.cpu_seconds == 600 * 2 + 60
    assert small.address_space < full.address_space < 2 * 1024 ** 3  # 1920x1080 final: 560 MiB measured
    assert small.file_size < full.file_size < 128 * 1024 ** 2  # its HDR: 8 MiB at most
    assert sandbox.povray_limits((1920, 1080), 8, 600, frames=3).cpu_seconds == 600 * 8 * 3 + 60


def test_the_sandbox_s_tmp_and_shm_are_bounded_and_dev_is_read_only(tmp_path: Path) -> None:
    sandbox.require_sandbox()
    script = ("dd if=/dev/zero of=/tmp/fill bs=1M count=100 2>/dev/null; stat -c %s /tmp/fill; "
              "dd if=/dev/zero of=/dev/shm/fill bs=1M count=100 2>/dev/null; stat -c %s /dev/shm/fill; "
              "touch /dev/new 2>/dev/null || echo read-only")
    result = subprocess.run(sandbox.bwrap_command(["sh", "-c", script], [], tmp_path), capture_output=True,
                            text=True, timeout=60)
    assert result.stdout.split() == [str(sandbox.TMP_BYTES), str(sandbox.SHM_BYTES), "read-only"], result.stderr
