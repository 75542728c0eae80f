"""The executor's graph walk with a scripted skill double (py_trees' StatusQueue idea).

The world is the real simulator on an intruder scene; the skill succeeds after N ticks,
never, or fails on cue, so order and sync edges, timeouts and retries can be checked alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import pytest

from lfdc.dsl.graph import TaskGraph
from lfdc.errors import PlanError
from lfdc.runtime.binding import bind, role_sizes
from lfdc.runtime.executor import Executor, SegmentFailed
from lfdc.sim.generate import generate_scene
from lfdc.sim.world import World
from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand
from lfdc.skills_lib.registry import SkillRegistry, SkillSpec


class Scripted(Skill):
    """Succeeds after ``ticks`` updates (-1: never); ``fail_at`` fails on that tick, and
    ``raise_at`` raises there. Every lifecycle call is logged in ``calls``."""

    skill_id: ClassVar[str] = "scripted"
    plan: ClassVar[dict[str, tuple[int, int]]] = {}
    raise_at: ClassVar[int] = -1
    calls: ClassVar[list[tuple[str, str]]] = []

    def initialise(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        self.robots = list(robots)
        self.key = ",".join(map(str, robots))
        self.count = 0
        self.ticks, self.fail_at = self.plan.get(self.key, (3, -1))
        self.calls.append(("initialise", self.key))

    def update(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        self.count += 1
        stop = {r: (0.0, 0.0) for r in self.robots}
        if self.count == self.raise_at:
            raise RuntimeError("scripted crash")
        if self.count == self.fail_at:
            self.failure_reason = "scripted failure on cue"
            return Status.FAILURE, stop
        if self.ticks >= 0 and self.count >= self.ticks:
            return Status.SUCCESS, stop
        return Status.RUNNING, stop

    def terminate(self, status: Status) -> None:
        self.calls.append((f"terminate:{status.value}", self.key))


@pytest.fixture(autouse=True)
def _fresh_script() -> None:
    Scripted.plan, Scripted.raise_at, Scripted.calls = {}, -1, []


def _balanced() -> bool:
    """Every initialise was followed by exactly one terminate before the next."""
    open_keys: set[str] = set()
    for call, key in Scripted.calls:
        if call == "initialise":
            if key in open_keys:
                return False
            open_keys.add(key)
        else:
            if key not in open_keys:
                return False
            open_keys.discard(key)
    return not open_keys


def registry() -> SkillRegistry:
    return SkillRegistry(
        [
            SkillSpec(
                name="scripted",
                version=1,
                kind="pd",
                entry_point=f"{__name__}:Scripted",
                goal_types=frozenset({"clearance"}),
            )
        ]
    )


def task(timeout_s: float = 30.0) -> TaskGraph:
    goal = {"type": "clearance", "reference": "intruder", "distance_m": 0.05}
    seg = {"label": "x", "skill": "scripted@1", "goal": goal, "timeout_s": timeout_s}
    return TaskGraph.model_validate(
        {
            "task": "graph_walk",
            "family": "intruder_attack",
            "entities": {
                "roles": [{"id": "a", "robots": {"min": 1, "max": 1}}, {"id": "b"}],
                "objects": [{"id": "intruder", "kind": "intruder"}],
            },
            "keypoints": [
                {"id": "k0", "frame": 0, "time_s": 0, "type": "boundary", "event": "start"},
                {"id": "k1", "frame": 9, "time_s": 0.3, "type": "robot_robot"},
                {"id": "k2", "frame": 18, "time_s": 0.6, "type": "robot_robot"},
                {"id": "k3", "frame": 27, "time_s": 0.9, "type": "robot_robot"},
            ],
            "segments": [
                {"id": "s1", "roles": ["a"], "start": "k0", "end": "k1", **seg},
                {"id": "s2", "roles": ["a"], "start": "k1", "end": "k2", **seg},
                {"id": "s3", "roles": ["b"], "start": "k0", "end": "k3", **seg},
                {"id": "s4", "roles": ["b"], "start": "k3", "end": "k2", **seg},
            ],
            "edges": [
                {"source": "s1", "target": "s3", "kind": "sync"},
                {"source": "s2", "target": "s4", "kind": "order"},
            ],
        }
    )


def world() -> World:
    scene = generate_scene("intruder_attack", 4, 3)
    scene.objects[0] = scene.objects[0].model_copy(update={"appear_s": 0.0})
    return World(scene)


def test_roles_share_the_robots_within_their_bounds() -> None:
    t = task()
    assert role_sizes(t, 3) == {"a": 1, "b": 2}
    b = bind(t, world().scene)
    assert len(b.roles["a"]) == 1 and len(b.roles["b"]) == 2
    assert b.objects == {"intruder": "intruder"}
    with pytest.raises(PlanError, match="needs 2 robots"):
        role_sizes(t, 1)


def test_order_and_sync_edges() -> None:
    Scripted.plan = {}
    result = Executor(task(), world(), registry=registry()).run()
    assert result.success, result.reason
    seg = {s.id: s for s in result.segments}
    assert seg["s1"].started_s == seg["s3"].started_s  # sync: together
    assert seg["s2"].started_s >= seg["s1"].ended_s  # implicit: s2 starts where s1 ends
    assert seg["s4"].started_s >= seg["s2"].ended_s  # order edge
    assert seg["s4"].started_s >= seg["s3"].ended_s


def test_timeout_then_retry_then_a_clear_failure() -> None:
    t = task(timeout_s=0.5)
    w = world()
    b = bind(t, w.scene)
    Scripted.plan = {",".join(map(str, b.roles["a"])): (-1, -1)}  # s1 never finishes
    with pytest.raises(SegmentFailed, match=r"segment 's1' failed: timed out after 0\.5 s") as info:
        Executor(t, w, binding=b, registry=registry()).run()
    assert info.value.result.segments[0].attempts == 2
    assert w.time_s < 2.0


def test_skill_failure_is_retried_once() -> None:
    t = task()
    w = world()
    b = bind(t, w.scene)
    Scripted.plan = {",".join(map(str, b.roles["b"])): (10, 2)}  # fails on tick 2, twice
    with pytest.raises(SegmentFailed) as info:
        Executor(t, w, binding=b, registry=registry()).run()
    assert info.value.segment_id == "s3"
    assert "scripted failure on cue" in info.value.reason
    assert "after 2 attempt(s)" in info.value.reason


def test_an_unmatched_entity_is_a_plan_error() -> None:
    t = task()
    w = world()
    t.entities.objects[0] = t.entities.objects[0].model_copy(update={"kind": "leader"})
    with pytest.raises(PlanError, match="matches no free scene object"):
        bind(t, w.scene)


def _terminations() -> list[str]:
    return [c for c, _ in Scripted.calls if c.startswith("terminate")]


def test_terminate_follows_every_success() -> None:
    assert Executor(task(), world(), registry=registry()).run().success
    assert _balanced() and set(_terminations()) == {"terminate:success"}


def test_terminate_follows_timeouts_and_retries() -> None:
    t = task(timeout_s=0.5)
    w = world()
    b = bind(t, w.scene)
    Scripted.plan = {",".join(map(str, b.roles["a"])): (-1, -1)}  # s1 times out, twice
    with pytest.raises(SegmentFailed, match="timed out"):
        Executor(t, w, binding=b, registry=registry()).run()
    assert _balanced()
    assert _terminations().count("terminate:failure") == 2  # the attempt and its retry


def test_terminate_follows_a_failure_and_the_trial_end() -> None:
    t = task()
    w = world()
    b = bind(t, w.scene)
    Scripted.plan = {
        ",".join(map(str, b.roles["a"])): (10, 2),  # s1 fails on cue, twice
        ",".join(map(str, b.roles["b"])): (-1, -1),  # s3 runs on
    }
    with pytest.raises(SegmentFailed, match="scripted failure on cue"):
        Executor(t, w, binding=b, registry=registry()).run()
    assert _balanced()
    assert _terminations().count("terminate:failure") == 2
    assert _terminations().count("terminate:invalid") == 1  # s3, running when the trial ended


def test_terminate_follows_an_exception_in_the_skill() -> None:
    Scripted.raise_at = 2
    with pytest.raises(RuntimeError, match="scripted crash"):
        Executor(task(), world(), registry=registry()).run()
    assert _balanced()
    assert "terminate:failure" in _terminations()
