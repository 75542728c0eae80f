"""A simulated human at the joystick: a noisy go-to-point controller per robot.

A person teleoperating small robots reacts late, drives at uneven speeds, wobbles and
overshoots a little. :class:`Teleop` reproduces that from a seed: each robot gets its own
speed factor and a slowly wandering heading bias, and every new command starts after a
reaction delay. Geometry helpers for pushing (support distance of a footprint, detours
around an obstacle) live here too, so the task scripts read as plans.
"""

from __future__ import annotations

import math

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.sim.scene import object_outline

Vec = np.ndarray


def unit(v: Vec) -> Vec:
    """``v`` normalised (zero stays zero)."""
    n = float(np.hypot(v[0], v[1]))
    return v / n if n > 1e-12 else np.zeros(2)


def support(shape: str, size_m: float, pose: Vec, direction: Vec) -> float:
    """How far the footprint reaches from its centre along ``direction`` (unit)."""
    pts = np.array(object_outline(shape, size_m, float(pose[0]), float(pose[1]), float(pose[2])))
    return float(np.max((pts - pose[:2]) @ direction))


def detour(p: Vec, target: Vec, centre: Vec, clear_m: float, far_target_ok: bool = True) -> Vec:
    """``target``, or a waypoint on a circle around ``centre`` when the straight line cuts it.

    ``far_target_ok``: ignore the obstacle when the target lies well beyond it (objects,
    which a push can nudge aside); a robot in the way is always driven round.
    """
    seg = target - p
    length2 = float(seg @ seg)
    t = 0.0 if length2 < 1e-12 else float(np.clip((centre - p) @ seg / length2, 0.0, 1.0))
    closest = p + t * seg
    if float(np.hypot(*(closest - centre))) >= clear_m or (
        far_target_ok
        and float(np.hypot(*(target - centre))) >= float(np.hypot(*(p - centre))) + 0.2
    ):
        return target
    a_p = math.atan2(p[1] - centre[1], p[0] - centre[0])
    a_t = math.atan2(target[1] - centre[1], target[0] - centre[0])
    da = wrap_angle(a_t - a_p)
    if abs(da) < 0.35:
        return target
    step = math.copysign(min(abs(da), 0.9), da)
    r = max(clear_m + 0.015, float(np.hypot(*(p - centre))))
    return centre + r * np.array([math.cos(a_p + step), math.sin(a_p + step)])


class Teleop:
    """Per-robot noisy unicycle controller producing (left, right) wheel speeds."""

    def __init__(
        self,
        n: int,
        rng: np.random.Generator,
        wheel_base_m: float = 0.03,
        max_wheel_mps: float = 0.15,
    ) -> None:
        self.n = n
        self.rng = rng
        self.wheel_base = wheel_base_m
        self.max_wheel = max_wheel_mps
        self.speed_factor = rng.uniform(0.75, 1.0, n)
        self.bias = np.zeros(n)
        self.wobble = rng.uniform(0.03, 0.08, n)
        # How late a person brakes: a high gain arrives fast and overshoots a little.
        self.brake_gain = rng.uniform(1.2, 2.5, n)

    def reaction_delay_s(self) -> float:
        """How long a person takes to start a new command."""
        return float(self.rng.uniform(0.2, 0.7))

    def tick(self) -> None:
        """Advance the wandering heading bias (an Ornstein-Uhlenbeck walk)."""
        self.bias += -0.2 * self.bias + self.wobble * self.rng.normal(0.0, 1.0, self.n)

    def goto(
        self,
        i: int,
        pose: Vec,
        target: Vec,
        speed_mps: float,
        feedforward_mps: float = 0.0,
        tol_m: float = 0.004,
        face: float | None = None,
    ) -> tuple[float, float]:
        """Wheel speeds driving robot ``i`` from ``pose`` to ``target`` (then turn to ``face``)."""
        d = target - pose[:2]
        dist = float(np.hypot(d[0], d[1]))
        if dist < tol_m and feedforward_mps == 0.0:
            if face is None:
                return 0.0, 0.0
            err = wrap_angle(face - float(pose[2]))
            if abs(err) < 0.05:
                return 0.0, 0.0
            w = float(np.clip(3.0 * err, -4.0, 4.0))
            return -w * self.wheel_base / 2, w * self.wheel_base / 2
        err = wrap_angle(math.atan2(d[1], d[0]) - float(pose[2]) + float(self.bias[i]))
        v = min(speed_mps * self.speed_factor[i], self.brake_gain[i] * dist + feedforward_mps)
        v *= max(math.cos(err), 0.0) ** 2
        w = float(np.clip(4.0 * err, -6.0, 6.0))
        return self._wheels(v, w)

    def straight(self, v_mps: float) -> tuple[float, float]:
        """Drive straight forward (or back, if negative)."""
        return v_mps, v_mps

    def _wheels(self, v: float, w: float) -> tuple[float, float]:
        left, right = v - w * self.wheel_base / 2, v + w * self.wheel_base / 2
        over = max(abs(left), abs(right)) / self.max_wheel
        if over > 1.0:  # keep the turn, lose speed: what a person does at the stick's edge
            left, right = left / over, right / over
        return left, right
