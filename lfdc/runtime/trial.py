"""One trial: scene -> world -> executor -> verdict.

A trial succeeds when the executor finished every segment *and* the paper's success check
(its family's check, :mod:`lfdc.sim.families`) passes on what was recorded; either alone can be fooled (a
skill that stops near but not on a ring, a check that passes by accident mid-run).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

import numpy as np

from lfdc.dsl.graph import TaskGraph
from lfdc.errors import LfdcError
from lfdc.runtime.camera_sensing import SensingKind, make_sensor
from lfdc.runtime.executor import ExecutionResult, Executor, ExecutorConfig
from lfdc.sim.families import FAMILIES, TaskFamily
from lfdc.sim.faults import with_faults
from lfdc.sim.scene import FaultKind, Scene
from lfdc.sim.success import RING_HOLD_S, Verdict
from lfdc.sim.world import World
from lfdc.skills_lib.registry import SkillRegistry

Outcome = Literal["success", "failure", "error"]
# After the executor ends, the world runs on (wheels stopped) this long and is recorded:
# a check that asks for a goal held for a while (the ring) sees whether it still holds.
JUDGE_AFTER_S = RING_HOLD_S


@dataclass(frozen=True)
class TrialResult:
    """One trial's record, as it goes into ``lfdc eval``'s JSON."""

    index: int
    scene_seed: int
    robots: int
    outcome: Outcome
    reason: str
    sim_time_s: float
    wall_s: float
    metrics: dict[str, float] = field(default_factory=dict)
    segments: list[dict[str, Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def task_family(task: TaskGraph) -> TaskFamily:
    """The task's scene family; a task file without ``family`` cannot be evaluated."""
    if task.family is None:
        raise LfdcError(
            f"task '{task.task}' has no 'family': add e.g. 'family: intruder_attack' to the file"
        )
    return FAMILIES.get(task.family)


def judge_params(task: TaskGraph, result: ExecutionResult) -> dict[str, Any]:
    """The task file's numbers its family's success check reads (``check_params``: a ring's
    radius, a line's spacing), and which robots it judges: those of the segments with
    those goals."""
    wanted = task_family(task).check_params
    params: dict[str, Any] = {}
    rows: list[int] = []
    index = {r: i for i, r in enumerate(result.rollout.robot_ids)}
    for seg in task.segments:
        fields = wanted.get(seg.goal.type)
        if fields is None:
            continue
        for param, field_name in fields.items():
            value = getattr(seg.goal, field_name, None)
            if value is not None:
                params[param] = value
        rows += [index[r] for r in result.binding.robots_of(seg.roles) if index[r] not in rows]
    if rows:
        params["robot_rows"] = sorted(rows)
    return params


def run_trial(
    task: TaskGraph,
    scene: Scene,
    *,
    index: int = 0,
    config: ExecutorConfig | None = None,
    on_tick: Callable[[Executor], None] | None = None,
    on_step: Callable[[World], None] | None = None,
    registry: SkillRegistry | None = None,
    sensing: SensingKind = "camera",
    faults: tuple[FaultKind, ...] = (),
) -> TrialResult:
    """Run ``task`` once on ``scene`` and judge it; never raises for a failed run.

    ``registry`` holds the skills it may run (default: the apriori skills only; a stored
    learned skill comes from :func:`~lfdc.skills_lib.store.registry_with_store`).
    ``sensing`` says what the executor acts on (:mod:`lfdc.runtime.camera_sensing`);
    ``faults`` are drawn from the scene's seed (:func:`lfdc.sim.faults.with_faults`)."""
    t0 = time.perf_counter()
    family = task_family(task)
    scene = with_faults(scene, faults)
    world = World(scene)
    try:
        config = config or ExecutorConfig()
        sensor = make_sensor(sensing, scene, config.control_every * world.dt)
        executor = Executor(
            task,
            world,
            registry=registry,
            config=config,
            on_tick=on_tick,
            on_step=on_step,
            sensor=sensor,
        )
    except LfdcError as exc:  # binding or planning before the first tick
        return TrialResult(
            index, scene.seed, len(scene.robots), "error", str(exc), world.time_s,
            time.perf_counter() - t0,
        )  # fmt: skip
    try:
        result = executor.run(raise_on_failure=False)
    except LfdcError as exc:  # the camera cannot see the table, say
        return TrialResult(
            index, scene.seed, len(scene.robots), "error", str(exc), world.time_s,
            time.perf_counter() - t0,
        )  # fmt: skip
    if result.success:
        result = observe_after(world, result, control_every=config.control_every)
    verdict: Verdict = family.judge(result.rollout, **judge_params(task, result))
    if not result.success:
        outcome: Outcome = "failure"
        reason = result.reason
    elif not verdict.success:
        outcome, reason = "failure", f"success check: {verdict.reason}"
    else:
        outcome, reason = "success", verdict.reason
    return TrialResult(
        index=index,
        scene_seed=scene.seed,
        robots=len(scene.robots),
        outcome=outcome,
        reason=reason,
        sim_time_s=round(result.time_s, 3),
        wall_s=round(time.perf_counter() - t0, 3),
        metrics={k: round(float(v), 5) for k, v in verdict.metrics.items()},
        segments=[asdict(s) for s in result.segments],
    )


def observe_after(
    world: World,
    result: ExecutionResult,
    seconds: float = JUDGE_AFTER_S,
    *,
    control_every: int = ExecutorConfig.control_every,
) -> ExecutionResult:
    """``result`` with ``seconds`` more of the world, robots stopped, in its rollout: what a
    success check that asks for a goal held for a while (the ring) judges."""
    ro = result.rollout
    world.set_wheel_speeds(np.zeros((len(world.robot_ids), 2)))
    robots, objects = [], []
    for _ in range(round(seconds / ro.dt_s)):
        world.step(control_every)
        robots.append(world.robot_poses())
        poses = world.object_poses()
        objects.append(np.array([poses[o] for o in world.object_ids]).reshape(-1, 3))
    rollout = replace(
        ro,
        robot_poses=np.concatenate([ro.robot_poses, np.array(robots)]),
        object_poses=np.concatenate([ro.object_poses, np.array(objects)]),
    )
    return replace(result, rollout=rollout)


__all__ = [
    "JUDGE_AFTER_S",
    "TrialResult",
    "judge_params",
    "observe_after",
    "run_trial",
    "task_family",
]
