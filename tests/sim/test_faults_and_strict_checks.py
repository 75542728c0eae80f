"""Faults drawn from the seed, applied by the world and camera; the stricter checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.errors import LfdcError
from lfdc.sim.camera import OverheadCamera
from lfdc.sim.families.intruder_attack import moving_intruder
from lfdc.sim.faults import parse_faults, with_faults
from lfdc.sim.generate import evaluation_scene, generate_scene
from lfdc.sim.scene import RobotFault, SlipFault
from lfdc.sim.success import line_held, path_slots, ring_held
from lfdc.sim.world import World

DT_S = 1 / 15


def _with(scene, **faults):
    return scene.model_copy(update={"faults": scene.faults.model_copy(update=faults)})


def _drive(scene, seconds: float) -> np.ndarray:
    """Every robot's travel (m) with both wheels at 0.05 m/s for ``seconds``."""
    world = World(scene)
    start = world.robot_poses()[:, :2]
    world.set_wheel_speeds(np.full((len(world.robot_ids), 2), 0.05))
    world.step(round(seconds * 60))
    return np.hypot(*(world.robot_poses()[:, :2] - start).T)


def test_a_stuck_robot_does_not_move_while_stuck_and_the_others_do() -> None:
    scene = generate_scene("intruder_attack", 7, 3)
    stuck = scene.robots[0].id
    moved = _drive(_with(scene, stuck=RobotFault(robot=stuck, start_s=0.0, duration_s=5.0)), 1.0)
    assert moved[0] < 1e-3
    assert (moved[1:] > 0.03).all()


def test_a_slipping_robot_moves_its_traction_times_as_far() -> None:
    scene = generate_scene("intruder_attack", 7, 3)
    free = _drive(scene, 1.0)
    slip = SlipFault(robot=scene.robots[1].id, start_s=0.0, duration_s=5.0, traction=0.5)
    slipping = _drive(_with(scene, slip=slip), 1.0)
    assert slipping[1] == pytest.approx(0.5 * free[1], rel=0.1)
    assert slipping[0] == pytest.approx(free[0], rel=1e-6)


def test_a_hidden_marker_is_not_drawn_while_the_fault_lasts() -> None:
    scene = generate_scene("intruder_attack", 7, 3)
    hidden = scene.robots[2].id
    faulty = _with(scene, marker=RobotFault(robot=hidden, start_s=0.0, duration_s=0.5))
    world = World(faulty)
    camera = OverheadCamera(faulty.camera, faulty.table)
    assert world.state().marker_hidden == (False, False, True)
    covered = camera.render_clean(world.state())
    world.step(31)
    assert world.state().marker_hidden == (False, False, False)
    plain = OverheadCamera(scene.camera, scene.table).render_clean(World(scene).state())
    assert not np.array_equal(covered, plain)


def test_faults_are_drawn_from_the_scene_seed_alone() -> None:
    scene = generate_scene("leader_follower", 11, 4)
    a = with_faults(scene, ("stuck", "marker"))
    b = with_faults(scene, ("marker", "hand", "stuck"))
    assert a.faults.stuck == b.faults.stuck and a.faults.marker == b.faults.marker
    assert b.camera.effects.hand_occluder and not a.camera.effects.hand_occluder
    other = with_faults(generate_scene("leader_follower", 12, 4), ("stuck",))
    assert other.faults.stuck != a.faults.stuck


def test_an_unknown_fault_is_one_clear_error() -> None:
    assert parse_faults("hand, slip") == ("hand", "slip")
    with pytest.raises(LfdcError, match=r"unknown fault 'stuk'.*did you mean 'stuck'"):
        parse_faults("stuk")


def test_half_the_evaluation_intruders_move_and_demo_scenes_never_do() -> None:
    seeds = range(2000, 2040)
    moving = [evaluation_scene("intruder_attack", s, 3).objects[0].path is not None for s in seeds]
    assert 10 <= sum(moving) <= 30
    assert all(generate_scene("intruder_attack", s, 3).objects[0].path is None for s in seeds)
    scene = moving_intruder(generate_scene("intruder_attack", 2000 + moving.index(True), 3))
    intruder = scene.objects[0]
    world = World(scene)
    world.step(round((intruder.path.start_s + 1.0) * 60))
    assert np.hypot(*(world.object_poses()["intruder"][:2] - (intruder.x, intruder.y))) > 0.01


def _ring(n: int, radius: float, centre: np.ndarray) -> np.ndarray:
    a = 2 * math.pi * np.arange(n) / n
    return centre + radius * np.column_stack([np.cos(a), np.sin(a)])


def test_a_ring_formed_only_on_the_last_frame_is_not_held() -> None:
    centre = np.array([0.4, 0.3])
    robots = np.repeat(_ring(3, 0.12, centre)[None], 30, axis=0)
    target = np.repeat(centre[None], 30, axis=0)
    assert ring_held(robots, target, 0.12, dt_s=DT_S).success
    robots[:-1, 0] += 0.08  # one robot only reaches its slot on the last sample
    v = ring_held(robots, target, 0.12, dt_s=DT_S)
    assert not v.success and "must hold" in v.reason


def test_a_line_that_lags_while_the_leader_moves_fails_though_it_ends_well() -> None:
    t = 300
    leader = np.zeros((t, 3))
    leader[:, 0] = 0.2 + np.minimum(np.arange(t), 200) * 0.002
    leader[:, 1] = 0.3
    robots = np.array([path_slots(leader[:k, :2], leader[k], 2, 0.08) for k in range(t)])
    assert line_held(robots, leader, 0.08, dt_s=DT_S).success
    robots[:200, :, 1] += 0.06  # 6 cm off the line for the whole follow, back for the end
    v = line_held(robots, leader, 0.08, dt_s=DT_S)
    assert not v.success and "while the leader moved" in v.reason
