"""``lfdc eval --ray`` on a real local Ray cluster: the pool's results bit for bit, a lost
worker's trials rerun, Ctrl-C cancelling every task, and one clear line without Ray."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from lfdc.runtime.backend import Backend, backend_from_options, run_jobs

ROOT = Path(__file__).resolve().parents[2]
TASK = str(ROOT / "examples" / "intruder_attack.yaml")
# What may differ between two runs of the same trials: where and how long they ran.
PLACE_AND_TIME = ("wall_s", "workers", "backend", "ray_address", "retried_jobs")


def lfdc(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=300,
    )  # fmt: skip


def results(path: Path) -> dict[str, Any]:
    """An eval JSON without its places and wall times."""
    data = json.loads(path.read_text())
    for key in PLACE_AND_TIME:
        data.pop(key, None)
    data["trials"] = [{k: v for k, v in t.items() if k != "wall_s"} for t in data["trials"]]
    return data


@pytest.fixture(scope="module")
def pool_json(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """12 state-sensing trials from seed 5 on the local pool: what every cluster run matches."""
    out = tmp_path_factory.mktemp("pool") / "pool.json"
    proc = lfdc("eval", TASK, "--trials", "12", "--seed", "5", "--sensing", "state", "--json",
                str(out), "--workers", "2")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(out.read_text())["backend"] == "pool"
    return out


def test_ray_without_ray_installed_is_one_line_and_exit_1() -> None:
    code = (
        "import sys; sys.modules['ray'] = None; from lfdc.cli import main; "
        f"sys.argv = ['lfdc', 'eval', {TASK!r}, '--ray', 'auto']; main()"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "error: --ray: Ray is not installed; install it with: pip install 'lfdc[ray]'"
    ]


def test_the_pool_never_imports_ray() -> None:
    code = (
        "import sys; from lfdc.dsl.taskfile import load_task; "
        "from lfdc.runtime.evaluate import evaluate; import lfdc.cli; "
        f"r = evaluate(load_task({TASK!r}).task, trials=2, sensing='state', workers=2); "
        "assert r.success_rate == 1.0; assert 'ray' not in sys.modules, 'ray imported'"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("asked", ["address", "auto"])
def test_an_unreachable_cluster_is_one_line_and_exit_1(asked: str) -> None:
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    env = {**os.environ, "RAY_ADDRESS": address}  # what `auto` finds before the recorded one
    proc = lfdc("eval", TASK, "--trials", "2", "--ray", address if asked == "address" else "auto",
                env=env)  # fmt: skip
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach a Ray cluster" in lines[0], proc.stderr
    assert (f"--ray auto ({address})" in lines[0]) == (asked == "auto")


def test_the_environment_names_the_cluster_and_an_empty_value_means_the_pool(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("LFDC_RAY", "10.1.2.3:6379")
    assert backend_from_options(None).ray_address == "10.1.2.3:6379"
    assert backend_from_options("auto").ray_address == "auto"
    monkeypatch.setenv("LFDC_RAY", "")
    assert backend_from_options(None).kind == "pool"


def test_eval_on_a_ray_cluster_matches_the_pool_bit_for_bit(
    ray_cluster: dict[str, str], pool_json: Path, tmp_path: Path
) -> None:
    out = tmp_path / "ray.json"
    proc = lfdc("eval", TASK, "--trials", "12", "--seed", "5", "--sensing", "state", "--json",
                str(out), "--ray", ray_cluster["address"])  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert (data["backend"], data["workers"], data["retried_jobs"]) == ("ray", 2, 0)
    assert results(out) == results(pool_json)


def _cluster_job_pids(ray_pid: int) -> list[int]:
    """Worker processes of this cluster (descendants of its `ray start`) running a job."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            title = (entry / "cmdline").read_bytes().split(b"\0")[0]
            if not title.startswith(b"ray::lfdc_job"):
                continue
            pid = int(entry.name)
            while pid > 1 and pid != ray_pid:
                stat = Path(f"/proc/{pid}/stat").read_text()
                pid = int(stat.rpartition(")")[2].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if pid == ray_pid:
            found.append(int(entry.name))
    return found


def test_a_worker_killed_mid_run_has_its_trials_rerun_elsewhere(
    ray_cluster: dict[str, str], pool_json: Path, tmp_path: Path
) -> None:
    out = tmp_path / "ray.json"
    env = {**os.environ, "LFDC_RAY": ray_cluster["address"]}  # the variable instead of --ray
    run = subprocess.Popen(
        [sys.executable, "-m", "lfdc", "eval", TASK, "--trials", "12", "--seed", "5",
         "--sensing", "state", "--json", str(out)],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    killed = None
    while killed is None and run.poll() is None and time.monotonic() < deadline:
        pids = _cluster_job_pids(int(ray_cluster["ray_pid"]))
        if pids:
            os.kill(pids[0], signal.SIGKILL)
            killed = pids[0]
        time.sleep(0.05)
    stdout, stderr = run.communicate(timeout=300)
    assert killed is not None, "no worker was seen running a trial"
    assert run.returncode == 0, stderr
    data = json.loads(out.read_text())
    assert data["retried_jobs"] >= 1
    assert "rerun after a worker was lost" in stdout
    assert results(out) == results(pool_json)  # every trial, each as the pool ran it


def _shared(task: Any, sensing: str) -> tuple[Any, ...]:
    """``trial_job``'s shared arguments: 3 robots, no skills store, no faults or variants."""
    return (task, "intruder_attack", 3, None, sensing, (), False)


def test_an_interrupt_cancels_every_remote_task(ray_cluster: dict[str, str]) -> None:
    import ray

    from lfdc.dsl.taskfile import load_task
    from lfdc.runtime.evaluate import trial_job

    task = load_task(TASK).task

    def interrupt(_index: int, _result: object) -> None:
        raise KeyboardInterrupt

    try:
        with pytest.raises(KeyboardInterrupt):
            run_jobs(trial_job, [(0, i) for i in range(16)], shared=_shared(task, "camera"),
                     backend=Backend(ray_address=ray_cluster["address"]),
                     on_result=interrupt)  # fmt: skip
        # 15 camera trials of a second or more were left on 2 CPUs: only cancelling frees them.
        deadline = time.monotonic() + 5.0
        while ray.available_resources().get("CPU", 0) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert ray.available_resources().get("CPU", 0) == 2
    finally:
        ray.shutdown()


@pytest.mark.slow
def test_a_user_error_in_a_remote_job_arrives_as_itself(ray_cluster: dict[str, str]) -> None:
    import ray

    from lfdc.dsl.taskfile import load_task
    from lfdc.errors import LfdcError
    from lfdc.runtime.evaluate import trial_job

    no_family = load_task(TASK).task.model_copy(update={"family": None})
    try:
        with pytest.raises(LfdcError, match="has no 'family'") as caught:
            run_jobs(trial_job, [(0, 0)], shared=_shared(no_family, "state"),
                     backend=Backend(ray_address=ray_cluster["address"]))  # fmt: skip
        assert "Traceback" not in str(caught.value)
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def learned_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A store holding an untrained (50-step) transport@1: a real learned skill, quickly."""
    from dataclasses import replace

    from lfdc.dsl.taskfile import load_task
    from lfdc.skills_lib.learned.config import LearnConfig
    from lfdc.skills_lib.learned.learn import train
    from lfdc.skills_lib.learned.skill_folder import store_skill
    from lfdc.skills_lib.learned.spec import contact_spec, learn_entries
    from lfdc.skills_lib.store import SkillStore

    root = tmp_path_factory.mktemp("skills")
    task = load_task(ROOT / "examples" / "object_transport.yaml").task
    spec = contact_spec(task, learn_entries(task)[0])
    config = LearnConfig(
        reward="ik", vec="dummy", n_envs=1, learning_starts=10_000, max_steps=50,
        eval_scenes=1, checkpoint_every_s=3600.0, select_scenes=0,
    )  # fmt: skip
    result = train(spec, replace(config, budget_s=600.0), root / ".runs" / "t")
    store_skill(result, SkillStore(root, shipped=False), "transport", 1)
    return root


@pytest.mark.slow  # trains a skill first; the packing it checks is cheap
def test_a_learned_skill_travels_with_the_trials_not_through_the_workers_disk(
    ray_cluster: dict[str, str], learned_store: Path, tmp_path: Path
) -> None:
    import shutil

    import ray

    from lfdc.dsl.taskfile import load_task
    from lfdc.runtime.evaluate import evaluate, trial_job
    from lfdc.skills_lib.portable import pack_registry
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    task = load_task(ROOT / "examples" / "object_transport.yaml").task
    store = tmp_path / "store"
    shutil.copytree(learned_store, store)
    registry = registry_with_store(SkillStore(store, shipped=False))
    pool = evaluate(task, trials=2, seed=7, sensing="state", registry=registry, workers=1)
    packed = pack_registry(registry, ["transport@1"])
    shutil.rmtree(store)  # from here on, only the packed bytes hold the skill
    shared = (task, "object_transport", None, packed, "state", (), False)
    try:
        on_ray = run_jobs(trial_job, [(7, 0), (7, 1)], shared=shared,
                          backend=Backend(ray_address=ray_cluster["address"]))  # fmt: skip
    finally:
        ray.shutdown()

    def key(trials: list[Any]) -> list[Any]:
        return [(t.scene_seed, t.outcome, t.reason, t.sim_time_s, t.metrics) for t in trials]

    assert key(on_ray.results) == key(pool.trials)
    ran = [s for t in on_ray.results for s in t.segments if s["id"] == "s_transport"]
    assert ran and all(s["attempts"] >= 1 for s in ran), ran


def test_lfdc_travels_only_to_workers_without_this_very_copy(
    ray_cluster: dict[str, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # A cluster started from this environment imports these very files: its running
    # workers take the jobs (no runtime environment to build, no workers to start). Any
    # other copy (here: one whose digest differs) gets this process's lfdc shipped.
    import ray

    from lfdc.runtime import ray_backend

    def lfdc_file() -> str:
        import lfdc as worker_lfdc

        return str(Path(worker_lfdc.__file__).resolve())

    ray.shutdown()
    try:
        ray_backend.connect(ray_cluster["address"])
        assert "py_modules" not in ray.get_runtime_context().runtime_env
        here = Path(ray.get(ray.remote(lfdc_file).remote(), timeout=60))
        assert here.parent == ray_backend.LFDC_PACKAGE
    finally:
        ray.shutdown()
    monkeypatch.setattr(ray_backend, "package_digest", lambda root=None: "another lfdc")
    try:
        ray_backend.connect(ray_cluster["address"])
        shipped = ray.get_runtime_context().runtime_env["py_modules"]
        assert len(shipped) == 1  # this process's package, uploaded for the run's workers
    finally:
        ray.shutdown()


def test_the_package_digest_follows_every_byte(tmp_path: Path) -> None:
    from lfdc.runtime.ray_backend import package_digest

    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text("x = 1\n")
    (tmp_path / "pkg" / "__pycache__").mkdir()
    (tmp_path / "pkg" / "__pycache__" / "a.pyc").write_bytes(b"cache")
    before = package_digest(tmp_path / "pkg")
    (tmp_path / "pkg" / "__pycache__" / "a.pyc").write_bytes(b"other cache")
    assert package_digest(tmp_path / "pkg") == before  # caches aside
    (tmp_path / "pkg" / "a.py").write_text("x = 2\n")
    assert package_digest(tmp_path / "pkg") != before
