"""Line slots behind a moving leader, re-solved as it moves."""

from __future__ import annotations

import numpy as np
import pytest

from lfdc.errors import PlanError
from lfdc.runtime.planner import LinePlanner, plan_line

TABLE = (0.80, 0.60)


def check_line(plan, planner, leader_xy):
    slots = plan.slots
    m = planner.table_margin_m - 1e-4
    assert (slots >= m).all() and (slots[:, 0] <= TABLE[0] - m).all()
    assert (slots[:, 1] <= TABLE[1] - m).all()
    pts = np.vstack([leader_xy, slots])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts))
    assert d.min() >= planner.min_separation_m - 1e-4


def test_straight_track_gives_slots_at_spacing_along_it():
    path = np.stack([np.linspace(0.1, 0.6, 60), np.full(60, 0.3)], axis=1)
    slots = plan_line(np.array([0.6, 0.3, 0.0]), path, 4, 0.08, TABLE, "follow")
    np.testing.assert_allclose(slots, [[0.52, 0.3], [0.44, 0.3], [0.36, 0.3], [0.28, 0.3]])


def test_slots_follow_a_bend_by_arc_length():
    # Leader went up x = 0.3 then turned right along y = 0.4.
    up = np.stack([np.full(30, 0.3), np.linspace(0.1, 0.4, 30)], axis=1)
    right = np.stack([np.linspace(0.3, 0.45, 16), np.full(16, 0.4)], axis=1)
    path = np.vstack([up, right[1:]])
    plan = LinePlanner(3).solve(np.array([0.45, 0.4, 0.0]), path, 0.08, TABLE, "f")
    np.testing.assert_allclose(plan.slots, [[0.37, 0.4], [0.3, 0.39], [0.3, 0.31]], atol=1e-9)
    np.testing.assert_allclose(plan.headings, [0.0, np.pi / 2, np.pi / 2], atol=1e-9)
    assert not plan.refined


def test_without_a_track_the_line_extends_behind_the_heading():
    slots = plan_line(np.array([0.4, 0.3, np.pi / 2]), None, 2, 0.08, TABLE, "f")
    np.testing.assert_allclose(slots, [[0.4, 0.22], [0.4, 0.14]], atol=1e-12)


@pytest.mark.parametrize("n", [2, 4, 6])
def test_line_at_the_table_edge_is_moved_inside_and_separated(n):
    planner = LinePlanner(n)
    leader = np.array([0.08, 0.3, 0.0])  # ideal slots would be off the left edge
    plan = planner.solve(leader, None, 0.08, TABLE, "f")
    assert plan.refined
    check_line(plan, planner, leader[:2])


def test_leader_moving_along_a_loop_is_resolved_each_tick_quickly():
    planner = LinePlanner(4)
    t = np.linspace(0, 2 * np.pi, 240)
    track = np.stack([0.4 + 0.25 * np.cos(t), 0.3 + 0.2 * np.sin(t)], axis=1)
    for k in range(10, 240, 10):
        heading = np.arctan2(*(track[k] - track[k - 1])[::-1])
        leader = np.array([*track[k], heading])
        plan = planner.solve(leader, track[: k + 1], 0.08, TABLE, "f")
        check_line(plan, planner, leader[:2])


def test_infeasible_lines_raise_naming_the_segment():
    with pytest.raises(PlanError, match=r"segment 'follow-1': line spacing 0\.030 m"):
        plan_line(np.array([0.4, 0.3, 0.0]), None, 3, 0.03, TABLE, "follow-1")
    with pytest.raises(PlanError, match="segment 'follow-1': leader at"):
        plan_line(np.array([0.9, 0.3, 0.0]), None, 3, 0.08, TABLE, "follow-1")
    with pytest.raises(PlanError, match="do not fit"):
        LinePlanner(400).solve(np.array([0.4, 0.3, 0.0]), None, 0.08, TABLE, "follow-1")


def test_followers_track_the_resolved_line_behind_a_simulated_leader():
    world_mod = pytest.importorskip("lfdc.sim.world")
    from lfdc.runtime.allocation import allocate_slots
    from lfdc.sim.scene import LeaderPath, ObjectSpec, RobotSpec, Scene
    from lfdc.skills_lib.base import Observation, SkillTarget, Status
    from lfdc.skills_lib.pd import Approach

    route = LeaderPath(
        waypoints=[(0.3, 0.3), (0.6, 0.3), (0.6, 0.5), (0.2, 0.5)], speed_mps=0.03, start_s=1.0
    )
    scene = Scene(
        robots=[RobotSpec(id=i + 1, x=0.1 + 0.05 * i, y=0.1) for i in range(3)],
        objects=[
            ObjectSpec(
                id="leader", kind="leader", colour="blue", size_m=0.04, x=0.3, y=0.3, path=route
            )
        ],
    )
    world = world_mod.World(scene)
    planner, track, skill, order = LinePlanner(3), [], Approach(), None
    skill.setup()
    errors = []
    for tick in range(25 * 60):
        leader = world.object_poses()["leader"]
        if not track or np.linalg.norm(track[-1] - leader[:2]) > 0.002:
            track.append(leader[:2].copy())
        poses = world.robot_poses()
        if tick % 6 == 0:  # re-solve at 10 Hz as the leader moves
            plan = planner.solve(leader, np.array(track), 0.08, TABLE, "follow")
            check_line(plan, planner, leader[:2])
            if order is None:
                order = allocate_slots(world.robot_ids, poses[:, :2], plan.slots)
                skill.initialise(
                    world.robot_ids, {r: SkillTarget(plan.slots[order[r]]) for r in order}
                )
            else:
                skill.retarget({r: SkillTarget(plan.slots[order[r]]) for r in order})
        status, commands = skill.update(
            Observation(world.time_s, dict(zip(world.robot_ids, poses, strict=True)), {})
        )
        assert status is not Status.FAILURE, skill.failure_reason
        world.set_wheel_speeds(np.array([commands[r] for r in world.robot_ids]))
        world.step()
        if tick > 8 * 60:
            slots = plan.slots[[order[r] for r in world.robot_ids]]
            errors.append(np.linalg.norm(poses[:, :2] - slots, axis=1).max())
    assert status is Status.SUCCESS  # the leader stopped and the line settled
    assert max(errors) < 0.03
