"""Tests of terravolve.render.backends: every backend maps jobs; the dask backend with real Dask
(loopback only) and the real POV-Ray, at tiny sizes."""

from __future__ import annotations

import concurrent.futures
import functools
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner

from terravolve.cli import cli
from terravolve.core.errors import RenderError
from terravolve.core.paths import Layout
from terravolve.render.backends import BACKENDS, THREADS, BackendOptions, backend_map
from terravolve.render.generation import generation_genomes, plan_jobs, render_generation, run_jobs
from terravolve.render.manifest import RenderStatus, read_render_manifest
from terravolve.render.settings import RenderSettings
from tests.helpers.runs import make_run

SMALL = (32, 24)
BIN = Path(sys.executable).parent


def _square(n: int) -> int:
    return n * n


@pytest.mark.parametrize("name", [pytest.param(name, marks=[pytest.mark.cluster] if name == "dask" else [])
                                  for name in sorted(BACKENDS)])  # a local Dask cluster: 10-25 s to start
def test_every_backend_maps_all_jobs(name: str, loky_alone: None) -> None:
    results = list(BACKENDS[name](_square, range(6), 2, BackendOptions()))
    squares = [r for r in results if isinstance(r, int)]
    assert len(squares) == len(results) and sorted(squares) == [0, 1, 4, 9, 16, 25]
    assert list(BACKENDS[name](_square, [], 2, BackendOptions())) == []


def test_the_threads_map_yields_each_result_as_it_is_ready_and_starts_no_process() -> None:
    import threading

    import psutil

    release = threading.Event()

    def work(name: str) -> str:
        if name == "held":
            release.wait(30)
        return name

    before = {child.pid for child in psutil.Process().children(recursive=True)}
    results = backend_map(THREADS)(work, ["held", "free"], 2, BackendOptions())
    assert next(results) == "free"  # while the first is still held
    release.set()
    assert list(results) == ["held"]
    assert {child.pid for child in psutil.Process().children(recursive=True)} == before
    squares = [r for r in backend_map(THREADS)(_square, range(6), 2, BackendOptions()) if isinstance(r, int)]
    assert sorted(squares) == [0, 1, 4, 9, 16, 25]
    assert list(backend_map(THREADS)(_square, [], 2, BackendOptions())) == []
    assert THREADS not in BACKENDS  # not a choice of the command line


def test_a_threads_map_its_caller_stops_taking_from_tells_its_running_threads_to_stop() -> None:
    """What an interrupt does: the caller stops taking results, and a thread still waiting on
    its POV-Ray is told (orphaned), so it kills it instead of rendering on."""
    import threading
    from collections.abc import Generator
    from typing import cast

    from terravolve.render.backends import orphaned

    started, stopped = threading.Event(), []

    def work(name: str) -> str:
        if name == "long":
            started.set()
            deadline = time.monotonic() + 30
            while not orphaned():
                if time.monotonic() > deadline:
                    return name
                time.sleep(0.01)
            stopped.append(name)
            return name
        started.wait(30)
        return name

    results = cast(Generator[str, None, None], backend_map(THREADS)(work, ["long", "short"], 2, BackendOptions()))
    assert next(results) == "short"
    results.close()  # returns once the running thread has ended
    assert stopped == ["long"]
    assert not orphaned()  # the caller's own thread is no render's


# -- the dask backend on a real Dask cluster (marked cluster) -----------------------------------

def _pictures(layout: Layout) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in layout.all_pictures(0)}


@pytest.mark.cluster
@pytest.mark.povray
def test_a_local_cluster_renders_the_same_bytes_as_loky(tmp_path: Path) -> None:
    loky, dask = make_run(tmp_path / "loky", population=4, seed=5), make_run(tmp_path / "dask", population=4, seed=5)
    render_generation(loky, 0, settings=RenderSettings(SMALL, jobs=2, backend="loky"), progress=False)
    summary = render_generation(dask, 0, settings=RenderSettings(SMALL, jobs=2, backend="dask"), progress=False)
    assert summary.failed == [] and summary.count(RenderStatus.RENDERED) == 4
    assert len(_pictures(dask)) == 4
    assert _pictures(dask) == _pictures(loky)
    assert [e.status for e in read_render_manifest(dask, 0) or []] == ["rendered"] * 4


