"""``check_skill``: does a skill keep the lifecycle's contract? Gymnasium's env checker for skills.

Runs the skill through initialise, a few updates on a kinematic stand-in of the robots
(:func:`~lfdc.skills_lib.drive.unicycle_step`), a retarget and terminate, and raises
:class:`SkillCheckError` naming the first broken rule: a status that is not a
:class:`Status`, a robot without a command, a command that is not two finite wheel speeds
within the drive limits, a FAILURE without ``failure_reason``, or two identical runs that
command differently (skills must be deterministic).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from lfdc.errors import LfdcError
from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand
from lfdc.skills_lib.drive import DriveLimits, unicycle_step

CHECK_TICKS = 30
CHECK_DT_S = 4 / 60  # the executor's control period
# A little slack on the wheel limit for floating-point rounding in the skills' scaling.
SPEED_SLACK_MPS = 1e-9


class SkillCheckError(LfdcError, AssertionError):
    """A skill broke the lifecycle's contract."""


def check_targets() -> dict[int, SkillTarget]:
    """Targets for two robots that every PD skill accepts: a point and heading, an object
    to act on, and each skill's parameters (waypoints, distances, the table)."""
    params = {
        "waypoints": np.array([[0.30, 0.22]]),
        "distance_m": 0.03,
        "clearance_m": 0.08,
        "table_size": (0.8, 0.6),
    }
    return {
        0: SkillTarget(np.array([0.34, 0.26]), math.pi / 2, 0.01, 0.2, "box", params),
        1: SkillTarget(np.array([0.46, 0.26]), math.pi / 2, 0.01, 0.2, "box", params),
    }


def _observation(
    t: float, poses: np.ndarray, robots: list[int], objects: Mapping[str, np.ndarray]
) -> Observation:
    return Observation(
        time_s=t,
        robot_poses={r: poses[i].copy() for i, r in enumerate(robots)},
        object_poses=dict(objects),
        robot_velocities={r: np.zeros(2) for r in robots},
        proximity_m={r: 0.1 for r in robots},
    )


def _rollout(
    skill: Skill,
    targets: Mapping[int, SkillTarget],
    objects: Mapping[str, np.ndarray],
    limits: DriveLimits,
) -> list[dict[int, WheelCommand]]:
    robots = sorted(targets)
    poses = np.array([[0.25 + 0.2 * k, 0.12, 0.3 * k] for k in range(len(robots))], dtype=float)
    skill.initialise(robots, targets)
    history = []
    for k in range(CHECK_TICKS):
        status, commands = skill.update(_observation(k * CHECK_DT_S, poses, robots, objects))
        name = type(skill).__name__
        if not isinstance(status, Status) or status is Status.INVALID:
            raise SkillCheckError(
                f"{name}.update returned status {status!r}, not RUNNING/SUCCESS/FAILURE"
            )
        if set(commands) != set(robots):
            raise SkillCheckError(
                f"{name}.update commanded robots {sorted(commands)}, not {robots}"
            )
        wheels = np.zeros((len(robots), 2))
        for i, r in enumerate(robots):
            command = commands[r]
            if len(command) != 2 or not all(math.isfinite(float(v)) for v in command):
                raise SkillCheckError(f"{name}.update gave robot {r} the command {command!r}")
            if max(abs(float(v)) for v in command) > limits.max_wheel_speed_mps + SPEED_SLACK_MPS:
                raise SkillCheckError(
                    f"{name}.update drove robot {r} at {command!r}, beyond the "
                    f"{limits.max_wheel_speed_mps} m/s wheel limit"
                )
            wheels[i] = command
        if status is Status.FAILURE and not skill.failure_reason:
            raise SkillCheckError(f"{name} failed without saying why (failure_reason is empty)")
        history.append(dict(commands))
        poses = unicycle_step(poses, wheels, CHECK_DT_S, limits)
    skill.retarget(targets)
    skill.terminate(Status.INVALID)
    return history


def check_skill(
    skill: Skill,
    targets: Mapping[int, SkillTarget] | None = None,
    objects: Mapping[str, np.ndarray] | None = None,
    limits: DriveLimits | None = None,
) -> None:
    """Raise :class:`SkillCheckError` if ``skill`` breaks the contract of
    :class:`~lfdc.skills_lib.base.Skill`; ``targets`` and ``objects`` default to a two-robot
    scene every PD skill accepts (a learned skill passes the targets its goal gives)."""
    if not isinstance(skill, Skill):
        raise SkillCheckError(f"{type(skill).__name__} is not a lfdc Skill")
    if not getattr(skill, "skill_id", ""):
        raise SkillCheckError(f"{type(skill).__name__} has no skill_id")
    targets = targets if targets is not None else check_targets()
    objects = objects if objects is not None else {"box": np.array([0.40, 0.34, 0.0])}
    limits = limits or DriveLimits()
    first = _rollout(skill, targets, objects, limits)
    second = _rollout(skill, targets, objects, limits)
    if first != second:
        k = next(i for i, (a, b) in enumerate(zip(first, second, strict=True)) if a != b)
        raise SkillCheckError(
            f"{type(skill).__name__} is not deterministic: two identical runs differ at tick {k}"
        )


__all__ = ["SkillCheckError", "check_skill", "check_targets"]
