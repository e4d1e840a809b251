"""Parallel maps for rendering: name → ``map(func, jobs, n_jobs, options)`` yielding results as they finish.

The render stage asks this registry for a backend and never imports a
parallel library itself. Each backend runs ``func`` once per job, in any
order, and yields each result as soon as it is ready (so a progress bar can
advance); ``n_jobs`` is how many run at once on one machine. A job the engine
itself gave up on (a cluster whose workers kept dying under it) comes back as
a :class:`TaskLost` instead of a result, so one lost render never stops the rest.
"""

from __future__ import annotations

import os
import re
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from terravolve.core.atomic import remove_entry
from terravolve.core.errors import BackendError

J = TypeVar("J")
R = TypeVar("R")

#: Dask resource every terravolve worker may declare (``dask worker --resources povray=1``).
POVRAY_RESOURCE = "povray"
#: How often Dask runs a task again after the worker running it died (on top of
#: ``distributed.scheduler.allowed-failures``, which decides when a task that
#: kills workers is given up as ``KilledWorker``).
DASK_TASK_RETRIES = 2
CLUSTER_EXTRA_HINT = "pip install 'terravolve[cluster]'"
#: Seconds between looks at the cluster while no render finishes.
WATCH_INTERVAL = 1.0


@dataclass(frozen=True)
class BackendOptions:
    """Where a backend runs, beyond how many at once: a Dask scheduler's address or file."""

    scheduler: str | None = None
    scheduler_file: Path | None = None
    task_retries: int = DASK_TASK_RETRIES
    #: Seconds a cluster may go without any worker (before the first one comes,
    #: or after the last one left) before the render gives up on what is left.
    worker_wait: float = 120.0


@dataclass(frozen=True)
class TaskLost(Generic[J]):
    """A job the parallel engine could not run to an answer, and why."""

    job: J
    reason: str


Backend = Callable[[Callable[[J], R], Iterable[J], int, BackendOptions], Iterator["R | TaskLost[J]"]]


def serial_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int = 1,
               options: BackendOptions = BackendOptions()) -> Iterator[R]:
    """One job after another in this process (for debugging and tiny runs)."""
    for job in jobs:
        yield func(job)


#: Seconds between a loky worker's looks at whether the process that started it still lives.
PARENT_WATCH_INTERVAL = 0.05
_watching_parent = False
#: The process that started this worker (watch_parent), or None in a process that is no worker.
_parent: int | None = None


#: A thread_map's thread: the event set when its caller stopped taking results.
_thread_state = threading.local()


class Abandoned(Exception):
    """Raised in a thread_map's thread when the caller stopped taking results (the command was
    interrupted): the POV-Ray it waits on is stopped. Deliberately no TerravolveError, so no
    render falls back to rendering again on its own."""


def abandoned() -> bool:
    """True in a thread_map's thread whose caller stopped taking results (an interrupt)."""
    stop: threading.Event | None = getattr(_thread_state, "stop", None)
    return stop is not None and stop.is_set()


def orphaned() -> bool:
    """True in a loky worker whose command has died (its parent is gone), or in a thread_map's
    thread whose caller stopped taking results: what it would deliver now nobody waits for, so it
    delivers nothing (the watch thread ends a worker a moment later; a thread stops its POV-Ray)."""
    return abandoned() or (_parent is not None and os.getppid() != _parent)


def stop_if_abandoned() -> None:
    """Raise Abandoned in a thread_map's thread whose caller stopped taking results: its wait for
    POV-Ray ends, and POV-Ray is killed. (An orphaned loky worker is ended by its watch thread.)"""
    if abandoned():
        raise Abandoned("nobody waits for this render any more")


#: What joblib and loky leave in /dev/shm when the process that made them is killed: its
#: memmapping folders and its semaphores, each named with that process's id.
SHARED_MEMORY = Path("/dev/shm")
_LEFTOVER = re.compile(r"(?:joblib_memmapping_folder_|sem\.loky-)(?P<pid>[0-9]+)[-_]")


def sweep_shared_memory(folder: Path = SHARED_MEMORY) -> list[str]:
    """Remove joblib's memmapping folders and loky's semaphores in ``folder`` that a killed process
    of this user left (its id in their names, that process gone); the names removed. Those of
    living processes are left alone, and a sweep never fails the command that makes it."""
    removed: list[str] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _LEFTOVER.match(entry.name)
        if match is None:
            continue
        try:
            if entry.stat(follow_symlinks=False).st_uid != os.getuid():
                continue
            os.kill(int(match["pid"]), 0)
            continue  # it lives
        except ProcessLookupError:
            pass
        except (OSError, OverflowError):
            continue
        if remove_entry(entry):
            removed.append(entry.name)
    return sorted(removed)


