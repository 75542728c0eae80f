"""A throwaway Ray cluster on this machine's loopback, for tests and benchmarks.

It is a real ``ray start --head`` (GCS, raylet, worker processes) with its own temporary
folder and its own token, listening on 127.0.0.1 only, stopped with everything it started.
Users start theirs with ``ray start`` (README); this is what lets the suite do the same.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from lfdc.errors import ClusterError

# Seconds `ray start` may take on a loaded 2-core machine before it counts as failed.
START_TIMEOUT_S = 120.0
# Seconds `ray start --block` gets to stop what it started before it is killed.
STOP_TIMEOUT_S = 10.0
STARTED = b"Ray runtime started"


@dataclass(frozen=True)
class LocalCluster:
    """A running local cluster: its address and the pid of its ``ray start``."""

    address: str
    pid: int


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def local_ray_cluster(cpus: int = 2) -> Iterator[LocalCluster]:
    """Start a head node with ``cpus`` CPUs; this process's environment gets the token and
    the loopback-only setting its drivers (and their subprocesses) need."""
    # Ray turns 127.0.0.1 into the machine's routable address unless clusters are off.
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(16)
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="lfdc-ray-")  # short: Ray's socket paths must fit 107 bytes
    log_path = Path(temp) / "head.log"
    ray_exe = str(Path(sys.executable).parent / "ray")
    with open(log_path, "wb") as log:
        head = subprocess.Popen(
            [ray_exe, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
             "--num-cpus", str(cpus), "--temp-dir", temp, "--include-dashboard=false",
             "--disable-usage-stats", "--block"],
            stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while STARTED not in log_path.read_bytes():
            if head.poll() is not None or time.monotonic() > deadline:
                tail = log_path.read_text(errors="replace")[-2000:]
                raise ClusterError(f"ray start failed:\n{tail}")
            time.sleep(0.2)
        yield LocalCluster(f"127.0.0.1:{port}", head.pid)
    finally:
        # `ray start --block` stops what it started, in its order, in about 2 s; a SIGTERM to
        # its whole group at once left it waiting for STOP_TIMEOUT_S every time.
        head.terminate()
        try:
            head.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()
        with contextlib.suppress(ProcessLookupError):  # whatever it left behind
            os.killpg(head.pid, signal.SIGKILL)
        shutil.rmtree(temp, ignore_errors=True)


__all__ = ["LocalCluster", "local_ray_cluster"]
