"""Differential-drive kinematics and the vectorised PD law the apriori skills share.

A robot is a unicycle with forward speed ``v`` and turn rate ``omega``; its wheels run at
``v -/+ omega * b / 2`` (left, right) for wheel base ``b``. Commands that would exceed the
wheel speed limit are scaled down as a pair, so the robot keeps the commanded curvature
instead of veering. Everything works on arrays of N robots at once: the Python cost of a
per-robot loop (~10 µs a robot a tick) is what limits the control rate, not the maths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.robot import DEFAULT_ROBOT, RobotModel


@dataclass(frozen=True)
class DriveLimits:
    """What the robot hardware allows (the default robot model's by default)."""

    wheel_base_m: float = DEFAULT_ROBOT.wheel_base_m
    max_wheel_speed_mps: float = DEFAULT_ROBOT.max_wheel_speed_mps

    @classmethod
    def of(cls, robot: RobotModel) -> DriveLimits:
        """The limits of ``robot``."""
        return cls(wheel_base_m=robot.wheel_base_m, max_wheel_speed_mps=robot.max_wheel_speed_mps)

    @property
    def max_turn_rate_rad_s(self) -> float:
        """Turn rate with the wheels at full speed in opposite directions."""
        return 2.0 * self.max_wheel_speed_mps / self.wheel_base_m


@dataclass(frozen=True)
class PDGains:
    """Gains of the distance/heading PD law (SI units; tuned for dt = 1/60 s).

    ``v = k_p_dist * distance * cos(heading error)`` slows the robot as it nears the goal;
    above ``turn_in_place_rad`` of heading error it stops and turns first, so it never
    sweeps a wide arc into a neighbour or an object.
    """

    k_p_dist: float = 3.0
    k_p_heading: float = 6.0
    k_d_heading: float = 0.05
    turn_in_place_rad: float = 0.6


def wheel_speeds(v: np.ndarray, omega: np.ndarray, limits: DriveLimits) -> np.ndarray:
    """(N,2) left/right wheel speeds for unicycle commands, scaled to the wheel limit."""
    half = 0.5 * limits.wheel_base_m * np.asarray(omega, dtype=float)
    wheels = np.stack([v - half, v + half], axis=-1)
    peak = np.max(np.abs(wheels), axis=-1, keepdims=True)
    scale = np.minimum(1.0, limits.max_wheel_speed_mps / np.maximum(peak, 1e-12))
    return wheels * scale


def unicycle_step(
    poses: np.ndarray, wheels: np.ndarray, dt_s: float, limits: DriveLimits
) -> np.ndarray:
    """Integrate (N,3) poses one step under (N,2) wheel speeds (clipped to the limit).

    Exact arc integration, so large turn rates do not drift; used by tests and benches as
    the kinematic stand-in for the simulator.
    """
    w = np.clip(wheels, -limits.max_wheel_speed_mps, limits.max_wheel_speed_mps)
    v = 0.5 * (w[:, 0] + w[:, 1])
    omega = (w[:, 1] - w[:, 0]) / limits.wheel_base_m
    theta = poses[:, 2]
    dtheta = omega * dt_s
    small = np.abs(dtheta) < 1e-9
    safe = np.where(small, 1.0, omega)
    dx = np.where(
        small, v * dt_s * np.cos(theta), v / safe * (np.sin(theta + dtheta) - np.sin(theta))
    )
    dy = np.where(
        small, v * dt_s * np.sin(theta), -v / safe * (np.cos(theta + dtheta) - np.cos(theta))
    )
    out = poses.astype(float).copy()
    out[:, 0] += dx
    out[:, 1] += dy
    out[:, 2] = wrap_angle(theta + dtheta)
    return out


@dataclass(frozen=True)
class PDOutput:
    """One tick of :class:`PDController` for N robots."""

    wheels: np.ndarray  # (N,2) left, right (m/s)
    distance_m: np.ndarray  # (N,) to the goal point
    heading_error_rad: np.ndarray  # (N,) to the goal heading (0 where none is asked)
    at_position: np.ndarray  # (N,) bool: within the position tolerance


class PDController:
    """PD law on distance and heading error for N robots, stateful for the D term.

    Far from the goal the heading error is the bearing to the goal (driving backwards where
    ``reverse`` allows and the goal is behind); within the position tolerance it is the
    error to the goal heading, if one is given (NaN: none), and the robot turns in place.
    """

    def __init__(
        self, n_robots: int, limits: DriveLimits | None = None, gains: PDGains | None = None
    ) -> None:
        self.limits = limits or DriveLimits()
        self.gains = gains or PDGains()
        self._previous_error = np.full(n_robots, np.nan)
        self._previous_mode = np.zeros(n_robots, dtype=bool)

    def reset(self) -> None:
        """Forget the derivative history (a new segment, a retargeted goal)."""
        self._previous_error[:] = np.nan

    def __call__(
        self,
        poses: np.ndarray,
        goal_xy: np.ndarray,
        goal_heading: np.ndarray,
        dt_s: float,
        *,
        position_tolerance_m: np.ndarray,
        max_speed_mps: np.ndarray,
        reverse: np.ndarray,
    ) -> PDOutput:
        g = self.gains
        delta = goal_xy - poses[:, :2]
        distance = np.hypot(delta[:, 0], delta[:, 1])
        at_position = distance <= position_tolerance_m
        bearing = wrap_angle(np.arctan2(delta[:, 1], delta[:, 0]) - poses[:, 2])
        backwards = reverse & (np.abs(bearing) > 0.5 * np.pi)
        bearing = np.where(backwards, wrap_angle(bearing + np.pi), bearing)
        has_heading = ~np.isnan(goal_heading)
        heading_error = np.where(
            has_heading, wrap_angle(np.where(has_heading, goal_heading, 0.0) - poses[:, 2]), 0.0
        )
        turning = at_position & has_heading  # final alignment, in place
        error = np.where(turning, heading_error, bearing)
        previous = np.where(self._previous_mode == turning, self._previous_error, np.nan)
        rate = wrap_angle(error - previous) / max(dt_s, 1e-6)
        rate[np.isnan(rate)] = 0.0
        omega = g.k_p_heading * error + g.k_d_heading * rate
        speed = np.minimum(
            np.minimum(max_speed_mps, g.k_p_dist * distance), self.limits.max_wheel_speed_mps
        )
        v = np.where(backwards, -1.0, 1.0) * speed * np.cos(bearing)
        v = np.where(np.abs(bearing) > g.turn_in_place_rad, 0.0, v)
        v = np.where(at_position, 0.0, v)
        omega = np.where(at_position & ~has_heading, 0.0, omega)
        self._previous_error = error
        self._previous_mode = turning
        return PDOutput(
            wheels=wheel_speeds(v, omega, self.limits),
            distance_m=distance,
            heading_error_rad=heading_error,
            at_position=at_position,
        )
