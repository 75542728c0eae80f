"""Test-wide settings: property tests draw the same examples on every run (a seed, as
everything else here), unless HYPOTHESIS_PROFILE=explore asks for fresh ones."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def demo_video(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """``demo_video(task, seed, robots=None, effects=None) -> Path``: a recorded demo (mp4 +
    truth), recorded once per test run and shared by every test (and xdist worker) that
    asks for the same one. Read it, never change it: copy it to edit it."""
    from filelock import FileLock

    from lfdc.sim.demonstrators.record import record_demo

    root = tmp_path_factory.getbasetemp().parent / "demo_cache"  # shared by the workers
    root.mkdir(exist_ok=True)

    def get(task: str, seed: int, robots: int | None = None, effects: Any = None) -> Path:
        key = f"{task}-{seed}-{robots}"
        if effects is not None:
            key += "-" + hashlib.sha256(effects.model_dump_json().encode()).hexdigest()[:12]
        video = root / key / f"{task}.mp4"
        with FileLock(str(root / f"{key}.lock")):
            if not video.exists():
                record_demo(task, seed, robots, video, effects=effects)
        return video

    return get


@pytest.fixture(scope="session")
def ray_cluster() -> Iterator[dict[str, str]]:
    """A real local Ray cluster (``ray start --head`` on 127.0.0.1, 2 CPUs, its own token and
    temp folder), started once per test process; yields ``{"address", "ray_pid"}`` and leaves
    the variables its drivers need (the token, loopback only) in ``os.environ``."""
    import secrets
    import shutil
    import signal
    import socket
    import subprocess
    import sys
    import tempfile
    import time

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # Ray turns 127.0.0.1 into the machine's routable address unless clusters are off.
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(16)
    temp = tempfile.mkdtemp(prefix="lfdc-ray-")  # short: Ray's socket paths must fit 107 chars
    log = open(Path(temp) / "head.log", "w+b")  # noqa: SIM115 (closed at teardown)
    ray_exe = str(Path(sys.executable).parent / "ray")
    head = subprocess.Popen(
        [ray_exe, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
         "--num-cpus", "2", "--temp-dir", temp, "--include-dashboard=false",
         "--disable-usage-stats", "--block"],
        stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while b"Ray runtime started" not in Path(log.name).read_bytes():
        if head.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"ray start failed:\n{Path(log.name).read_text()[-2000:]}")
        time.sleep(0.2)
    try:
        yield {"address": f"127.0.0.1:{port}", "ray_pid": str(head.pid)}
    finally:
        os.killpg(head.pid, signal.SIGTERM)  # `ray start --block` stops what it started
        try:
            head.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
        log.close()
        shutil.rmtree(temp, ignore_errors=True)
