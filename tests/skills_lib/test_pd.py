"""The four PD skills on a kinematic unicycle (dt 1/60, wheel limits), and in the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdc.runtime.planner import ROBOT_RADIUS_M, Obstacle, box, plan_approach_path
from lfdc.runtime.planner.geometry import obstacle_distance
from lfdc.skills_lib.base import Observation, SkillTarget, Status
from lfdc.skills_lib.drive import DriveLimits, wheel_speeds
from lfdc.skills_lib.pd import PD_SKILLS, Approach, Detach, MoveToContact, PDSkill, Retreat

DT = 1.0 / 60.0
LIMITS = DriveLimits()


def integrate(poses: np.ndarray, wheels: np.ndarray) -> np.ndarray:
    """Euler step of a unicycle whose wheels saturate at the limit (independent of lfdc)."""
    w = np.clip(wheels, -LIMITS.max_wheel_speed_mps, LIMITS.max_wheel_speed_mps)
    v = w.mean(axis=1)
    omega = (w[:, 1] - w[:, 0]) / LIMITS.wheel_base_m
    out = poses.copy()
    out[:, 0] += v * np.cos(poses[:, 2]) * DT
    out[:, 1] += v * np.sin(poses[:, 2]) * DT
    out[:, 2] = np.angle(np.exp(1j * (poses[:, 2] + omega * DT)))
    return out


def run(skill, poses, targets, *, seconds=20.0, objects=None, constrain=None, proximity=None):
    """Tick the skill until it ends; returns (status, ticks, final poses, trajectory)."""
    skill.setup(limits=LIMITS)
    ids = list(targets)
    skill.initialise(ids, targets)
    poses = np.asarray(poses, dtype=float).copy()
    trajectory = [poses.copy()]
    status = Status.RUNNING
    for tick in range(int(seconds / DT)):
        obs = Observation(
            time_s=tick * DT,
            robot_poses={r: poses[i] for i, r in enumerate(ids)},
            object_poses=objects or {},
            proximity_m=proximity(poses) if proximity else {},
        )
        status, commands = skill.update(obs)
        wheels = np.array([commands[r] for r in ids])
        assert (np.abs(wheels) <= LIMITS.max_wheel_speed_mps + 1e-12).all()
        if status is not Status.RUNNING:
            skill.terminate(status)
            return status, tick, poses, np.array(trajectory)
        poses = integrate(poses, wheels)
        if constrain is not None:
            poses = constrain(poses)
        trajectory.append(poses.copy())
    return status, tick, poses, np.array(trajectory)


STARTS = [
    (0.1, 0.1, 0.0),
    (0.7, 0.5, math.pi),
    (0.4, 0.1, -math.pi / 2),  # facing away from the goal
    (0.45, 0.35, 2.0),
    (0.3, 0.5, 0.5),
    (0.405, 0.3, 1.0),  # already there
]


def test_skill_ids_match_the_registry():
    assert [s.skill_id for s in PD_SKILLS] == ["approach", "move_to_contact", "detach", "retreat"]
    from lfdc.skills_lib.registry import default_registry

    for skill_cls in PD_SKILLS:
        made = default_registry().make(f"{skill_cls.skill_id}@1", limits=LIMITS)
        assert isinstance(made, skill_cls) and made.limits is LIMITS


@pytest.mark.parametrize("start", STARTS, ids=str)
@pytest.mark.parametrize("heading", [None, 0.0, 2.5])
def test_approach_reaches_the_goal_and_heading(start, heading):
    target = SkillTarget(
        np.array([0.4, 0.3]), heading=heading, tolerance_m=0.01, heading_tolerance_rad=0.05
    )
    status, ticks, poses, _ = run(Approach(), [start], {1: target})
    assert status is Status.SUCCESS
    assert np.linalg.norm(poses[0, :2] - [0.4, 0.3]) <= 0.01
    if heading is not None:
        assert abs(math.remainder(poses[0, 2] - heading, 2 * math.pi)) <= 0.05
    assert ticks * DT < 8.0


@settings(max_examples=25, deadline=None)
@given(
    start=st.tuples(st.floats(0.05, 0.75), st.floats(0.05, 0.55), st.floats(-3.14, 3.14)),
    goal=st.tuples(st.floats(0.05, 0.75), st.floats(0.05, 0.55)),
    heading=st.none() | st.floats(-3.14, 3.14),
    tolerance=st.sampled_from([0.003, 0.01]),
)
def test_approach_converges_from_anywhere(start, goal, heading, tolerance):
    target = SkillTarget(
        np.array(goal), heading=heading, tolerance_m=tolerance, heading_tolerance_rad=0.03
    )
    status, ticks, poses, _ = run(Approach(), [start], {1: target})
    assert status is Status.SUCCESS
    assert np.linalg.norm(poses[0, :2] - goal) <= tolerance
    assert ticks * DT < 10.0


def test_five_robots_approach_together():
    rng = np.random.default_rng(4)
    starts = np.column_stack(
        [rng.uniform(0.05, 0.75, 5), rng.uniform(0.05, 0.55, 5), rng.uniform(-3, 3, 5)]
    )
    goals = rng.uniform(0.1, 0.5, (5, 2))
    targets = {10 + i: SkillTarget(goals[i], heading=float(i)) for i in range(5)}
    status, _, poses, _ = run(Approach(), starts, targets)
    assert status is Status.SUCCESS
    assert (np.linalg.norm(poses[:, :2] - goals, axis=1) <= 0.01).all()


def test_approach_through_waypoints_never_touches_the_box():
    block = Obstacle((0.4, 0.3, 0.0), box(0.06, 0.06), "box")
    start = np.array([0.55, 0.3, math.pi])
    goal = np.array([0.32, 0.3])  # far side, pre-contact
    waypoints = plan_approach_path(start, goal, [block])
    target = SkillTarget(goal, heading=0.0, params={"waypoints": waypoints})
    status, _, _, trajectory = run(Approach(), [start], {1: target})
    assert status is Status.SUCCESS
    # Never closer than a robot radius to the box (which therefore was not pushed).
    assert obstacle_distance(trajectory[:, 0, :2], block).min() >= ROBOT_RADIUS_M


def test_blocked_robot_fails_cleanly_instead_of_hanging():
    skill = Approach()
    target = SkillTarget(np.array([0.6, 0.3]))
    status, ticks, _, _ = run(
        skill, [(0.1, 0.3, 0.0)], {4: target}, constrain=lambda p: np.array([[0.1, 0.3, 0.0]])
    )
    assert status is Status.FAILURE
    assert ticks * DT == pytest.approx(skill.stall_time_s, abs=0.1)
    assert "robots [4]" in skill.failure_reason


def wall_at(x_face: float):
    """A fixed object face at ``x_face``: a robot (0.02 m half size) cannot pass it."""

    def constrain(poses: np.ndarray) -> np.ndarray:
        out = poses.copy()
        out[:, 0] = np.minimum(out[:, 0], x_face - 0.02)
        return out

    return constrain


@pytest.mark.parametrize("contact_x", [0.478, 0.49], ids=["planned", "planned-too-deep"])
@pytest.mark.parametrize("start_y", [0.3, 0.31])
def test_move_to_contact_creeps_until_touching(contact_x, start_y):
    # The face is at x = 0.5; the planner's contact point is a robot radius off it (0.478),
    # or too deep (0.49): then the robot stalls pressing on the face, which is contact too.
    target = SkillTarget(np.array([contact_x, 0.3]), heading=0.0, tolerance_m=0.003)
    status, _, poses, traj = run(
        MoveToContact(), [(0.45, start_y, 0.0)], {1: target}, constrain=wall_at(0.5)
    )
    assert status is Status.SUCCESS
    assert poses[0, 0] >= 0.475
    speed = np.linalg.norm(np.diff(traj[:, 0, :2], axis=0), axis=1).max() / DT
    assert speed <= 0.03 + 1e-9  # slowly


def test_move_to_contact_stops_on_the_proximity_reading_or_when_the_object_moves_at_it():
    target = SkillTarget(np.array([0.478, 0.3]), heading=0.0, object_id="box")
    status, _, poses, _ = run(
        MoveToContact(),
        [(0.40, 0.3, 0.0)],
        {1: target},
        proximity=lambda p: {1: 0.5 - 0.02 - p[0, 0]},
    )
    assert status is Status.SUCCESS and 0.477 <= poses[0, 0] <= 0.48  # 2 mm from the face
    # The object moving says "touching" to a robot at its contact point (within the slack)...
    for x, touching in ((0.465, True), (0.40, False)):  # ...not to one far off: a partner's push
        skill = MoveToContact()
        skill.setup()
        skill.initialise([1], {1: target})
        pose = {1: np.array([x, 0.3, 0.0])}
        skill.update(Observation(0.0, pose, {"box": np.array([0.53, 0.3, 0.0])}))
        status, commands = skill.update(Observation(DT, pose, {"box": np.array([0.535, 0.3, 0.0])}))
        assert (status is Status.SUCCESS and commands[1] == (0.0, 0.0)) is touching


def test_move_to_contact_fails_when_the_object_is_not_there():
    skill = MoveToContact()
    target = SkillTarget(np.array([0.478, 0.3]), heading=0.0)
    status, _, poses, _ = run(skill, [(0.40, 0.3, 0.0)], {1: target}, proximity=lambda p: {1: 0.1})
    assert status is Status.FAILURE and "without touching" in skill.failure_reason
    assert poses[0, 0] < 0.478 + 0.025


def test_move_to_contact_blocked_far_from_the_object_fails():
    target = SkillTarget(np.array([0.478, 0.3]), heading=0.0)
    status, _, _, _ = run(MoveToContact(), [(0.3, 0.3, 0.0)], {1: target}, constrain=wall_at(0.35))
    assert status is Status.FAILURE


@pytest.mark.parametrize("theta", [0.0, 1.0, -2.5])
def test_detach_backs_straight_off(theta):
    start = np.array([0.4, 0.3, theta])
    target = SkillTarget(start[:2], tolerance_m=0.003, params={"distance_m": 0.03})
    status, _, poses, _ = run(Detach(), [start], {1: target})
    assert status is Status.SUCCESS
    back = start[:2] - 0.03 * np.array([math.cos(theta), math.sin(theta)])
    assert np.linalg.norm(poses[0, :2] - back) <= 0.003
    assert abs(math.remainder(poses[0, 2] - theta, 2 * math.pi)) < 0.2  # reversed, no U-turn


@pytest.mark.parametrize("start", [(0.45, 0.3, 0.0), (0.36, 0.34, math.pi), (0.4, 0.25, 1.0)])
def test_retreat_to_a_clearance_from_the_object(start):
    objects = {"box": np.array([0.4, 0.3, 0.0])}
    target = SkillTarget(
        np.array([0.0, 0.0]),
        object_id="box",
        params={"clearance_m": 0.15, "table_size": (0.8, 0.6)},
    )
    status, _, poses, _ = run(Retreat(), [start], {1: target}, objects=objects)
    assert status is Status.SUCCESS
    assert np.linalg.norm(poses[0, :2] - [0.4, 0.3]) == pytest.approx(0.15, abs=0.011)


def test_retreat_to_a_point():
    target = SkillTarget(np.array([0.2, 0.5]))
    status, _, poses, _ = run(Retreat(), [(0.4, 0.3, 0.0)], {1: target})
    assert status is Status.SUCCESS and np.linalg.norm(poses[0, :2] - [0.2, 0.5]) <= 0.01


def test_wheel_speeds_keep_the_curvature_when_saturated():
    wheels = wheel_speeds(np.array([0.15]), np.array([8.0]), LIMITS)
    assert np.abs(wheels).max() == pytest.approx(0.15)
    v, omega = wheels.mean(), (wheels[0, 1] - wheels[0, 0]) / LIMITS.wheel_base_m
    assert omega / v == pytest.approx(8.0 / 0.15)


def test_retarget_moves_the_goal_mid_segment():
    skill: PDSkill = Approach()
    skill.setup()
    skill.initialise([1], {1: SkillTarget(np.array([0.2, 0.2]))})
    skill.update(Observation(0.0, {1: np.array([0.2, 0.2, 0.0])}, {}))
    skill.retarget({1: SkillTarget(np.array([0.5, 0.2]))})
    status, commands = skill.update(Observation(DT, {1: np.array([0.2, 0.2, 0.0])}, {}))
    assert status is Status.RUNNING and commands[1][0] > 0 and commands[1][1] > 0


world_mod = pytest.importorskip("lfdc.sim.world")


def test_pd_skills_push_a_box_in_the_simulator():
    from lfdc.runtime.planner import footprint_for, plan_push_contacts
    from lfdc.sim.scene import ObjectSpec, RobotSpec, Scene

    scene = Scene(
        robots=[RobotSpec(id=1, x=0.15, y=0.3, theta=0.0)],
        objects=[ObjectSpec(id="box", colour="red", size_m=0.06, x=0.4, y=0.3)],
    )
    world = world_mod.World(scene)
    box_pose = world.object_poses()["box"]
    contact = plan_push_contacts(
        box_pose, footprint_for("box", 0.06), 1, goal_xy=np.array([0.7, 0.3])
    )

    def tick_loop(skill, target, seconds):
        skill.setup(limits=LIMITS)
        skill.initialise([1], {1: target})
        for _ in range(int(seconds / DT)):
            obs = Observation(
                world.time_s,
                {1: world.robot_poses()[0]},
                world.object_poses(),
                proximity_m={1: float(world.proximity()[0])},
            )
            status, commands = skill.update(obs)
            if status is not Status.RUNNING:
                return status
            world.set_wheel_speeds(np.array([commands[1]]))
            world.step()
        return Status.RUNNING

    pre = SkillTarget(
        contact.precontact_xy[0], heading=float(contact.headings[0]), heading_tolerance_rad=0.05
    )
    assert tick_loop(Approach(), pre, 15.0) is Status.SUCCESS
    np.testing.assert_allclose(world.object_poses()["box"][:2], box_pose[:2], atol=1e-3)
    touch = SkillTarget(
        contact.contact_xy[0],
        heading=float(contact.headings[0]),
        tolerance_m=0.003,
        object_id="box",
    )
    assert tick_loop(MoveToContact(), touch, 10.0) is Status.SUCCESS
    assert float(world.proximity()[0]) <= 0.002
    assert tick_loop(Detach(), SkillTarget(world.robot_poses()[0][:2]), 5.0) is Status.SUCCESS
    assert float(world.proximity()[0]) > 0.02


def world_loop(world, skill, targets, seconds):
    """Tick ``skill`` for every robot of ``world`` until it ends; returns the status."""
    skill.setup(limits=LIMITS)
    skill.initialise(world.robot_ids, targets)
    for _ in range(int(seconds / DT)):
        poses, prox = world.robot_poses(), world.proximity()
        obs = Observation(
            world.time_s,
            {r: poses[i] for i, r in enumerate(world.robot_ids)},
            world.object_poses(),
            proximity_m={r: float(prox[i]) for i, r in enumerate(world.robot_ids)},
        )
        status, commands = skill.update(obs)
        if status is not Status.RUNNING:
            return status
        world.set_wheel_speeds(np.array([commands[r] for r in world.robot_ids]))
        world.step()
    return Status.RUNNING


@pytest.mark.parametrize("seed", [0, 1])
def test_five_robots_form_a_planned_ring_in_the_simulator(seed):
    from lfdc.runtime.planner import RingPlanner, footprint_for
    from lfdc.sim.scene import ObjectSpec, RobotSpec, Scene

    rng = np.random.default_rng(seed)
    starts: list[np.ndarray] = []
    while len(starts) < 5:
        p = rng.uniform([0.05, 0.05], [0.75, 0.55])
        if np.linalg.norm(p - [0.4, 0.3]) > 0.2 and all(
            np.linalg.norm(p - q) > 0.06 for q in starts
        ):
            starts.append(p)
    scene = Scene(
        robots=[
            RobotSpec(id=i + 1, x=p[0], y=p[1], theta=float(rng.uniform(-3, 3)))
            for i, p in enumerate(starts)
        ],
        objects=[
            ObjectSpec(id="intruder", kind="intruder", colour="red", size_m=0.05, x=0.4, y=0.3)
        ],
    )
    world = world_mod.World(scene)
    intruder = Obstacle((0.4, 0.3, 0.0), footprint_for("box", 0.05), "intruder")
    plan = RingPlanner(5).solve(
        np.array([0.4, 0.3]), 0.12, world.robot_poses()[:, :2], obstacles=[intruder]
    )
    goals = plan.robot_goals()
    targets = {
        r: SkillTarget(
            goals[i],
            heading=float(plan.headings[plan.assignment[i]]),
            heading_tolerance_rad=0.1,
        )
        for i, r in enumerate(world.robot_ids)
    }
    assert world_loop(world, Approach(), targets, 15.0) is Status.SUCCESS
    assert (np.linalg.norm(world.robot_poses()[:, :2] - goals, axis=1) <= 0.01).all()
    np.testing.assert_allclose(world.object_poses()["intruder"][:2], [0.4, 0.3], atol=1e-3)
