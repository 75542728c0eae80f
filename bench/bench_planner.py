"""Planner and PD-skill timings: ``python bench/bench_planner.py`` -> bench/results/planner.json.

Ring solves for 3, 5 and 10 robots (target: under 50 ms for 5), line re-solves behind a
moving leader (plain and pushed off a table edge), contact and approach-path planning, and
the PD control-loop rate for 5 robots (skill ``update`` alone, and with a kinematic step).
Medians over repeated solves with random robot starts; the first ring solve also builds the
Ipopt problem and is reported apart.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import casadi
import numpy as np
from machine import write_results

from lfdc.errors import PlanError
from lfdc.runtime.planner import (
    Disc,
    LinePlanner,
    Obstacle,
    RingPlanner,
    box,
    plan_approach_path,
    plan_push_contacts,
    plan_rotate_contacts,
)
from lfdc.skills_lib.base import Observation, SkillTarget
from lfdc.skills_lib.drive import DriveLimits, unicycle_step
from lfdc.skills_lib.pd import Approach

TABLE = (0.80, 0.60)
RESULTS = Path(__file__).resolve().parent / "results" / "planner.json"


def ms(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e3
    return {
        "median_ms": round(float(np.median(a)), 3),
        "p90_ms": round(float(np.percentile(a, 90)), 3),
        "max_ms": round(float(a.max()), 3),
        "n": len(a),
    }


def bench_rings(rng: np.random.Generator, repeats: int) -> dict[str, object]:
    out: dict[str, object] = {}
    target = np.array([0.4, 0.3])
    intruder = [Obstacle((0.4, 0.3, 0.0), Disc(0.025), "intruder")]
    for n, radius in ((3, 0.12), (5, 0.12), (10, 0.15)):
        planner = RingPlanner(n)
        t0 = time.perf_counter()
        planner.solve(target, radius, rng.uniform(0.05, 0.55, (n, 2)), TABLE, intruder)
        first = time.perf_counter() - t0
        times, refined = [], 0
        for _ in range(repeats):
            robots = rng.uniform([0.03, 0.03], [0.77, 0.57], (n, 2))
            plan = planner.solve(target, radius, robots, TABLE, intruder)
            times.append(plan.solve_time_s)
            refined += plan.refined
        out[f"ring_{n}"] = {
            "radius_m": radius,
            "first_solve_with_build_ms": round(first * 1e3, 3),
            **ms(times),
            "ipopt_refined_fraction": refined / repeats,
        }
    planner = RingPlanner(20)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        try:
            planner.solve(target, 0.12, rng.uniform(0.05, 0.55, (20, 2)), TABLE, segment_id="b")
        except PlanError:
            times.append(time.perf_counter() - t0)
    out["ring_infeasible_refusal"] = {"case": "20 robots at r=0.12 m", **ms(times)}
    return out


def bench_lines(repeats: int) -> dict[str, object]:
    t = np.linspace(0.0, 2.0 * math.pi, 600)
    track = np.stack([0.4 + 0.3 * np.cos(t), 0.3 + 0.24 * np.sin(t)], axis=1)
    out: dict[str, object] = {}
    for n in (3, 5):
        planner = LinePlanner(n)
        plain, refined = [], []
        for k in range(20, 600, max(1, 580 // repeats)):
            d = track[k] - track[k - 1]
            leader = np.array([*track[k], math.atan2(d[1], d[0])])
            plan = planner.solve(leader, track[: k + 1], 0.08, TABLE)
            (refined if plan.refined else plain).append(plan.solve_time_s)
        # Leader hugging the left edge heading right, no track: Ipopt must move the slots.
        edge = []
        for k in range(repeats):
            leader = np.array([0.06, 0.15 + 0.3 * k / repeats, 0.0])
            edge.append(planner.solve(leader, None, 0.08, TABLE).solve_time_s)
        out[f"line_{n}"] = {
            "moving_leader_plain": ms(plain) if plain else None,
            "moving_leader_refined": ms(refined) if refined else None,
            "edge_refined": ms(edge),
        }
    return out


def bench_contacts_and_paths(repeats: int) -> dict[str, object]:
    block = Obstacle((0.4, 0.3, 0.3), box(0.06, 0.06), "box")
    can = Obstacle((0.55, 0.38, 0.0), Disc(0.02), "can")
    push, rotate, path = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        contact = plan_push_contacts(
            np.array(block.pose), block.footprint, 2, goal_xy=np.array([0.7, 0.3])
        )
        push.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plan_rotate_contacts(np.array(block.pose), block.footprint)
        rotate.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plan_approach_path(np.array([0.7, 0.3, math.pi]), contact.precontact_xy[0], [block, can])
        path.append(time.perf_counter() - t0)
    return {
        "push_contacts_2": ms(push),
        "rotate_contacts_2": ms(rotate),
        "approach_path_around_2_obstacles": ms(path),
    }


def bench_pd_loop(seconds: float = 2.0) -> dict[str, object]:
    limits = DriveLimits()
    rng = np.random.default_rng(1)
    n = 5
    ids = list(range(n))
    goals = rng.uniform(0.1, 0.7, (n, 2))

    def fresh() -> tuple[Approach, np.ndarray]:
        skill = Approach()
        skill.setup(limits=limits, stall_time_s=1e9)
        targets = {i: SkillTarget(goals[i], heading=0.0, tolerance_m=1e-9) for i in ids}
        skill.initialise(ids, targets)
        poses = np.column_stack(
            [rng.uniform(0.05, 0.75, n), rng.uniform(0.05, 0.55, n), rng.uniform(-3, 3, n)]
        )
        return skill, poses

    rates = {}
    for with_step in (False, True):
        skill, poses = fresh()
        ticks, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            obs = Observation(ticks / 60.0, {i: poses[i] for i in ids}, {})
            _, commands = skill.update(obs)
            if with_step:
                wheels = np.array([commands[i] for i in ids])
                poses = unicycle_step(poses, wheels, 1.0 / 60.0, limits)
            ticks += 1
        key = "update_plus_kinematic_step" if with_step else "update_only"
        rates[key] = round(ticks / (time.perf_counter() - t0), 1)
    return {"robots": n, "skill": "approach", "ticks_per_s": rates}


def main() -> None:
    rng = np.random.default_rng(0)
    repeats = 50
    results = {
        "ring": bench_rings(rng, repeats),
        "line": bench_lines(repeats),
        "contacts_and_paths": bench_contacts_and_paths(repeats),
        "pd_control_loop": bench_pd_loop(),
    }
    write_results(RESULTS, results, casadi=casadi.__version__, numpy=np.__version__)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
