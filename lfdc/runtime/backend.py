"""Where independent jobs (trials, training runs) execute: a local process pool or Ray.

Every command that fans work out (``lfdc eval``, ``lfdc sweep``, ``lfdc bench paper``) hands
:func:`run_jobs` a function, the arguments every job shares and one tuple of arguments per
job. The job's own arguments (a trial index, a training seed) decide its result, so a job
returns the same thing in a pool process, in this process or on a cluster node. The pool is
the default and needs nothing installed; ``--ray auto|ADDRESS`` (or ``$LFDC_RAY``) sends the
same jobs to a Ray cluster (:mod:`lfdc.runtime.ray_backend`, imported only then).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Generic, Literal, TypeVar

from lfdc.errors import ClusterError

R = TypeVar("R")
# The environment variable that names a Ray cluster when --ray is not given.
RAY_ENV = "LFDC_RAY"
# Times Ray reruns a job whose worker died (a lost node, an OOM kill) before giving up.
DEFAULT_MAX_RETRIES = 3
StartMethod = Literal["fork", "spawn", "forkserver"]


@dataclass(frozen=True)
class Backend:
    """Where :func:`run_jobs` runs: ``ray_address`` None is the local pool of ``workers``
    processes (one per core by default); ``"auto"`` or ``"host:port"`` is a Ray cluster."""

    ray_address: str | None = None
    workers: int | None = None
    start_method: StartMethod | None = None  # pool only: "spawn" for torch trainings
    max_retries: int = DEFAULT_MAX_RETRIES
    cpus_per_job: float = 1.0  # Ray only: what one job reserves on a node

    @property
    def kind(self) -> Literal["pool", "ray"]:
        return "pool" if self.ray_address is None else "ray"

    def pool_workers(self, jobs: int) -> int:
        """Processes the pool starts for ``jobs`` jobs (never more than jobs)."""
        return max(1, min(self.workers or os.cpu_count() or 1, jobs))


@dataclass(frozen=True)
class JobsOutcome(Generic[R]):
    """Every job's result in job order, and how the run went."""

    results: list[R]
    backend: Literal["pool", "ray"]
    workers: int  # pool processes, or the cluster's CPUs when the run started
    retried: int = 0  # jobs that started more than once because a worker was lost
    address: str | None = None  # the Ray cluster's address

    def to_json(self) -> dict[str, Any]:
        return {
            "backend": self.backend,
            "workers": self.workers,
            "retried_jobs": self.retried,
            **({"ray_address": self.address} if self.address else {}),
        }


def backend_from_options(
    ray: str | None, workers: int | None = None, start_method: StartMethod | None = None
) -> Backend:
    """The backend a command's ``--ray``/``--workers`` ask for (``$LFDC_RAY`` when no --ray;
    an empty value means the pool)."""
    address = ray if ray is not None else os.environ.get(RAY_ENV)
    address = address.strip() if address else None
    return Backend(ray_address=address or None, workers=workers, start_method=start_method)


def connect_backend(backend: Backend) -> None:
    """Reach the cluster now, before any work, so a missing Ray or a wrong address is one
    line at the start (the pool needs nothing)."""
    if backend.ray_address is not None:
        from lfdc.runtime.ray_backend import connect

        connect(backend.ray_address)


def run_jobs(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    *,
    shared: tuple[Any, ...] = (),
    backend: Backend | None = None,
    on_result: Callable[[int, R], None] | None = None,
) -> JobsOutcome[R]:
    """Run ``fn(*shared, *job)`` for every job; ``on_result(job_index, result)`` as each ends.

    ``shared`` travels once per run to a cluster (Ray's object store), so a task graph or a
    packed skill is never assumed on a worker's disk. Ctrl-C cancels every job not done.
    """
    backend = backend or Backend()
    if backend.kind == "ray":
        from lfdc.runtime.ray_backend import run_on_ray

        results, cpus, rerun = run_on_ray(
            fn,
            jobs,
            shared=shared,
            address=backend.ray_address,
            max_retries=backend.max_retries,
            cpus_per_job=backend.cpus_per_job,
            on_result=on_result,
        )
        return JobsOutcome(results, "ray", cpus, rerun, backend.ray_address)
    return _run_on_pool(fn, jobs, shared, backend, on_result)


def _run_on_pool(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    shared: tuple[Any, ...],
    backend: Backend,
    on_result: Callable[[int, R], None] | None,
) -> JobsOutcome[R]:
    workers = backend.pool_workers(len(jobs))
    results: dict[int, R] = {}
    if workers == 1:
        for i, job in enumerate(jobs):
            results[i] = fn(*shared, *job)
            if on_result is not None:
                on_result(i, results[i])
        return JobsOutcome([results[i] for i in range(len(jobs))], "pool", workers)
    import multiprocessing

    context = multiprocessing.get_context(backend.start_method) if backend.start_method else None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    try:
        futures: dict[Future[R], int] = {
            pool.submit(fn, *shared, *job): i for i, job in enumerate(jobs)
        }
        for future in as_completed(futures):
            i = futures[future]
            results[i] = future.result()
            if on_result is not None:
                on_result(i, results[i])
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)  # Ctrl-C: nothing queued starts
        raise
    pool.shutdown()
    return JobsOutcome([results[i] for i in range(len(jobs))], "pool", workers)


__all__ = [
    "RAY_ENV",
    "Backend",
    "ClusterError",
    "JobsOutcome",
    "backend_from_options",
    "connect_backend",
    "run_jobs",
]
