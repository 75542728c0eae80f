"""``lfdc learn --seeds``: one training run per seed as backend jobs, each stored under its
own version, the task file pointed at the best one (comments kept)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.backend import Backend
from lfdc.skills_lib.learned.learn_seeds import learn_seeds
from lfdc.skills_lib.store import SkillStore

ROOT = Path(__file__).resolve().parents[2]
# Enough to exercise every part of a run (buffer, gradient steps, eval, storing), not to learn.
TINY = {"vec": "dummy", "n_envs": 1, "max_steps": 80, "learning_starts": 40, "batch_size": 32,
        "eval_scenes": 1, "select_scenes": 0}  # fmt: skip


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from lfdc.sim.demonstrators.record import record_demo

    folder = tmp_path_factory.mktemp("demos")
    record_demo("object_transport", 700_000, None, folder / "object_transport_700000.mp4")
    return folder


def _learn(backend: Backend, demos: Path, tmp_path: Path) -> tuple[list, Path, Path]:
    task_file = tmp_path / "task.yaml"
    shutil.copyfile(ROOT / "examples" / "object_transport.yaml", task_file)
    root = tmp_path / "skills"
    records, rerun = learn_seeds(
        task_file, demos, SkillStore(root, shipped=False), seeds=[0, 1], backend=backend,
        reward="ik", overrides=TINY,
    )  # fmt: skip
    assert rerun == 0
    return records, task_file, root


def test_every_seed_is_stored_and_the_task_names_the_best(demos: Path, tmp_path: Path) -> None:
    records, task_file, root = _learn(Backend(workers=1), demos, tmp_path)
    assert [(r.seed, r.asked, r.ref) for r in records] == [
        (0, "transport@1", "transport@1"),
        (1, "transport@1", "transport@2"),
    ]
    assert all((root / r.ref).is_dir() and r.metrics["env_steps"] == 80 for r in records)
    best = max(records, key=lambda r: r.success_rate)
    text = task_file.read_text()
    assert load_task(task_file).task.learn[0].skill == best.ref
    assert "# the new contact skill: push the box together into the zone" in text


@pytest.mark.slow  # two SAC runs on the cluster
def test_seeds_learn_on_a_ray_cluster_from_the_demos_bytes(
    ray_cluster: dict[str, str], demos: Path, tmp_path: Path
) -> None:
    import ray

    try:
        records, _task, root = _learn(Backend(ray_address=ray_cluster["address"]), demos, tmp_path)
    finally:
        ray.shutdown()
    assert [r.ref for r in records] == ["transport@1", "transport@2"]
    assert SkillStore(root, shipped=False).refs() == ["transport@1", "transport@2"]


def test_bad_seeds_are_one_line_and_exit_1(demos: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "learn", str(ROOT / "examples" / "object_transport.yaml"),
         "--demos", str(demos), "--seeds", "0,x"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == ["error: --seeds 0,x: write seeds like 0,1,2"]
