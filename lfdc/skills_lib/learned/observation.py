"""What a learned contact skill sees: robot poses relative to the object and its goal.

One function for the env and for the runtime skill, so a policy trained in the env sees the
same numbers when the executor runs it. Everything is expressed in the *task frame*: for a
transport its x axis points from the object to the goal, for a rotation it is the object's
own frame; features are divided by typical sizes so the network gets inputs of order one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lfdc.angles import wrap_angle

POSITION_SCALE_M = 0.1  # a box is 8-10 cm: positions in units of about a box
TURN_SCALE_RAD = math.pi  # a half turn is the largest turn the tasks ask for
# The remaining turn is read in (-pi/2, 3pi/2]: a CCW half turn starts at pi and a small
# overshoot reads as a small negative number instead of wrapping to -pi.
TURN_WINDOW_LOW_RAD = -math.pi / 2
OBJECT_FEATURES = 5
ROBOT_FEATURES = 4

ContactMode = Literal["transport", "rotate"]


@dataclass(frozen=True)
class ContactGoal:
    """Where an object must end (table frame, SI units) and what the skill knows about it.

    ``goal_theta`` None: only the position counts (transport); otherwise the object must turn
    counter-clockwise to that heading (rotate) and stay within ``position_tolerance_m`` of
    ``goal_xy`` (its start position).
    """

    goal_xy: tuple[float, float]
    goal_theta: float | None
    object_size_m: float
    table_size_m: tuple[float, float]
    position_tolerance_m: float = 0.05
    rotation_tolerance_rad: float = math.radians(2.0)
    object_shape: str = "box"  # box or cylinder (the prior's aim points follow its outline)

    @property
    def mode(self) -> ContactMode:
        return "transport" if self.goal_theta is None else "rotate"


def remaining_turn(theta: float, goal_theta: float) -> float:
    """CCW turn (rad) still to go from ``theta`` to ``goal_theta``, in (-pi/2, 3pi/2]."""
    r = math.fmod(goal_theta - theta - TURN_WINDOW_LOW_RAD, 2.0 * math.pi)
    if r <= 0:
        r += 2.0 * math.pi
    return r + TURN_WINDOW_LOW_RAD


def goal_distance(object_pose: np.ndarray, goal: ContactGoal) -> float:
    """Metres from the object's centre to its goal position."""
    return float(math.hypot(goal.goal_xy[0] - object_pose[0], goal.goal_xy[1] - object_pose[1]))


def goal_error(object_pose: np.ndarray, goal: ContactGoal) -> float:
    """What the skill drives to zero: metres to go (transport) or radians to turn (rotate)."""
    if goal.goal_theta is None:
        return goal_distance(object_pose, goal)
    return remaining_turn(float(object_pose[2]), goal.goal_theta)


def goal_met(object_pose: np.ndarray, goal: ContactGoal) -> bool:
    """The object is at its goal within the goal's tolerances."""
    if goal_distance(object_pose, goal) > goal.position_tolerance_m:
        return False
    if goal.goal_theta is None:
        return True
    return (
        abs(remaining_turn(float(object_pose[2]), goal.goal_theta)) <= goal.rotation_tolerance_rad
    )


def task_frame_angle(object_pose: np.ndarray, goal: ContactGoal) -> float:
    """Heading of the task frame's x axis: toward the goal (transport) or the object's own."""
    if goal.goal_theta is None:
        return math.atan2(goal.goal_xy[1] - object_pose[1], goal.goal_xy[0] - object_pose[0])
    return float(object_pose[2])


def contact_observation(
    robot_poses: np.ndarray, object_pose: np.ndarray, goal: ContactGoal
) -> np.ndarray:
    """(5 + 4N,) float32: the object's progress and surroundings, then each robot in the task frame.

    Object: metres to the goal, turn still to go, cos and sin of 4x its heading in the task
    frame (a square looks the same every quarter turn), and its centre's clearance to the
    nearest table edge. Robot: its position relative to the object and cos, sin of its heading,
    all in the task frame.
    """
    poses = np.asarray(robot_poses, dtype=float).reshape(-1, 3)
    obj = np.asarray(object_pose, dtype=float).reshape(3)
    phi = task_frame_angle(obj, goal)
    c, s = math.cos(phi), math.sin(phi)
    turn = 0.0 if goal.goal_theta is None else remaining_turn(float(obj[2]), goal.goal_theta)
    rel_heading = float(wrap_angle(float(obj[2]) - phi))
    w, h = goal.table_size_m
    clearance = min(obj[0], w - obj[0], obj[1], h - obj[1])
    object_feat = [
        goal_distance(obj, goal) / POSITION_SCALE_M,
        turn / TURN_SCALE_RAD,
        math.cos(4.0 * rel_heading),
        math.sin(4.0 * rel_heading),
        clearance / POSITION_SCALE_M,
    ]
    d = poses[:, :2] - obj[:2]
    along, across = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
    heading = poses[:, 2] - phi
    robot_feat = np.column_stack(
        [along / POSITION_SCALE_M, across / POSITION_SCALE_M, np.cos(heading), np.sin(heading)]
    )
    return np.concatenate([object_feat, robot_feat.ravel()]).astype(np.float32)


def observation_size(robots: int) -> int:
    """Length of :func:`contact_observation` for ``robots`` robots."""
    return OBJECT_FEATURES + ROBOT_FEATURES * robots


__all__ = [
    "ContactGoal",
    "ContactMode",
    "contact_observation",
    "goal_distance",
    "goal_error",
    "goal_met",
    "observation_size",
    "remaining_turn",
    "task_frame_angle",
]
