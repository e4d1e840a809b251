"""Parallel maps for rendering: name → ``map(func, jobs, n_jobs)`` yielding results as they finish.

The render stage asks this registry for a backend and never imports a
parallel library itself. Each backend runs ``func`` once per job, in any
order, and yields each result as soon as it is ready (so a progress bar can
advance); ``n_jobs`` is how many run at once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

J = TypeVar("J")
R = TypeVar("R")

Backend = Callable[[Callable[[J], R], Iterable[J], int], Iterator[R]]


def serial_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int = 1) -> Iterator[R]:
    """One job after another in this process (for debugging and tiny runs)."""
    for job in jobs:
        yield func(job)


def loky_map(func: Callable[[J], R], jobs: Iterable[J], n_jobs: int) -> Iterator[R]:
    """joblib's loky processes, ``n_jobs`` at a time, results in order of completion."""
    from joblib import Parallel, delayed

    job_list = list(jobs)
    if not job_list:
        return iter(())
    if n_jobs <= 1 or len(job_list) == 1:
        return serial_map(func, job_list)
    parallel = Parallel(n_jobs=min(n_jobs, len(job_list)), backend="loky",
                        return_as="generator_unordered")
    return iter(parallel(delayed(func)(job) for job in job_list))


#: Backends by name; the CLI's choices come from here.
BACKENDS: dict[str, Backend] = {
    "loky": loky_map,
    "serial": serial_map,
}
