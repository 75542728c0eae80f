"""Contact points for pushing and rotating, and collision-free approach paths."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from lfdc.errors import PlanError
from lfdc.runtime.planner import (
    ROBOT_RADIUS_M,
    Disc,
    Obstacle,
    box,
    footprint_for,
    path_length_m,
    plan_approach_path,
    plan_push_contacts,
    plan_rotate_contacts,
)
from lfdc.runtime.planner.geometry import obstacle_distance

TABLE = (0.80, 0.60)


@pytest.mark.parametrize("theta", [0.0, 0.3, -1.2, 2.9])
@pytest.mark.parametrize("goal", [(0.7, 0.3), (0.4, 0.55), (0.1, 0.1)], ids=str)
def test_two_pushers_sit_on_the_rear_face_symmetric_about_the_centre(theta, goal):
    pose = np.array([0.4, 0.3, theta])
    plan = plan_push_contacts(pose, box(0.06, 0.06), 2, goal_xy=np.array(goal), segment_id="t")
    direction = (np.array(goal) - pose[:2]) / np.linalg.norm(np.array(goal) - pose[:2])
    # Same face; its inward normal is the best match to the push direction (within 45 deg).
    assert plan.face_index[0] == plan.face_index[1]
    inward = -plan.face_normals[0]
    assert inward @ direction >= math.cos(math.pi / 4) - 1e-9
    # Behind the object, a robot radius off the face, facing into it.
    for k in range(2):
        rel = plan.contact_xy[k] - pose[:2]
        assert rel @ inward < 0
        assert rel @ plan.face_normals[k] == pytest.approx(0.03 + ROBOT_RADIUS_M)
        heading = np.array([math.cos(plan.headings[k]), math.sin(plan.headings[k])])
        np.testing.assert_allclose(heading, inward, atol=1e-9)
        np.testing.assert_allclose(
            plan.precontact_xy[k] - plan.contact_xy[k], 0.03 * plan.face_normals[k]
        )
    # The pair straddles the push line through the centre, a robot diameter apart or more.
    mid = plan.contact_xy.mean(axis=0)
    np.testing.assert_allclose((mid - pose[:2]) @ np.array([-inward[1], inward[0]]), 0, atol=1e-9)
    assert np.linalg.norm(plan.contact_xy[0] - plan.contact_xy[1]) >= 2 * ROBOT_RADIUS_M


def test_push_on_a_disc_and_a_too_short_face():
    plan = plan_push_contacts(
        np.array([0.4, 0.3, 0.0]), Disc(0.04), 2, push_direction=np.array([0.0, 1.0])
    )
    assert (plan.contact_xy[:, 1] < 0.3).all()
    np.testing.assert_allclose(np.linalg.norm(plan.contact_xy - [0.4, 0.3], axis=1), 0.062)
    assert np.linalg.norm(plan.contact_xy[0] - plan.contact_xy[1]) >= 2 * ROBOT_RADIUS_M - 1e-9
    with pytest.raises(PlanError, match=r"segment 'push-3': the pushed face is 0\.040 m long"):
        plan_push_contacts(
            np.array([0.4, 0.3, 0.0]),
            box(0.04, 0.04),
            2,
            goal_xy=np.array([0.7, 0.3]),
            segment_id="push-3",
        )
    with pytest.raises(PlanError, match="already at the goal"):
        plan_push_contacts(
            np.array([0.4, 0.3, 0.0]), box(0.1, 0.1), 2, goal_xy=np.array([0.4, 0.3])
        )


@pytest.mark.parametrize("direction", ["ccw", "cw"])
@pytest.mark.parametrize("theta", [0.0, 0.7, -2.0])
@pytest.mark.parametrize("size", [(0.08, 0.05), (0.05, 0.08), (0.07, 0.07)], ids=str)
def test_rotate_contacts_make_a_pure_couple_with_the_right_sign(direction, theta, size):
    pose = np.array([0.4, 0.3, theta])
    plan = plan_rotate_contacts(pose, box(*size), direction=direction, segment_id="rot")
    forces = np.stack([np.cos(plan.headings), np.sin(plan.headings)], axis=1)
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-9)  # no net push
    # Where the robot touches the face (a robot radius in from its centre).
    touch = plan.contact_xy - ROBOT_RADIUS_M * plan.face_normals - pose[:2]
    torque = touch[:, 0] * forces[:, 1] - touch[:, 1] * forces[:, 0]
    sign = 1.0 if direction == "ccw" else -1.0
    assert (sign * torque > 0).all()
    # Levers along the longer faces.
    face_len = max(size)
    lever = abs(torque).max()
    assert lever == pytest.approx(face_len / 2 - ROBOT_RADIUS_M)


def test_rotate_refuses_discs_and_three_robots():
    with pytest.raises(PlanError, match="segment 'rot': a disc cannot be rotated"):
        plan_rotate_contacts(np.array([0.4, 0.3, 0.0]), Disc(0.04), segment_id="rot")
    with pytest.raises(PlanError, match="2 robots"):
        plan_rotate_contacts(np.array([0.4, 0.3, 0.0]), box(0.1, 0.1), n_robots=3)
    with pytest.raises(PlanError, match="no pair of opposite"):
        plan_rotate_contacts(np.array([0.4, 0.3, 0.0]), footprint_for("triangle", 0.08))


def clearance_along(start, waypoints, obstacle, step=0.001):
    pts = np.vstack([start, waypoints])
    samples = [
        a + t * (b - a)
        for a, b in itertools.pairwise(pts)
        for t in np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)))
    ]
    return obstacle_distance(np.array(samples), obstacle).min()


def test_free_approach_is_a_straight_line():
    path = plan_approach_path(np.array([0.1, 0.1, 0.0]), np.array([0.3, 0.2]), [], TABLE)
    np.testing.assert_allclose(path, [[0.3, 0.2]])


@pytest.mark.parametrize("theta", [0.0, 0.4, 1.3])
def test_approach_to_the_far_side_of_a_box_goes_around_without_touching_it(theta):
    block = Obstacle((0.4, 0.3, theta), box(0.06, 0.06), "box")
    start = np.array([0.6, 0.31, math.pi])
    contact = plan_push_contacts(
        np.array(block.pose), block.footprint, 2, goal_xy=np.array([0.7, 0.3])
    )
    other = Obstacle((0.5, 0.2, 0.0), footprint_for("cylinder", 0.04), "can")
    for goal in contact.precontact_xy:
        path = plan_approach_path(start, goal, [block, other], TABLE, segment_id="a")
        np.testing.assert_allclose(path[-1], goal)
        assert len(path) >= 2  # it had to go round
        assert clearance_along(start[:2], path, block) >= ROBOT_RADIUS_M
        assert clearance_along(start[:2], path, other) >= ROBOT_RADIUS_M
        assert ((path > 0.02) & (path < np.array(TABLE) - 0.02)).all()
        assert path_length_m(start, path) < 0.6


def test_approach_errors_name_the_segment():
    block = Obstacle((0.4, 0.3, 0.0), box(0.06, 0.06), "box-1")
    with pytest.raises(PlanError, match=r"segment 'a-1'.*box-1"):
        plan_approach_path(np.array([0.1, 0.1]), np.array([0.41, 0.3]), [block], segment_id="a-1")
    with pytest.raises(PlanError, match="not a robot radius inside"):
        plan_approach_path(np.array([0.1, 0.1]), np.array([0.79, 0.3]), [], segment_id="a-1")
    wall = Obstacle((0.4, 0.3, 0.0), box(0.05, 0.6), "wall")
    with pytest.raises(PlanError, match="no collision-free path"):
        plan_approach_path(np.array([0.1, 0.3]), np.array([0.7, 0.3]), [wall], segment_id="a-1")


def test_a_robot_starting_inside_a_clearance_zone_can_leave_it():
    block = Obstacle((0.4, 0.3, 0.0), box(0.06, 0.06), "box")
    start = np.array([0.455, 0.3, 0.0])  # just detached from the +x face
    path = plan_approach_path(start, np.array([0.6, 0.3]), [block], TABLE)
    np.testing.assert_allclose(path, [[0.6, 0.3]])


@pytest.mark.parametrize(
    ("mode", "theta"), [("push", 0.0), ("ccw", 0.5), ("cw", 0.0)], ids=["push", "ccw", "cw"]
)
def test_planned_contacts_reached_around_the_box_then_pushing_moves_it_as_planned(mode, theta):
    """In the simulator: robots start on the goal side, go round, touch, then push."""
    world_mod = pytest.importorskip("lfdc.sim.world")
    from lfdc.runtime.allocation import allocate_slots
    from lfdc.sim.scene import ObjectSpec, RobotSpec, Scene
    from lfdc.skills_lib.base import Observation, SkillTarget, Status
    from lfdc.skills_lib.pd import Approach, MoveToContact

    scene = Scene(
        robots=[
            RobotSpec(id=1, x=0.62, y=0.22, theta=math.pi),
            RobotSpec(id=2, x=0.62, y=0.38, theta=math.pi),
        ],
        objects=[ObjectSpec(id="box", colour="red", size_m=0.08, x=0.4, y=0.3, theta=theta)],
    )
    world = world_mod.World(scene)
    start = world.object_poses()["box"]
    footprint = footprint_for("box", 0.08)
    if mode == "push":
        plan = plan_push_contacts(start, footprint, 2, goal_xy=np.array([0.7, 0.3]))
    else:
        plan = plan_rotate_contacts(start, footprint, direction=mode)
    order = allocate_slots(world.robot_ids, world.robot_poses()[:, :2], plan.precontact_xy)
    block = [Obstacle(tuple(start), footprint, "box")]

    def run(skill, targets, seconds):
        skill.setup()
        skill.initialise(world.robot_ids, targets)
        for _ in range(int(seconds * 60)):
            poses, prox = world.robot_poses(), world.proximity()
            status, commands = skill.update(
                Observation(
                    world.time_s,
                    dict(zip(world.robot_ids, poses, strict=True)),
                    world.object_poses(),
                    proximity_m={r: float(p) for r, p in zip(world.robot_ids, prox, strict=True)},
                )
            )
            if status is not Status.RUNNING:
                return status
            world.set_wheel_speeds(np.array([commands[r] for r in world.robot_ids]))
            world.step()
        return Status.RUNNING

    targets = {}
    for i, r in enumerate(world.robot_ids):
        k = order[r]
        waypoints = plan_approach_path(world.robot_poses()[i], plan.precontact_xy[k], block)
        targets[r] = SkillTarget(
            plan.precontact_xy[k],
            heading=float(plan.headings[k]),
            heading_tolerance_rad=0.05,
            params={"waypoints": waypoints},
        )
    assert run(Approach(), targets, 30.0) is Status.SUCCESS
    touch = {
        r: SkillTarget(
            plan.contact_xy[order[r]],
            heading=float(plan.headings[order[r]]),
            object_id="box",
            tolerance_m=0.003,
        )
        for r in world.robot_ids
    }
    assert run(MoveToContact(), touch, 10.0) is Status.SUCCESS
    assert (world.proximity() <= 0.002).all()
    moved = world.object_poses()["box"]
    assert np.linalg.norm(moved[:2] - start[:2]) < 1e-3  # not pushed before contact
    for _ in range(120):  # both drive straight ahead for 2 s
        world.set_wheel_speeds(np.full((2, 2), 0.05))
        world.step()
    end = world.object_poses()["box"]
    turned = math.remainder(end[2] - start[2], 2 * math.pi)
    if mode == "push":
        assert end[0] - start[0] > 0.05 and abs(turned) < 0.05
    else:
        assert (turned > 0.03) == (mode == "ccw") and abs(turned) > 0.03
        assert np.linalg.norm(end[:2] - start[:2]) < 0.01


def test_a_square_is_turned_from_the_pair_of_faces_nearest_the_robots() -> None:
    """A square's two pairs of faces turn it equally well: with ``near_xy`` the plan keeps
    the pair the robots are at, whatever heading (a quarter turn apart) it is given."""
    from lfdc.runtime.planner.contact import plan_rotate_contacts
    from lfdc.runtime.planner.geometry import footprint_for

    square = footprint_for("box", 0.08)
    at_x_faces = np.array([[0.58, 0.31], [0.36, 0.25]])  # robots right and left of the box
    at_y_faces = np.array([[0.50, 0.18], [0.44, 0.38]])  # robots below and above it
    for heading in (0.012, 0.012 + np.pi / 2, -0.3):
        pose = np.array([0.47, 0.28, heading])
        for near, axis in ((at_x_faces, 0), (at_y_faces, 1)):
            plan = plan_rotate_contacts(pose, square, standoff_m=0.0, near_xy=near)
            # each contact is beyond the face along the chosen axis, one robot each side
            offsets = plan.contact_xy[:, axis] - pose[axis]
            assert sorted(np.sign(offsets)) == [-1.0, 1.0]
            assert np.all(np.abs(offsets) > 0.04), (heading, axis, plan.contact_xy)
