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

    # This run's base folder: xdist workers each have a folder in it; a run without xdist
    # has only its own (whose parent, shared by every run, would keep stale demos).
    base = tmp_path_factory.getbasetemp()
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "demo_cache"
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
    temp folder), started once per test process; yields ``{"address", "ray_pid"}``."""
    from lfdc.runtime.local_cluster import local_ray_cluster

    with local_ray_cluster(cpus=2) as cluster:
        yield {"address": cluster.address, "ray_pid": str(cluster.pid)}
