"""Speed of the executor's control loop (writes bench/results/executor.json).

Runs whole trials of the example tasks and splits the wall time into physics
(``World.step``) and everything the executor does per control tick (sensing, trigger and
edge bookkeeping, re-planning moving goals, skill updates, the watchdog). Reports the
control ticks per second the executor could sustain on its own (the rate it needs is 15 Hz
of simulated time; the margin over that is what lets ``lfdc eval`` run faster than real
time) and the real-time factor of whole trials. Best of a few seeds (the machine is shared).

Run: ``python bench/bench_executor.py``
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import write_results

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.executor import Executor
from lfdc.sim.generate import generate_scene
from lfdc.sim.world import World

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "executor.json"


def bench_case(family: str, robots: int, seeds: range) -> dict[str, object]:
    task = load_task(ROOT / "examples" / f"{family}.yaml").task
    best: dict[str, float] | None = None
    for seed in seeds:
        world = World(generate_scene(family, seed, robots))
        physics = 0.0
        step = world.step

        def timed_step(n: int = 1, _step=step) -> None:
            nonlocal physics
            t = time.perf_counter()
            _step(n)
            physics += time.perf_counter() - t

        world.step = timed_step  # type: ignore[method-assign]
        executor = Executor(task, world)
        t0 = time.perf_counter()
        result = executor.run(raise_on_failure=False)
        wall = time.perf_counter() - t0
        control = wall - physics
        row = {
            "seed": seed,
            "success": result.success,
            "sim_time_s": round(result.time_s, 2),
            "ticks": result.ticks,
            "wall_s": round(wall, 4),
            "control_ms_per_tick": round(1e3 * control / max(result.ticks, 1), 3),
            "control_ticks_per_s": round(result.ticks / max(control, 1e-9)),
            "real_time_factor": round(result.time_s / wall, 1),
        }
        if best is None or row["control_ticks_per_s"] > best["control_ticks_per_s"]:
            best = row
    assert best is not None
    return {"family": family, "robots": robots, "control_hz_needed": 15, **best}


def main() -> None:
    results = {
        "control_period_s": 4 / 60,
        "cases": [
            bench_case("intruder_attack", 3, range(3)),
            bench_case("intruder_attack", 5, range(3)),
            bench_case("leader_follower", 3, range(3)),
            bench_case("leader_follower", 4, range(3)),
        ],
    }
    write_results(OUT, results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
