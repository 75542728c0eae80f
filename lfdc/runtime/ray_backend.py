""":func:`lfdc.runtime.backend.run_jobs` on a Ray cluster (the optional ``lfdc[ray]`` extra).

Each job is one Ray task. The arguments every job shares go into the object store once
(``ray.put``), and this process's own ``lfdc`` package travels with the run
(``runtime_env`` ``py_modules``) unless the workers already import a byte-identical copy, so
a node runs the very code that made the pool's results and needs no copy of the task files
or skills. A task whose worker dies is rerun elsewhere
(``max_retries``), and each result carries its attempt number, so the results say how many
were rerun. Ctrl-C (or any error) cancels every task not yet done.
"""

from __future__ import annotations

import logging
import os
import socket
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import lfdc
from lfdc.errors import ClusterError, LfdcError
from lfdc.files import tree_sha256

R = TypeVar("R")
LFDC_PACKAGE = Path(lfdc.__file__).resolve().parent
INSTALL_HINT = "install it with: pip install 'lfdc[ray]'"
# Seconds to wait for a cluster's port to answer before saying it cannot be reached (Ray's
# own connect retries for minutes).
REACH_TIMEOUT_S = 5.0
# Seconds between progress checks while no job has finished (keeps Ctrl-C responsive).
WAIT_S = 0.5
# Seconds a worker may take to say which lfdc it imports before lfdc is shipped instead.
PROBE_TIMEOUT_S = 20.0


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ClusterError(f"--ray: Ray is not installed; {INSTALL_HINT}") from None
    return ray


def connect(address: str) -> Any:
    """The ``ray`` module, connected to the cluster at ``address`` (``auto``: the one this
    machine's ``ray start`` made); a second call in one process reuses the connection.

    This process's ``lfdc`` travels with the run (``py_modules``) unless the cluster's
    workers already import this very copy (the same files, byte for byte: a cluster started
    from this environment): then the workers the cluster has started already take the
    jobs, with no new runtime environment to build and no new workers to start.
    """
    ray = _ray()
    if ray.is_initialized():
        return ray
    asked, address = address, _resolve(address)
    _check_reachable(address, asked if asked == address else f"{asked} ({address})")
    _init(ray, address, runtime_env=None)
    if not _workers_have_this_lfdc(ray):
        ray.shutdown()
        _init(
            ray,
            address,
            runtime_env={"py_modules": [str(LFDC_PACKAGE)], "excludes": ["__pycache__"]},
        )
    return ray


def _init(ray: Any, address: str, runtime_env: dict[str, Any] | None) -> None:
    try:
        ray.init(
            address=address,
            runtime_env=runtime_env,
            logging_level=logging.ERROR,
            log_to_driver=False,
        )
    except (ConnectionError, ValueError, RuntimeError, TimeoutError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ClusterError(f"--ray {address}: cannot reach a Ray cluster: {first}") from None


def package_digest(root: Path = LFDC_PACKAGE) -> str:
    """sha256 over every file of the ``lfdc`` package at ``root`` (paths and bytes, caches
    aside): what says two copies run the same code."""
    return tree_sha256(root, skip_dirs=("__pycache__",))


def _worker_digest() -> str | None:
    """On a worker: the digest of the ``lfdc`` it imports, or None without one."""
    try:
        import lfdc as worker_lfdc
    except ImportError:
        return None
    return package_digest(Path(worker_lfdc.__file__).resolve().parent)


def _workers_have_this_lfdc(ray: Any) -> bool:
    """Whether a worker of the cluster (no runtime environment) imports this very lfdc."""
    try:
        theirs = ray.get(ray.remote(_worker_digest).remote(), timeout=PROBE_TIMEOUT_S)
    except Exception:  # no worker in time, or one that cannot run the probe: ship lfdc
        return False
    return bool(theirs) and theirs == package_digest()


def _resolve(address: str) -> str:
    """``auto``: ``$RAY_ADDRESS``, else the cluster this machine's ``ray start`` recorded
    (``/tmp/ray/ray_current_cluster``, which outlives a stopped cluster: hence the check)."""
    if address != "auto":
        return address
    recorded = Path(tempfile.gettempdir()) / "ray" / "ray_current_cluster"
    found = os.environ.get("RAY_ADDRESS") or (
        recorded.read_text().strip() if recorded.is_file() else ""
    )
    if not found:
        raise ClusterError("--ray auto: no Ray cluster started on this machine (ray start --head)")
    return found


def _check_reachable(address: str, label: str | None = None) -> None:
    label = label or address
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise ClusterError(f"--ray {label}: not auto or host:port")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=REACH_TIMEOUT_S).close()
    except OSError as exc:
        raise ClusterError(
            f"--ray {label}: cannot reach a Ray cluster there ({exc.strerror or exc}); "
            "start one with `ray start --head`"
        ) from None


def _attempt() -> int:
    """This task's attempt (0: first run; more: a rerun after its worker was lost)."""
    import ray

    # Ray keeps the count per task; the public runtime context does not expose it (2.61).
    return int(ray._private.worker.global_worker.core_worker.get_current_task_attempt_number())


def lfdc_job(fn: Callable[..., R], shared: tuple[Any, ...], job: tuple[Any, ...]) -> tuple[int, R]:
    return _attempt(), fn(*shared, *job)


def run_on_ray(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    *,
    shared: tuple[Any, ...],
    address: str,
    max_retries: int,
    cpus_per_job: float,
    on_result: Callable[[int, R], None] | None,
) -> tuple[list[R], int, int]:
    """Every job as a Ray task on the cluster at ``address``: the results in job order, the
    cluster's CPUs and how many jobs were rerun."""
    ray = connect(address)
    cpus = int(ray.cluster_resources().get("CPU", 0))
    task = ray.remote(lfdc_job).options(
        num_cpus=cpus_per_job, max_retries=max_retries, retry_exceptions=False
    )
    shared_ref = ray.put(shared)
    refs: list[Any] = []
    results: dict[int, R] = {}
    rerun = 0
    try:
        refs.extend(task.remote(fn, shared_ref, job) for job in jobs)
        index = {ref: i for i, ref in enumerate(refs)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1, timeout=WAIT_S)
            for ref in done:
                attempt, results[index[ref]] = _get(ray, ref, max_retries)
                rerun += attempt > 0
                if on_result is not None:
                    on_result(index[ref], results[index[ref]])
    except BaseException:
        for i, ref in enumerate(refs):
            if i not in results:
                ray.cancel(ref, force=True)  # Ctrl-C or a failed job: no task keeps running
        raise
    return [results[i] for i in range(len(jobs))], cpus, rerun


def _get(ray: Any, ref: Any, max_retries: int) -> Any:
    """A task's result; its own error as raised in the job, a lost one as one line."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as exc:
        cause = exc.cause
        if isinstance(cause, LfdcError):
            raise cause from None
        raise
    except ray.exceptions.RayError as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ClusterError(
            f"a job was lost {max_retries + 1} times on the cluster: {first}"
        ) from None


__all__ = ["connect", "run_on_ray"]
