"""The PD pushing prior: wheel speeds from poses alone, the base a residual policy corrects.

Transport: two robots side by side behind the box, each aiming a little inside its rear face
at its own lateral offset from the push line (object -> goal), so re-aiming every tick steers
the box as the line turns; the push slows as the box nears the goal and stops inside it. One
robot alone (a small box or cylinder) steers what it touches and goes round it if it slips.
Rotate: a couple on opposite faces near opposite corners, each aiming at its corner's
contact point turned ahead by a lead angle that shrinks with the turn still to go, so the
box slows into the target heading. Robots take the slots that are nearest to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.robot import DEFAULT_ROBOT, RobotModel
from lfdc.skills_lib.learned.observation import ContactGoal, goal_distance, remaining_turn

# A pusher sits this far either side of the push line: half a robot plus 3 mm, so a pair
# of 4 cm robots fits side by side on an 8-10 cm face.
PUSH_LATERAL_M = 0.03
PUSHER_CLEARANCE = 1.45  # pushers' centres this many robot sizes apart at least
SPREAD_GAIN = 3.0  # aim shift (m) per metre of missing clearance
PUSH_DEPTH_M = 0.03  # aim this far inside the rear face: presses on while it closes in
PUSH_SPEED_MPS = 0.06  # a steady push the box follows without spinning
PUSH_FEEDFORWARD_MPS = 0.01  # keeps pressing when the aim point is close
GOAL_SLOW_GAIN = 0.5  # push speed (m/s) per metre still to go, near the goal
PUSH_MIN_SPEED_MPS = 0.015  # ...but never slower: a box needs a steady push to move at all
GOAL_STOP_M = 0.015  # within this of the goal the pushers stop (the tolerance is 5 cm)
# Steering: the pair and the box move as one body; its heading error (rad) to the push line
# turns it like a differential drive, the outer pusher faster by this much per metre of
# lateral offset per radian.
STEER_GAIN_PER_M_RAD = 20.0
STEER_MAX = 0.5  # steering changes a pusher's speed by at most this fraction
# One pusher alone: it heads this many times the angle between its line to the object's
# centre and the goal line past its line (at most SINGLE_STEER_MAX), toward a point this far
# ahead, while within SINGLE_TOUCH_M of touching the object.
SINGLE_STEER_GAIN = 3.0
SINGLE_STEER_MAX = 1.2
SINGLE_AIM_M = 0.05
SINGLE_TOUCH_M = 0.02
# ... and it goes round when its centre is less than this fraction of the touching distance
# behind the object's centre, or further than this fraction of it to the side; round at
# this speed, passing this far clear of the object.
ROUND_BEHIND_FRACTION = 0.5
ROUND_ACROSS_FRACTION = 0.8
ROUND_SPEED_MPS = 0.08
ROUND_STANDOFF_M = 0.02
CATCH_UP_M = 0.02  # a pusher this far behind its slot makes the others wait
# A pusher whose centre is less than this fraction of the box's side behind the box's
# centre (along the push line) has slipped round it.
BEHIND_FRACTION = 0.25
HEADING_GAIN = 4.0  # turn rate (rad/s) per radian of heading error
MAX_TURN_RADPS = 6.0
# Rotate: the contact point sits this fraction of the box's side from the face's centre
# (the demonstrator's long lever: a robot radius from the corner does not turn a heavy box),
# pressed this far into the face.
ROTATE_ARM_FRACTION = 0.46
ROTATE_DEPTH_M = 0.015
ROTATE_SPEED_MPS = 0.05
ROTATE_FEEDFORWARD_MPS = 0.02
ROTATE_LEAD_MAX_RAD = 0.35  # how far ahead of the box the aim point turns, at most
ROTATE_LEAD_MIN_RAD = 0.05  # ...and at least, close to the target heading
ROTATE_STOP_RAD = math.radians(0.5)  # stop pushing this close to the target heading


@dataclass(frozen=True)
class PushPrior:
    """A PD pushing controller for a :class:`ContactGoal`; stateless, pure in the poses."""

    goal: ContactGoal
    robot: RobotModel = field(default_factory=lambda: DEFAULT_ROBOT)

    def wheels(self, robot_poses: np.ndarray, object_pose: np.ndarray) -> np.ndarray:
        """(N, 2) left/right wheel speeds in m/s."""
        poses = np.asarray(robot_poses, dtype=float).reshape(-1, 3)
        obj = np.asarray(object_pose, dtype=float).reshape(3)
        if self.goal.goal_theta is None:
            aims, speeds, ff = self._transport_aims(poses, obj)
        else:
            aims, speeds, ff = self._rotate_aims(poses, obj, self.goal.goal_theta)
        return np.array(
            [
                self._drive(p, a, v, ff) if v > 0.0 else np.zeros(2)
                for p, a, v in zip(poses, aims, speeds, strict=True)
            ]
        )

    # --- aim points --------------------------------------------------------------------------

    def _transport_aims(
        self, poses: np.ndarray, obj: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        k = len(poses)
        to_go = goal_distance(obj, self.goal)
        if to_go < GOAL_STOP_M:
            return poses[:, :2], np.zeros(k), 0.0
        d = (np.asarray(self.goal.goal_xy) - obj[:2]) / to_go
        n = np.array([-d[1], d[0]])
        reach = _support(self.goal.object_shape, self.goal.object_size_m, float(obj[2]), -d)
        behind = obj[:2] - d * (reach + self.robot.size_m / 2 - PUSH_DEPTH_M)
        # Slots left to right of the push line; each robot takes the one on its side.
        lateral = (poses[:, :2] - obj[:2]) @ n
        order = np.argsort(np.argsort(-lateral))
        offsets = -(np.arange(k) - (k - 1) / 2.0)[order] * 2.0 * PUSH_LATERAL_M
        aims = behind + np.outer(offsets, n)
        if k == 1:
            aim, going_round = self._single_pusher_aim(poses[0], obj, d, reach, aims[0])
            if going_round:
                return aim[None], np.array([ROUND_SPEED_MPS]), 0.0
            aims = aim[None]
        # Pushers closer than a robot's diagonal turn their corners into each other: each
        # aims away from its partner by what is missing.
        if k == 2:
            apart = poses[0, :2] - poses[1, :2]
            gap = float(np.linalg.norm(apart))
            short = PUSHER_CLEARANCE * self.robot.size_m - gap
            if short > 0.0 and gap > 1e-9:
                push = SPREAD_GAIN * short * apart / gap
                aims = aims + np.array([push, -push])
        speed = max(PUSH_MIN_SPEED_MPS, min(PUSH_SPEED_MPS, GOAL_SLOW_GAIN * to_go))
        pair_heading = math.atan2(np.sin(poses[:, 2]).sum(), np.cos(poses[:, 2]).sum())
        err = float(wrap_angle(math.atan2(d[1], d[0]) - pair_heading))
        steer = np.clip(1.0 - STEER_GAIN_PER_M_RAD * err * offsets, 1 - STEER_MAX, 1 + STEER_MAX)
        speeds = speed * steer
        # A pusher fallen behind its slot catches up while the others hold the box still.
        lag = np.linalg.norm(aims - poses[:, :2], axis=1) - PUSH_DEPTH_M
        if lag.max() > CATCH_UP_M:
            speeds[lag <= CATCH_UP_M] = 0.0
        # A pusher that is not behind the box any more would only push it the wrong way.
        along = (poses[:, :2] - obj[:2]) @ d
        speeds[along > -BEHIND_FRACTION * self.goal.object_size_m] = 0.0
        return aims, np.clip(speeds, 0.0, None), min(PUSH_FEEDFORWARD_MPS, speed)

    def _single_pusher_aim(
        self, pose: np.ndarray, obj: np.ndarray, d: np.ndarray, reach: float, behind: np.ndarray
    ) -> tuple[np.ndarray, bool]:
        """(aim, going round) for one pusher. Touching the object, it steers it: the object moves
        about along the line from the pusher to its centre, so the pusher turns away from the
        goal line by SINGLE_STEER_GAIN times that line's angle to it, sliding round the object
        until the line points at the goal. Slipped beside the object (or in front), it goes
        round it, as the demonstrator does: abeam of it on its own side, then to the rear
        point. Out of touch but behind, it drives to the rear point."""
        rel = pose[:2] - obj[:2]
        n = np.array([-d[1], d[0]])
        along, across = float(rel @ d), float(rel @ n)
        clear = reach + self.robot.size_m / 2
        if along > -ROUND_BEHIND_FRACTION * clear or abs(across) > ROUND_ACROSS_FRACTION * clear:
            if along > -ROUND_BEHIND_FRACTION * clear:  # beside or ahead: abeam first, clear
                side = 1.0 if across >= 0.0 else -1.0
                abeam = n * side * (clear + ROUND_STANDOFF_M) - d * ROUND_BEHIND_FRACTION * clear
                return obj[:2] + abeam, True
            return obj[:2] - d * (clear + ROUND_STANDOFF_M), True
        if float(np.hypot(*rel)) > clear + SINGLE_TOUCH_M:
            return behind, False
        line = math.atan2(-rel[1], -rel[0])
        error = float(wrap_angle(line - math.atan2(d[1], d[0])))
        heading = line + max(-SINGLE_STEER_MAX, min(SINGLE_STEER_MAX, SINGLE_STEER_GAIN * error))
        return pose[:2] + SINGLE_AIM_M * np.array([math.cos(heading), math.sin(heading)]), False

    def _rotate_aims(
        self, poses: np.ndarray, obj: np.ndarray, goal_theta: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        to_turn = remaining_turn(float(obj[2]), goal_theta)
        if to_turn < ROTATE_STOP_RAD:
            return poses[:, :2], np.zeros(len(poses)), 0.0
        lead = min(ROTATE_LEAD_MAX_RAD, ROTATE_LEAD_MIN_RAD + to_turn)
        half = self.goal.object_size_m / 2.0 + self.robot.size_m / 2.0
        arm = ROTATE_ARM_FRACTION * self.goal.object_size_m
        # Slot 0 below the box's right half pushes +y, slot 1 above its left half pushes -y:
        # a CCW couple (the demonstrator's).
        local = np.array([[arm, -(half - ROTATE_DEPTH_M)], [-arm, half - ROTATE_DEPTH_M]])
        # A square looks the same every quarter turn: work in the quarter-turned frame whose
        # faces the robots are on (the contact planner may have picked either pair).
        best: tuple[float, np.ndarray] | None = None
        for quarter in range(4):
            frame = float(obj[2]) + quarter * math.pi / 2
            now = _rotate(local, frame) + obj[:2]
            ahead = _rotate(local, frame + lead) + obj[:2]
            for slots, aims in ((now, ahead), (now[::-1], ahead[::-1])):
                cost = float(np.linalg.norm(poses[:2, :2] - slots, axis=1).sum())
                if best is None or cost < best[0]:
                    best = (cost, aims)
        assert best is not None
        aims = best[1]
        # Slow into the target heading: full speed from a quarter turn out.
        scale = min(1.0, max(0.3, to_turn / (math.pi / 4)))
        speeds = np.full(len(poses), ROTATE_SPEED_MPS * scale)
        return aims, speeds, ROTATE_FEEDFORWARD_MPS * scale

    # --- driving -----------------------------------------------------------------------------

    def _drive(self, pose: np.ndarray, aim: np.ndarray, speed: float, ff: float) -> np.ndarray:
        """Unicycle PD toward ``aim`` -> (left, right), keeping the turn at the wheels' limit."""
        d = aim - pose[:2]
        dist = float(math.hypot(d[0], d[1]))
        err = float(wrap_angle(math.atan2(d[1], d[0]) - float(pose[2])))
        v = min(speed, HEADING_GAIN * dist + ff) * max(math.cos(err), 0.0) ** 2
        w = max(-MAX_TURN_RADPS, min(MAX_TURN_RADPS, HEADING_GAIN * err))
        half_base = self.robot.wheel_base_m / 2.0
        left, right = v - w * half_base, v + w * half_base
        over = max(abs(left), abs(right)) / self.robot.max_wheel_speed_mps
        if over > 1.0:
            left, right = left / over, right / over
        return np.array([left, right])


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def _support(shape: str, size_m: float, theta: float, direction: np.ndarray) -> float:
    """How far a ``size_m`` square turned by ``theta`` (or a cylinder of that diameter)
    reaches from its centre along ``direction``."""
    if shape == "cylinder":
        return size_m / 2.0
    c, s = math.cos(theta), math.sin(theta)
    axes = np.array([[c, s], [-s, c]])
    return float(np.abs(axes @ direction).sum() * size_m / 2.0)


__all__ = ["PushPrior"]
