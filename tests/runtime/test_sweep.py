"""``lfdc sweep``: a grid of edited task files (comments kept), each checked and evaluated on
the same scenes, gathered into one JSON, table and plot; bad paths and values are located."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.evaluate import evaluate

ROOT = Path(__file__).resolve().parents[2]
TASK = str(ROOT / "examples" / "intruder_attack.yaml")
RADIUS = "segments.s_encircle.goal.radius_m"


def lfdc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args], capture_output=True, text=True, cwd=ROOT,
        timeout=300,
    )  # fmt: skip


def without_times(points: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [
        {**p, "trials": [{k: v for k, v in t.items() if k != "wall_s"} for t in p["trials"]]}
        for p in points
    ]


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "out"
    proc = lfdc("sweep", TASK, "--set", f"{RADIUS}=0.10,0.18", "--robots", "3,5", "--trials",
                "2", "--seed", "3", "--sensing", "state", "--workers", "2", "-o", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "radius_m" in proc.stdout and "4 task files" in proc.stdout
    return out


def test_every_point_is_an_edited_task_file_run_on_the_same_scenes(pool_sweep: Path) -> None:
    data = json.loads((pool_sweep / "sweep.json").read_text())
    grid = [(p["values"][RADIUS], p["robots"]) for p in data["points"]]
    assert grid == [(0.10, 3), (0.10, 5), (0.18, 3), (0.18, 5)]
    assert data["axes"] == {RADIUS: [0.10, 0.18], "robots": [3, 5]}
    for point in data["points"]:
        assert [t["scene_seed"] for t in point["trials"]] == [3, 4]
        edited = (pool_sweep / point["task_file"]).read_text()
        assert "# every encircler drives to its slot on a ring of 12 cm" in edited  # kept
        assert f"radius_m: {point['values'][RADIUS]}" in edited
    assert (pool_sweep / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_point_gives_what_lfdc_eval_gives_for_its_task_file(pool_sweep: Path) -> None:
    data = json.loads((pool_sweep / "sweep.json").read_text())
    point = data["points"][3]
    task = load_task(pool_sweep / point["task_file"]).task
    alone = evaluate(task, trials=2, seed=3, robots=5, sensing="state", workers=1)
    as_written = json.loads(json.dumps([t.to_json() for t in alone.trials]))
    assert without_times([{"trials": as_written}]) == without_times([{"trials": point["trials"]}])


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "segments.s_encirle.goal.radius_m=0.1",
            "--set segments.s_encirle.goal.radius_m: no item 's_encirle' in segments"
            " (did you mean 's_encircle'?)",
        ),
        (f"{RADIUS}=0.1,-0.2", ":46:7: segments[0].goal.radius_m: Input should be greater than 0"),
        ("segments.s_encircle.goal.radius_mm=0.1", "unknown key 'radius_mm'"),
        ("segments.s_encircle.goal.radius_m", "write PATH=VALUE[,VALUE...]"),
    ],
    ids=["path-typo", "bad-value", "unknown-field", "no-values"],
)
def test_a_bad_path_or_value_is_one_located_error_and_writes_nothing(
    setting: str, message: str, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    proc = lfdc("sweep", TASK, "--set", setting, "--trials", "1", "-o", str(out))
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()


@pytest.mark.slow  # the backend's equality is checked in the fast set by test_ray_backend
def test_a_sweep_on_a_ray_cluster_matches_the_pool(
    ray_cluster: dict[str, str], pool_sweep: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    proc = lfdc("sweep", TASK, "--set", f"{RADIUS}=0.10,0.18", "--robots", "3,5", "--trials",
                "2", "--seed", "3", "--sensing", "state", "--ray", ray_cluster["address"],
                "-o", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    ray_data = json.loads((out / "sweep.json").read_text())
    pool_data = json.loads((pool_sweep / "sweep.json").read_text())
    assert ray_data["backend"] == "ray"
    assert without_times(ray_data["points"]) == without_times(pool_data["points"])
