"""The throwaway local Ray cluster of the tests and benchmarks stops with all it started."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest

# Not imported here: Ray reads its settings on import, before the session cluster sets them.
pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="no Ray")

# In a process of its own: the cluster sets this process's Ray token and a driver connected
# here would be one of the session cluster's.
STARTS_AND_STOPS = """
import logging
from lfdc.runtime.local_cluster import local_ray_cluster
with local_ray_cluster(cpus=1) as cluster:
    import ray
    ray.init(address=cluster.address, logging_level=logging.ERROR, log_to_driver=False)
    assert ray.get(ray.remote(lambda: 41 + 1).remote()) == 42
    print(cluster.pid)
"""


def test_the_cluster_stops_with_every_process_it_started() -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    proc = subprocess.run(
        [sys.executable, "-c", STARTS_AND_STOPS], capture_output=True, text=True, timeout=120,
        env=env,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    group = proc.stdout.split()[-1]  # `ray start` leads its own process group
    left = subprocess.run(["pgrep", "-g", group], capture_output=True, text=True)
    assert left.stdout.split() == []
