"""Camera sensing: the executor acts on rendered, tracked poses, one frame late."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.camera_sensing import CameraSensor, StateSensor
from lfdc.runtime.executor import Executor, ExecutorConfig
from lfdc.runtime.trial import run_trial
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import RobotFault
from lfdc.sim.world import World

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CONTROL_DT_S = ExecutorConfig().control_every / 60.0
TRACKED_TOL_M = 0.003  # the tracker's centre error on the default camera is ~0.5 mm


def _task(name: str):
    return load_task(EXAMPLES / f"{name}.yaml").task


def _camera_rollout(seed: int) -> tuple[np.ndarray, np.ndarray, float]:
    scene = generate_scene("intruder_attack", seed, 3)
    world = World(scene)
    executor = Executor(_task("intruder_attack"), world, sensor=CameraSensor(scene, CONTROL_DT_S))
    result = executor.run(raise_on_failure=False)
    assert result.success, result.reason
    return result.rollout.robot_poses, np.array(executor.robot_hist), result.time_s


def test_a_camera_trial_reproduces_bit_for_bit_from_its_seed() -> None:
    true_a, sensed_a, t_a = _camera_rollout(1000)
    true_b, sensed_b, t_b = _camera_rollout(1000)
    assert t_a == t_b
    assert np.array_equal(true_a, true_b)
    assert np.array_equal(sensed_a, sensed_b)
    # and the camera did add noise: what was sensed is not the simulator's state
    assert not np.array_equal(sensed_a[1:], true_a[:-1])


def test_tracked_poses_are_the_last_frames_within_millimetres() -> None:
    scene = generate_scene("intruder_attack", 1001, 5)
    world = World(scene)
    sensor = CameraSensor(scene, CONTROL_DT_S)
    world.set_wheel_speeds(np.tile([0.05, 0.08], (5, 1)))
    previous = world.robot_poses()
    sensor.sense(world)
    for _ in range(20):
        world.step(4)
        sensed = sensor.sense(world)
        assert sensed.robot_seen.all()
        err = np.hypot(*(sensed.robot_poses[:, :2] - previous[:, :2]).T)
        assert err.max() < TRACKED_TOL_M  # one frame late: the pose of the tick before
        previous = world.robot_poses()


def test_an_intruder_exists_for_the_runtime_only_once_the_camera_sees_it() -> None:
    scene = generate_scene("intruder_attack", 1002, 3)
    appear_s = next(o.appear_s for o in scene.objects if o.kind == "intruder")
    world = World(scene)
    sensor = CameraSensor(scene, CONTROL_DT_S)
    first_known = None
    while world.time_s < appear_s + 1.0:
        sensed = sensor.sense(world)
        if "intruder" in sensed.object_poses and first_known is None:
            first_known = world.time_s
        world.step(4)
    assert first_known is not None and first_known > appear_s
    truth = world.object_poses()["intruder"][:2]
    assert np.hypot(*(sensed.object_poses["intruder"][:2] - truth)) < TRACKED_TOL_M


def test_a_robot_whose_marker_is_hidden_the_whole_trial_fails_its_segment_naming_it() -> None:
    scene = generate_scene("intruder_attack", 1003, 3)
    hidden = scene.robots[1].id
    fault = RobotFault(robot=hidden, start_s=0.0, duration_s=3600.0)  # longer than any trial
    scene = scene.model_copy(update={"faults": scene.faults.model_copy(update={"marker": fault})})
    result = run_trial(_task("intruder_attack"), scene, sensing="camera")
    assert result.outcome == "failure"
    assert f"robot {hidden} unseen by the camera" in result.reason
    assert result.segments[0]["state"] == "failed"
    assert result.segments[0]["attempts"] == 1 + ExecutorConfig().max_retries


def test_state_sensing_sees_exact_poses_and_only_objects_on_the_table() -> None:
    scene = generate_scene("intruder_attack", 1004, 3)
    world = World(scene)
    sensed = StateSensor().sense(world)
    assert np.array_equal(sensed.robot_poses, world.robot_poses())
    assert "intruder" not in sensed.object_poses  # appears 1-2 s in


@pytest.mark.parametrize("family", ["intruder_attack", "leader_follower"])
def test_camera_and_state_trials_both_succeed(family: str) -> None:
    scene = generate_scene(family, 1005, 3)
    for sensing in ("camera", "state"):
        result = run_trial(_task(family), scene, sensing=sensing)
        assert result.outcome == "success", (sensing, result.reason)
