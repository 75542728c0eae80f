"""The executor on the real planner and simulator: example tasks, triggers, failures."""

from __future__ import annotations

from pathlib import Path

import pytest

from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.taskfile import load_task
from lfdc.errors import ExecutionError
from lfdc.robot import RobotModel
from lfdc.runtime.executor import Executor, SegmentFailed
from lfdc.runtime.trial import judge_params, observe_after, run_trial
from lfdc.sim.families import FAMILIES
from lfdc.sim.generate import generate_scene
from lfdc.sim.world import World

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def example(name: str):
    return load_task(EXAMPLES / f"{name}.yaml").task


@pytest.mark.parametrize("robots", [3, 5], ids=["3robots", "5robots"])
def test_intruder_example_finishes_on_a_generated_scene(robots: int) -> None:
    task = example("intruder_attack")
    scene = generate_scene("intruder_attack", 7, robots)
    appear_s = scene.objects[0].appear_s
    world = World(scene)
    result = Executor(task, world).run()
    assert result.success, result.reason
    (seg,) = result.segments
    assert seg.state == "done" and len(seg.robots) == robots
    # The segment starts at the behaviour trigger (the intruder appears), not before.
    assert seg.started_s is not None and seg.started_s >= appear_s - 1e-9
    result = observe_after(world, result)  # the ring must hold for a while after
    verdict = FAMILIES.get("intruder_attack").judge(result.rollout, **judge_params(task, result))
    assert verdict.success, verdict.reason


def test_leader_follower_holds_the_line_until_the_leader_stops() -> None:
    task = example("leader_follower")
    scene = generate_scene("leader_follower", 3, 3)
    result = run_trial(task, scene)
    assert result.outcome == "success", result.reason
    leader = scene.objects[0].path
    assert leader is not None
    # The follow segment waits for the leader to start moving and runs to its end.
    assert result.segments[0]["started_s"] >= leader.start_s
    assert result.segments[0]["state"] == "holding"
    assert result.metrics["max_slot_error_m"] < 0.04


def test_a_blocked_robot_fails_its_segment_with_a_reason() -> None:
    task = example("intruder_attack")
    scene = generate_scene("intruder_attack", 7, 3)
    dead = scene.robots[1].model_copy(
        update={"params": RobotModel(drive_force_n=1e-6, drive_torque_nm=1e-9)}
    )
    scene.robots[1] = dead  # motors with no traction: the robot cannot move
    world = World(scene)
    with pytest.raises(SegmentFailed) as info:
        Executor(task, world).run()
    err = info.value
    assert isinstance(err, ExecutionError)
    assert err.segment_id == "s_encircle"
    assert "robots [1]" in err.reason and "attempt" in err.reason
    assert "s_encircle" in str(err)
    # It gave up after the stall check and one replan, well before the 30 s timeout.
    assert world.time_s < 15.0
    assert err.result.segments[0].attempts == 2


def test_a_trigger_that_never_happens_is_reported() -> None:
    task = example("intruder_attack")
    scene = generate_scene("intruder_attack", 2, 3)
    scene.objects[0] = scene.objects[0].model_copy(update={"appear_s": 1000.0})
    result = Executor(task, World(scene)).run(max_time_s=3.0, raise_on_failure=False)
    assert not result.success
    assert "never started" in result.reason and "k_intruder_appears" in result.reason


def test_a_line_ending_at_the_leader_stopping_follows_until_then() -> None:
    # A compiled file may end the follow segment at the leader's stop_moving trigger
    # rather than at the end boundary: the line must still be kept until that happens.
    data = example("leader_follower").model_dump()
    data["keypoints"].insert(
        2,
        {"id": "k_stop", "frame": 540, "time_s": 18.0, "type": "behaviour_trigger",
         "event": "stop_moving", "participants": ["leader"]},
    )  # fmt: skip
    data["segments"][0]["end"] = "k_stop"
    task = TaskGraph.model_validate(data)
    scene = generate_scene("leader_follower", 5, 3)
    result = run_trial(task, scene)
    assert result.outcome == "success", result.reason
    seg = result.segments[0]
    assert seg["state"] == "done"
    leader = scene.objects[0].path
    assert leader is not None
    assert seg["ended_s"] > leader.start_s + 10.0  # not as soon as the robots lined up


def test_a_ring_without_its_trigger_still_waits_for_the_intruder() -> None:
    data = example("intruder_attack").model_dump()
    data["segments"][0]["start"] = "k_start"  # as if the compiler missed the 'appear'
    task = TaskGraph.model_validate(data)
    scene = generate_scene("intruder_attack", 11, 3)
    result = Executor(task, World(scene)).run()
    assert result.success, result.reason
    assert result.segments[0].started_s >= scene.objects[0].appear_s - 1e-9


def test_the_declared_capabilities_are_the_resolvers_the_executor_has() -> None:
    from lfdc.runtime.capabilities import EXECUTABLE_GOAL_TYPES
    from lfdc.runtime.resolvers import RESOLVERS

    assert frozenset(RESOLVERS) == EXECUTABLE_GOAL_TYPES
