"""How fast ``lfdc validate`` answers, interpreter start-up included.

Targets (issue 2): a realistic task file of up to 100 segments in under 0.5 s wall time; a
generated 5,000-segment file in under 5 s. Writes ``bench/results/validate.json``.
Run: ``python bench/bench_validate.py``.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import write_results

from lfdc.dsl import entities as ent
from lfdc.dsl import goals
from lfdc.dsl.graph import Edge, Keypoint, Segment, TaskGraph
from lfdc.dsl.taskfile import save_task

RESULTS = Path(__file__).with_name("results") / "validate.json"
SKILLS = [
    (
        "approach@1",
        lambda i: goals.ContactGoal(object=f"item_{i}", toward="zones", standoff_m=0.03),
    ),
    ("move_to_contact@1", lambda i: goals.ContactGoal(object=f"item_{i}", toward="zones")),
    ("transport@1", lambda i: goals.ZoneByAttributeGoal(object=f"item_{i}", zones="zones")),
    ("detach@1", lambda i: goals.ClearanceGoal(reference=f"item_{i}", distance_m=0.03)),
    ("retreat@1", lambda i: goals.ClearanceGoal(reference=f"item_{i}", distance_m=0.08)),
]


def sorting_task(n_segments: int, n_teams: int = 4) -> TaskGraph:
    """A colour-sorting-like task: teams each push their own objects, five skills an object."""
    n_objects = -(-n_segments // len(SKILLS))
    roles = [ent.Role(id=f"team_{t}", robots=ent.RobotCount(min=2, max=2)) for t in range(n_teams)]
    objects = [ent.ObjectEntity(id=f"item_{i}") for i in range(n_objects)]
    keypoints, segments, edges = [], [], []
    last_of_team: dict[int, str] = {}
    for i in range(n_segments):
        obj, step = divmod(i, len(SKILLS))
        team = obj % n_teams
        keypoints.append(Keypoint(id=f"k{i}", frame=10 * i, time_s=i / 3.0, type="object_robot"))
        if i == n_segments - 1:  # each segment ends at the next keypoint: none is empty
            end = Keypoint(
                id=f"k{i + 1}", frame=10 * (i + 1), time_s=(i + 1) / 3.0, type="boundary"
            )
            keypoints.append(end)
        skill, goal = SKILLS[step]
        segments.append(
            Segment(
                id=f"s{i}",
                roles=[f"team_{team}"],
                label=skill.split("@")[0],
                skill=skill,
                start=f"k{i}",
                end=f"k{i + 1}",
                goal=goal(obj),
            )
        )
        if team in last_of_team:
            edges.append(Edge(source=last_of_team[team], target=f"s{i}", at=f"k{i}"))
        last_of_team[team] = f"s{i}"
    transport = [s.id for s in segments if s.skill == "transport@1"]
    return TaskGraph.model_validate(
        {
            "task": f"sorting_{n_segments}",
            "entities": ent.Entities(
                roles=roles, objects=objects, zones=[ent.ZoneEntity(id="zones")]
            ),
            "keypoints": keypoints,
            "segments": segments,
            "edges": edges,
            "learn": [{"skill": "transport@1", "segments": transport}],
        }
    )


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def time_validate(path: Path, repeats: int, expect_exit: int = 0) -> dict[str, float]:
    """Wall time (the target's measure) and CPU time (what a loaded machine does not inflate)."""
    times, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), _children_cpu_s()
        proc = subprocess.run(
            [sys.executable, "-m", "lfdc", "validate", str(path)], capture_output=True, text=True
        )
        times.append(time.perf_counter() - start)
        cpu.append(_children_cpu_s() - start_cpu)
        if proc.returncode != expect_exit:
            raise SystemExit(
                f"validate exited {proc.returncode} on {path} (expected {expect_exit}):\n"
                f"{proc.stdout}{proc.stderr}"
            )
    return {
        "median_s": statistics.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "median_cpu_s": statistics.median(cpu),
        "runs": repeats,
    }


def main() -> None:
    results: dict[str, object] = {
        "load_average_before": [round(x, 2) for x in os.getloadavg()],
    }
    with tempfile.TemporaryDirectory() as tmp:
        for n, target, repeats in ((100, 0.5, 9), (5000, 5.0, 3)):
            path = save_task(sorting_task(n), Path(tmp) / f"task_{n}.yaml")
            timing = time_validate(path, repeats)
            timing.update(
                target_s=target,
                passed=timing["median_s"] < target,
                file_kib=path.stat().st_size / 1024,
            )
            results[f"segments_{n}"] = timing
            print(
                f"{n:>5} segments: median {timing['median_s']:.3f} s wall, "
                f"{timing['median_cpu_s']:.3f} s CPU (target < {target} s)"
            )
        # Issue 22: each reading limit a located error in well under a second; the same
        # run's 100-segment file is the baseline (both include the process start).
        import random

        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.fuzz.task_cases import YAML_BOMBS

        bombs = {}
        for name, make in sorted(YAML_BOMBS.items()):
            body = make(random.Random(2026))
            path = Path(tmp) / f"bomb_{name}.yaml"
            path.write_bytes(body if isinstance(body, bytes) else body.encode())
            bombs[name] = time_validate(path, 5, expect_exit=1)
            print(f"bomb {name}: refused, median {bombs[name]['median_s']:.3f} s wall")
        results["yaml_bombs_refused"] = bombs
    results["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    write_results(RESULTS, results)
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