def _exit_when_orphaned(parent: int, interval: float) -> None:
    """Exit this process as soon as ``parent`` is no longer its parent (it died: even by ``kill -9``)."""
    while os.getppid() == parent:
        time.sleep(interval)
    # the render running here, if any, dies with this process (bubblewrap's --die-with-parent)
    os._exit(1)


def watch_parent(parent: int, interval: float = PARENT_WATCH_INTERVAL) -> bool:
    """In a worker process started by ``parent``: a daemon thread that ends the worker as soon
    as its parent has died (at once if it died while the worker was starting). Started once per
    process; False (and nothing started) when called in ``parent`` itself.

    loky's idle workers only notice their parent has gone when they next ask for work, and
    joblib keeps them for minutes: after a ``kill -9`` of a command they would linger (and
    finish renders nobody waits for). loky runs this as each worker's initializer.
    """
    global _watching_parent, _parent
    if _watching_parent or os.getpid() == parent:
        return False
    _watching_parent = True
    _parent = parent
    threading.Thread(target=_exit_when_orphaned, args=(parent, interval), daemon=True,
                     name="terravolve-parent-watch").start()
    return True


def loky_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int,
             options: BackendOptions = BackendOptions()) -> Iterator[R]:
    """joblib's loky processes, ``n_jobs`` at a time, results in order of completion; each
    worker exits when this process dies."""
    from joblib import Parallel, delayed
    from joblib.parallel import LokyBackend

    job_list = list(jobs)
    if not job_list:
        return iter(())
    if n_jobs <= 1 or len(job_list) == 1:
        return serial_map(func, job_list)
    sweep_shared_memory()  # what an earlier command killed with kill -9 left there
    backend = LokyBackend(initializer=watch_parent, initargs=(os.getpid(),))
    parallel = Parallel(n_jobs=min(n_jobs, len(job_list)), backend=backend,
                        return_as="generator_unordered")
    results: Iterator[R] = iter(parallel(delayed(func)(job) for job in job_list))
    return results


