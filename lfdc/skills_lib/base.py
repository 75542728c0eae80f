"""The lifecycle every skill follows, PD controller or learned policy alike.

Modelled on py_trees' behaviours: ``setup`` once when the skill is made, ``initialise`` when
a segment starts, ``update`` every control tick, ``terminate`` exactly once when the segment
ends however it ends. Skills never call these on themselves: a
:class:`~lfdc.runtime.skill_runner.SkillRunner` owns the calls, as py_trees' ``tick()`` does.
A PD skill and a SAC skill differ only in ``update``.
"""

from __future__ import annotations

import enum
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np


class Status(enum.Enum):
    """Outcome of one tick of a skill; ``INVALID`` is what ``terminate`` is told when the
    segment was stopped from outside (preempted, timed out by the executor, trial over)."""

    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"
    INVALID = "invalid"


@dataclass(frozen=True)
class Observation:
    """What a skill may look at on one control tick (table frame, SI units)."""

    time_s: float
    robot_poses: Mapping[int, np.ndarray]  # robot id -> (x, y, theta)
    object_poses: Mapping[str, np.ndarray]  # object id -> (x, y, theta)
    robot_velocities: Mapping[int, np.ndarray] = field(default_factory=dict)  # id -> (v, omega)
    proximity_m: Mapping[int, float] = field(default_factory=dict)  # id -> range reading


@dataclass(frozen=True)
class SkillTarget:
    """The planner's answer for one robot in one segment.

    ``position`` and ``heading`` are where the robot should end (table frame). Contact skills
    also name the ``object_id`` they act on; ``params`` carries skill parameters from the task
    file (already in SI units).
    """

    position: np.ndarray
    heading: float | None = None
    tolerance_m: float = 0.01
    heading_tolerance_rad: float | None = None
    object_id: str | None = None
    params: Mapping[str, Any] = field(default_factory=dict)


WheelCommand = tuple[float, float]  # (left, right) wheel speed, m/s


class Skill(ABC):
    """A behaviour that drives one or more robots towards their targets.

    ``failure_reason`` says why the last ``update`` returned FAILURE (one line, for the
    executor's report); a skill sets it whenever it fails.
    """

    skill_id: ClassVar[str]
    failure_reason: str | None = None

    def setup(self, **resources: Any) -> None:  # noqa: B027 - optional hook
        """Load what the skill needs once (its spec, a policy file, robot limits)."""

    @abstractmethod
    def initialise(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        """Start a segment for ``robots`` with their planned ``targets``."""

    def retarget(self, targets: Mapping[int, SkillTarget]) -> None:
        """Replace the targets mid-segment (a moving leader); default: just store them."""
        self.targets = dict(targets)

    @abstractmethod
    def update(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        """One control tick: the status so far and a wheel command per robot."""

    def terminate(self, status: Status) -> None:  # noqa: B027 - optional hook
        """Clean up when the segment ends with ``status``."""