def _start(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([str(BIN / "dask"), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _wait_for(condition: Callable[[], object], seconds: float, what: str) -> None:
    """Wait until ``condition()`` is true (truthy), failing the test after ``seconds``."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} after {seconds} s")
        time.sleep(0.1)


@pytest.mark.cluster
@pytest.mark.povray
def test_render_on_command_line_scheduler_and_workers(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _start("scheduler", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                       "--port", "0", "--no-dashboard")
    workers: list[subprocess.Popen[bytes]] = []
    try:
        _wait_for(scheduler_file.is_file, 30, "scheduler file")
        workers = [_start("worker", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                          "--nthreads", "1", "--resources", "povray=1", "--no-dashboard")
                   for _ in range(2)]
        assert json.loads(scheduler_file.read_text())["address"].startswith("tcp://127.0.0.1:")
        result = CliRunner().invoke(cli, ["render", "--root", str(layout.root), "--size", "32x24",
                                          "--backend", "dask", "--scheduler-file", str(scheduler_file)],
                                    catch_exceptions=False)
        assert result.exit_code == 0, result.output
        assert "4 rendered, 0 up to date, 0 failed" in result.output
        assert len(_pictures(layout)) == 4
    finally:
        for process in [*workers, scheduler]:
            _stop(process)


@pytest.mark.cluster
@pytest.mark.povray
def test_a_scheduler_without_workers_is_a_clear_error_not_a_hang(tmp_path: Path) -> None:
    from terravolve.core.errors import BackendError
    from terravolve.render.backends import dask_map

    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _start("scheduler", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                       "--port", "0", "--no-dashboard")
    try:
        _wait_for(scheduler_file.is_file, 30, "scheduler file")
        options = BackendOptions(scheduler_file=scheduler_file, worker_wait=2)
        with pytest.raises(BackendError, match="has no worker after 2 s"):
            list(dask_map(abs, [-1, -2], 2, options))
        layout = make_run(tmp_path / "run", population=4, seed=5)
        result = CliRunner().invoke(cli, ["render", "--root", str(layout.root), "--backend", "dask",
                                          "--scheduler-file", str(scheduler_file), "--worker-wait", "1.5"])
        assert result.exit_code == 1, result.output
        assert "has no worker after 1.5 s" in result.output
        assert not any(layout.all_pictures(0))
    finally:
        _stop(scheduler)


@pytest.mark.cluster
@pytest.mark.povray
def test_worker_wait_needs_the_dask_backend(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    for command in (["render"], ["evolve", "-n", "1", "--measure", "gcf"], ["next", "--measure", "gcf"]):
        result = CliRunner().invoke(cli, [*command, "--root", str(layout.root), "--worker-wait", "5"])
        assert result.exit_code == 2, (command, result.output)
        assert "--worker-wait needs --backend dask" in result.output


@pytest.mark.cluster
@pytest.mark.povray
def test_when_the_last_worker_leaves_the_render_gives_up_not_hangs(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=3, seed=9)
    jobs = plan_jobs(layout, generation_genomes(layout, 0), size=(320, 240))
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = _start("scheduler", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                       "--port", "0", "--no-dashboard")
    worker = None
    try:
        _wait_for(scheduler_file.is_file, 30, "scheduler file")
        worker = _start("worker", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
                        "--nthreads", "1", "--no-dashboard")
        # the worker must be there before the render starts: on a loaded machine it may
        # take longer to join than the 3 s the render allows a cluster without workers
        from distributed import Client

        with Client(scheduler_file=str(scheduler_file), timeout=60) as client:  # type: ignore[no-untyped-call]
            client.wait_for_workers(1, timeout=60)
        options = BackendOptions(scheduler_file=scheduler_file, worker_wait=3)
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            rendering = pool.submit(functools.partial(run_jobs, jobs, n_jobs=1, backend="dask", progress=False,
                                                        options=options))
            _wait_for(lambda: any(job.log.exists() for job in jobs), 60, "running render")
            _stop(worker)  # the worker and its nanny: no worker is left
            summary = rendering.result(timeout=90)  # a hang fails here
        assert summary.failed, "every render finished before the worker left"
        assert summary.count(RenderStatus.RENDERED) + len(summary.failed) == 3
        lost = [r for r in summary.records if r.status == "failed"]
        assert all("no Dask worker left for 3 s" in r.message for r in lost), [r.message for r in lost]
        assert not any(job.output.exists() for job in jobs if job.id in summary.failed)
    finally:
        for process in [worker, scheduler]:
            if process is not None:
                _stop(process)


@pytest.mark.cluster
@pytest.mark.povray
def test_a_scheduler_option_needs_the_dask_backend(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    result = CliRunner().invoke(cli, ["render", "--root", str(layout.root), "--scheduler", "tcp://127.0.0.1:1"])
    assert result.exit_code == 2
    assert "--backend dask" in result.output


@pytest.mark.cluster
@pytest.mark.povray
def test_a_missing_scheduler_file_is_a_clear_error(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    result = CliRunner().invoke(cli, ["render", "--root", str(layout.root), "--backend", "dask",
                                      "--scheduler-file", str(tmp_path / "nowhere.json")])
    assert result.exit_code == 1
    assert "nowhere.json" in result.output


@pytest.mark.cluster
@pytest.mark.povray
def test_a_killed_worker_becomes_a_retried_render(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    layout = make_run(tmp_path / "run", population=4, seed=9)
    jobs = plan_jobs(layout, generation_genomes(layout, 0), size=(160, 120))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,  # type: ignore[no-untyped-call]
                      dashboard_address=None, resources={"povray": 1}) as cluster, \
            Client(cluster) as client:  # type: ignore[no-untyped-call]
        options = BackendOptions(scheduler=cluster.scheduler_address)
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            rendering = pool.submit(functools.partial(run_jobs, jobs, n_jobs=2, backend="dask", progress=False,
                                                        options=options))

            def busy() -> dict[str, list[str]]:
                return {w: list(keys) for w, keys in client.processing().items() if keys}

            # Kill a worker once POV-Ray runs under it (its log is open).
            _wait_for(lambda: busy() and any(job.log.exists() for job in jobs), 60, "running render")
            victim, keys = next(iter(busy().items()))
            pid = client.run(os.getpid, workers=[victim])[victim]
            os.kill(pid, signal.SIGKILL)
            summary = rendering.result(timeout=120)  # a hang fails here
        assert summary.failed == [] and summary.count(RenderStatus.RENDERED) == 4
        assert all(job.output.is_file() for job in jobs)
        story = client.story(keys[0])
        assert sum(1 for event in story if event[2] == "processing") >= 2, story
        assert pid not in client.run(os.getpid).values()


@pytest.mark.cluster
@pytest.mark.povray
def test_an_always_failing_render_exits_4_the_others_done(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    jobs = plan_jobs(layout, generation_genomes(layout, 0), size=SMALL)
    jobs[1] = replace(jobs[1], text="camera { this is not a scene\n")  # POV-Ray fails on it every time
    summary = run_jobs(jobs, n_jobs=2, backend="dask", progress=False)
    with pytest.raises(RenderError) as failure:
        summary.raise_for_failures()
    assert failure.value.exit_code == 4
    assert "g0000-01: failed: POV-Ray exit" in str(failure.value)
    assert "(2 attempt(s))" in str(failure.value)
    assert sorted(_pictures(layout)) == ["g0000-00.png", "g0000-02.png", "g0000-03.png"]


@pytest.mark.cluster
@pytest.mark.povray
def test_evolve_runs_the_autopilot_on_dask(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    result = CliRunner().invoke(cli, ["evolve", "-n", "1", "--root", str(layout.root), "--size", "32x24",
                                      "--backend", "dask", "--jobs", "2", "-q"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert len(layout.all_pictures(1)) == 4 and layout.scores_file(1).is_file()
    assert 'backend = "dask"' in layout.autopilot_record(0).read_text(encoding="utf-8")


@pytest.mark.cluster
@pytest.mark.povray
def test_without_dask_the_error_says_how_to_install_it(tmp_path: Path) -> None:
    layout = make_run(tmp_path / "run", population=4, seed=5)
    # An interpreter where importing distributed fails, as it does when the extra is not installed.
    code = ("import sys; sys.modules['distributed'] = None; from terravolve.cli import main; "
            f"sys.argv = ['terravolve', 'render', '--root', {str(layout.root)!r}, '--backend', 'dask']; main()")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert "pip install 'terravolve[cluster]'" in result.stderr
    assert not layout.all_pictures(0)


_ORPHAN_SCRIPT = """
import os, sys, time
from terravolve.render.backends import loky_map

def job(folder):
    # each worker says it is running, then works far longer than the test waits
    with open(os.path.join(folder, str(os.getpid())), "w"):
        pass
    time.sleep(120)
    return os.getpid()

list(loky_map(job, [sys.argv[1]] * 2, 2))
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead too: it only waits for its (new) parent to reap it
    with open(f"/proc/{pid}/stat") as stat:
        return stat.read().rsplit(")", 1)[1].split()[0] != "Z"


def test_loky_workers_die_with_a_killed_command(tmp_path: Path, loky_alone: None) -> None:
    """kill -9 of the process that started the loky workers ends them (they do not sit idle,
    or finish renders nobody waits for, for minutes)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    main = subprocess.Popen([sys.executable, "-c", _ORPHAN_SCRIPT, str(tmp_path)], env=env)
    deadline = time.monotonic() + 120
    while len(list(tmp_path.iterdir())) < 2 and time.monotonic() < deadline and main.poll() is None:
        time.sleep(0.2)
    workers = [int(p.name) for p in tmp_path.iterdir()]
    assert len(workers) == 2 and main.poll() is None
    assert all(_alive(pid) for pid in workers)
    main.send_signal(signal.SIGKILL)
    main.wait()
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(_alive(pid) for pid in workers)


def test_watching_the_parent_starts_nothing_in_the_parent_itself() -> None:
    from terravolve.render.backends import watch_parent

    assert watch_parent(os.getpid()) is False


_KILLED_WITH_A_POOL = """
import time
from terravolve.render.backends import loky_map

list(loky_map(abs, [-1, -2, -3, -4], 2))  # the pool stays, for reuse, with its semaphores
print("ready", flush=True)
time.sleep(120)
"""


def _left_in_shared_memory(pid: int) -> list[str]:
    return sorted(name for name in os.listdir("/dev/shm")
                  if name.startswith((f"sem.loky-{pid}-", f"joblib_memmapping_folder_{pid}_")))


def test_what_a_killed_command_leaves_in_dev_shm_is_swept_by_the_next(tmp_path: Path, loky_alone: None) -> None:
    """kill -9 of a command's whole process group (as a terminal's kill does) takes loky's resource
    tracker with it, which would have removed them: the next parallel map sweeps them instead."""
    from terravolve.render.backends import loky_map

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    killed = subprocess.Popen([sys.executable, "-c", _KILLED_WITH_A_POOL], env=env, stdout=subprocess.PIPE,
                              text=True, start_new_session=True)
    assert killed.stdout is not None and killed.stdout.readline() == "ready\n"
    # its semaphores and its memmapping folder, while it runs (once it is killed, any parallel
    # map on the machine may sweep them: another test's, on another worker)
    assert _left_in_shared_memory(killed.pid)
    os.killpg(killed.pid, signal.SIGKILL)
    killed.wait()
    time.sleep(0.5)  # its workers see it gone
    assert sorted(loky_map(abs, [-1, -2], 2)) == [1, 2]
    assert _left_in_shared_memory(killed.pid) == []


_ORPHANED_WORKER = """
import os, sys, time
from terravolve.render import backends

parent = os.getppid()
backends.watch_parent(parent, interval=3600)  # its thread would end this process much later
said = [backends.orphaned()]
print("ready", flush=True)
while os.getppid() == parent:
    time.sleep(0.01)
said.append(backends.orphaned())
open(sys.argv[1], "w").write(repr(said))
"""

_MIDDLE = """
import subprocess, sys
child = subprocess.Popen([sys.executable, "-c", sys.argv[1], sys.argv[2]], stdout=subprocess.PIPE, text=True)
child.stdout.readline()
print(child.pid, flush=True)
"""


def test_a_worker_knows_at_once_when_its_command_has_died(tmp_path: Path) -> None:
    said = tmp_path / "said"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    middle = subprocess.run([sys.executable, "-c", _MIDDLE, _ORPHANED_WORKER, str(said)], env=env,
                            capture_output=True, text=True, timeout=120, check=True)  # it exits: the worker's orphaned
    worker = int(middle.stdout.split()[0])
    deadline = time.monotonic() + 60
    while not said.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert said.read_text() == "[False, True]", worker


@pytest.mark.povray
def test_an_orphaned_worker_delivers_no_picture(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from terravolve.render import backends
    from terravolve.render.job import render_one

    layout = make_run(tmp_path, population=2)
    [job, _] = plan_jobs(layout, generation_genomes(layout, 0), size=(32, 24))
    monkeypatch.setattr(backends, "_parent", os.getppid() + 1)  # as in a worker whose command died
    record = render_one(job)
    assert record.status == RenderStatus.FAILED and "the command that asked for it is gone" in record.message
    assert not job.output.exists() and not job.key_file.exists()