def thread_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int,
               options: BackendOptions = BackendOptions()) -> Iterator[R]:
    """Threads of this process, ``n_jobs`` at a time, results in order of completion: for work
    that waits on processes of its own (POV-Ray), so no worker process is started before the
    first of them. When the caller stops taking results (an interrupt), the jobs not begun are
    cancelled and those running stop (``orphaned`` turns True in their threads: a POV-Ray
    waited on is killed, nothing more delivered)."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    job_list = list(jobs)
    if not job_list:
        return iter(())
    if n_jobs <= 1 or len(job_list) == 1:
        return serial_map(func, job_list)

    stop = threading.Event()

    def started() -> None:
        _thread_state.stop = stop

    def results() -> Iterator[R]:
        with ThreadPoolExecutor(max_workers=min(n_jobs, len(job_list)), thread_name_prefix="terravolve-render",
                                initializer=started) as pool:
            futures = [pool.submit(func, job) for job in job_list]
            try:
                for future in as_completed(futures):
                    yield future.result()
            finally:  # all taken, or the caller stopped (interrupted): what still runs stops
                stop.set()
                for future in futures:
                    future.cancel()

    return results()


def shutdown_local_workers() -> None:
    """Stop loky's worker processes, if this process started any, and wait for them to exit.

    joblib keeps its loky pool alive for reuse (workers idle about five minutes
    before they quit); a command that rendered calls this when it is done, so
    no POV-Ray worker outlives it. Nothing is imported or started when loky was
    never used.
    """
    module = sys.modules.get("joblib.externals.loky.reusable_executor")
    executor = getattr(module, "_executor", None) if module is not None else None
    if executor is not None:
        executor.shutdown(wait=True)


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise BackendError(f"the dask backend needs Dask's distributed scheduler: {CLUSTER_EXTRA_HINT}") from None
    return distributed


def dask_client(options: BackendOptions, n_jobs: int) -> Any:
    """A ``distributed.Client`` of the named cluster, or of a local one with ``n_jobs`` workers.

    The local cluster has one single-threaded worker process per render (POV-Ray
    runs one thread) and no dashboard; its workers declare the povray resource.
    """
    import logging

    distributed = _import_distributed()
    try:
        if options.scheduler_file is not None:
            if not Path(options.scheduler_file).is_file():
                raise BackendError(f"no Dask scheduler file {options.scheduler_file} "
                                   "(start `dask scheduler --scheduler-file` first)")
            return _with_workers(distributed.Client(scheduler_file=str(options.scheduler_file),
                                                    timeout="30s"), options)
        if options.scheduler is not None:
            return _with_workers(distributed.Client(options.scheduler, timeout="30s"), options)
    except (OSError, TimeoutError) as exc:
        where = options.scheduler or options.scheduler_file
        raise BackendError(f"cannot reach the Dask scheduler {where}: {exc}") from None
    cluster = distributed.LocalCluster(n_workers=n_jobs, threads_per_worker=1, processes=True,
                                       dashboard_address=None, resources={POVRAY_RESOURCE: 1},
                                       silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    # The client owns the local cluster: closing one closes both.
    client._terravolve_local_cluster = cluster
    return client


def _with_workers(client, options: BackendOptions):  # type: ignore[no-untyped-def]
    """The client, once its cluster has a worker; BackendError when none comes in time."""
    try:
        client.wait_for_workers(1, timeout=options.worker_wait)
    except TimeoutError:
        where = options.scheduler or options.scheduler_file
        client.close()
        raise BackendError(f"the Dask scheduler {where} has no worker after {options.worker_wait:g} s "
                           "(start `dask worker` processes on it)") from None
    return client


def _close(client) -> None:  # type: ignore[no-untyped-def]
    cluster = getattr(client, "_terravolve_local_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _workers_declare_povray(client) -> bool:  # type: ignore[no-untyped-def]
    workers = client.scheduler_info().get("workers", {}).values()
    return any(POVRAY_RESOURCE in (w.get("resources") or {}) for w in workers)


def dask_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int,
             options: BackendOptions = BackendOptions()) -> Iterator[R | TaskLost[J]]:
    """One Dask future per job (``client.submit``), answers as they complete.

    A worker that dies mid-task makes the scheduler run the task again elsewhere
    (``retries`` and Dask's allowed failures); a task given up on comes back as
    :class:`TaskLost`. So does every task still waiting once the cluster has
    had no worker at all for ``options.worker_wait`` seconds: the scheduler
    would hold them for ever. Tasks ask for the povray resource when the
    workers declare it.
    """
    job_list = list(jobs)
    if not job_list:
        return
    distributed = _import_distributed()
    client = dask_client(options, max(1, min(n_jobs, len(job_list))))
    try:
        resources = {POVRAY_RESOURCE: 1} if _workers_declare_povray(client) else None
        futures = [client.submit(func, job, pure=False, retries=options.task_retries,
                                 resources=resources) for job in job_list]
        job_of = {future.key: job for future, job in zip(futures, job_list, strict=True)}
        pending = set(futures)
        alone_since: float | None = None
        while pending:
            try:
                done, pending = distributed.wait(pending, timeout=WATCH_INTERVAL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                if client.scheduler_info().get("workers"):
                    alone_since = None
                    continue
                alone_since = alone_since if alone_since is not None else time.monotonic()
                if time.monotonic() - alone_since < options.worker_wait:
                    continue
                client.cancel(list(pending))
                for future in pending:
                    yield TaskLost(job_of[future.key], f"no Dask worker left for {options.worker_wait:g} s")
                return
            for future in done:
                try:
                    result = future.result()
                except Exception as exc:  # KilledWorker, a worker's own crash: this job only
                    yield TaskLost(job_of[future.key], f"{type(exc).__name__}: {exc}")
                else:
                    yield result
    finally:
        _close(client)


def local_workers(backend: str, n_jobs: int) -> int | None:
    """How many jobs ``backend`` runs at once, all on this machine (where the render stage
    renders small pictures in batches, one unit of work per batch); None for Dask, which
    keeps one picture per task: a task lost with its worker then costs one picture, and
    how many workers a cluster has is not known in advance."""
    return {"serial": 1, "loky": max(1, n_jobs), THREADS: max(1, n_jobs)}.get(backend)


#: The backend of what renders on this machine while a person waits for it (previews): POV-Rays
#: started from this process's threads (thread_map), no worker process started first. Not a
#: choice of the command line.
THREADS = "threads"


def backend_map(name: str) -> Backend[Any, Any]:
    """The parallel map of a backend's name (BACKENDS, or THREADS); KeyError for another."""
    return thread_map if name == THREADS else BACKENDS[name]


#: Backends by name; the CLI's choices come from here.
BACKENDS: dict[str, Backend[Any, Any]] = {
    "loky": loky_map,
    "serial": serial_map,
    "dask": dask_map,
}
