"""``lfdc bench perf``: how fast each stage runs, each figure a median of several runs.

Compile speed against the demo's real time, simulator steps per second for 2-10 robots,
the ring planner's solve time, SAC env steps per second. Figures other branches own
(sensing cost per tick, minutes to the target success rate) are listed as not measured yet,
with the reason, so the file always has every line the issue asks for.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lfdc.bench_paper.provenance import provenance

PERF_FORMAT = "lfdc-bench-perf/1"
ROBOT_COUNTS: tuple[int, ...] = (2, 4, 6, 8, 10)
# Physics steps per timed run: 10 s of simulated time at 60 Hz.
SIM_STEPS = 600
# Ring solves per robot count (median over them).
PLANNER_SOLVES = 20
# SAC: env steps per timed run; the first LEARNING_STARTS are random actions without updates.
SAC_STEPS = 800
SAC_LEARNING_STARTS = 200
TABLE_M = (0.80, 0.60)
RING_RADIUS_M = 0.12


def _median(fn: Callable[[], float], runs: int) -> dict[str, Any]:
    values = [fn() for _ in range(runs)]
    return {"median": round(statistics.median(values), 3), "runs": [round(v, 3) for v in values]}


def compile_speed(runs: int) -> dict[str, Any]:
    """``lfdc compile`` on a recorded 3-robot intruder-attack demo: frames/s and x real time."""
    import cv2

    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_demo

    with tempfile.TemporaryDirectory(prefix="lfdc_perf_") as tmp:
        video = record_demo("intruder_attack", 1, 3, Path(tmp) / "demo.mp4")
        cap = cv2.VideoCapture(str(video))
        frames, fps = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), cap.get(cv2.CAP_PROP_FPS)
        cap.release()

        def once() -> float:
            t0 = time.perf_counter()
            compile_video(video)
            return time.perf_counter() - t0

        wall = _median(once, runs)
    return {
        "video_frames": frames,
        "video_s": round(frames / fps, 2),
        "compile_wall_s": wall,
        "frames_per_s": round(frames / wall["median"], 1),
        "times_real_time": round(frames / fps / wall["median"], 2),
    }


def sim_speed(runs: int) -> dict[str, Any]:
    """Physics steps per second with every robot driving, for 2-10 robots."""
    import numpy as np

    from lfdc.sim.generate import generate_scene
    from lfdc.sim.world import World

    out = {}
    for n in ROBOT_COUNTS:

        def once(n: int = n) -> float:
            world = World(generate_scene("intruder_attack", 0, n))
            world.set_wheel_speeds(np.full((n, 2), 0.05))
            t0 = time.perf_counter()
            world.step(SIM_STEPS)
            return SIM_STEPS / (time.perf_counter() - t0)

        out[f"robots_{n}"] = _median(once, runs)
    return {"unit": "steps/s", "dt_s": 1 / 60, **out}


def planner_speed(runs: int) -> dict[str, Any]:
    """The ring planner's solve time (solver built once), median over random starts."""
    import numpy as np

    from lfdc.runtime.planner import RingPlanner

    rng = np.random.default_rng(0)
    target = np.array([0.4, 0.3])
    out = {}
    for n in (3, 5, 10):
        planner = RingPlanner(n)
        planner.solve(target, RING_RADIUS_M, rng.uniform(0.05, 0.55, (n, 2)), TABLE_M)

        def once(n: int = n, planner: RingPlanner = planner) -> float:
            times = []
            for _ in range(PLANNER_SOLVES):
                start = rng.uniform([0.03, 0.03], [0.77, 0.57], (n, 2))
                times.append(planner.solve(target, RING_RADIUS_M, start, TABLE_M).solve_time_s)
            return 1e3 * statistics.median(times)

        out[f"ring_{n}_ms"] = _median(once, runs)
    return out


def sac_speed(runs: int) -> dict[str, Any]:
    """SB3 SAC env steps per second on the 3-robot intruder baseline, updates included."""
    from lfdc.runtime.baseline.train import TrainConfig, train_baseline

    with tempfile.TemporaryDirectory(prefix="lfdc_perf_") as tmp:

        def once() -> float:
            cfg = TrainConfig("intruder_attack", 3, SAC_STEPS, learning_starts=SAC_LEARNING_STARTS)
            manifest = train_baseline(cfg, Path(tmp) / "m.zip")
            return manifest.env_steps / manifest.train_wall_s

        rate = _median(once, runs)
    return {
        "unit": "env steps/s",
        "steps": SAC_STEPS,
        "learning_starts": SAC_LEARNING_STARTS,
        **rate,
    }


def run_perf(runs: int = 3, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Every speed figure, in one document for ``bench/results/perf.json``."""
    results: dict[str, Any] = {"format": PERF_FORMAT, **provenance(), "runs_per_figure": runs}
    for name, fn in (
        ("compile", compile_speed),
        ("simulator", sim_speed),
        ("ring_planner", planner_speed),
        ("sac", sac_speed),
    ):
        t0 = time.perf_counter()
        results[name] = fn(runs)
        log(f"{name}: done in {time.perf_counter() - t0:.1f} s")
    results["sensing_cost_per_tick"] = {
        "status": "not measured yet",
        "reason": "camera sensing in the runtime (lfdc eval --sensing) is on another branch",
    }
    results["minutes_to_target_success"] = {
        "status": "not measured yet",
        "reason": "contact-skill learning (lfdc learn) is on another branch",
    }
    return results
