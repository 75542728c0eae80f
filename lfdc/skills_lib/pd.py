"""The four apriori skills of the paper as PD controllers: approach, move to contact,
detach and retreat.

Each drives its robots with the shared vectorised :class:`PDController` and differs only in
where the goal is and when it is reached. All of them fail cleanly on a stall: a robot that
makes no progress (distance plus a little heading error) for ``stall_time_s`` ends the
segment with FAILURE, so a blocked robot never hangs the executor (which also has its own
timeout). A robot that has reached its goal stops and stays done for the segment.

Skill parameters come in ``SkillTarget.params`` (SI units):

* approach: ``waypoints`` (K,2) from :func:`plan_approach_path` to follow first (a last
  waypoint equal to the goal is dropped), ``waypoint_tolerance_m`` (0.02), ``speed_mps``.
* move_to_contact: ``speed_mps`` (0.03), ``contact_range_m`` (0.002, compared with the
  proximity reading), ``object_moved_m`` (0.003), ``contact_slack_m`` (0.02: a robot that
  stalls this close to the contact point is pressing on the object), ``contact_stall_s``.
* detach: ``distance_m`` (0.03) to back off, straight back from the pose at the first tick
  along ``target.heading`` (the push heading) or the robot's heading.
* retreat: ``clearance_m`` with ``target.object_id``: go to that distance from the object,
  straight away from it; otherwise to ``target.position``. ``allow_reverse`` (True),
  ``table_size`` (clip the goal a robot radius inside).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from lfdc.robot import DEFAULT_ROBOT
from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand
from lfdc.skills_lib.drive import DriveLimits, PDController, PDGains

NOMINAL_DT_S = 1.0 / 60.0
# Metres of progress one radian of heading error is worth for stall detection: turning in
# place towards the goal counts as progress.
_HEADING_PROGRESS_M_PER_RAD = 0.01


class PDSkill(Skill):
    """Shared tick loop: goals per robot -> PD wheel commands, success and stall checks."""

    skill_id: ClassVar[str]
    default_speed_mps: ClassVar[float] = 0.15
    default_reverse: ClassVar[bool] = False

    def __init__(self) -> None:
        self.limits = DriveLimits()
        self.gains = PDGains()
        self.stall_time_s = 1.5
        self.stall_progress_m = 0.002
        self.robots: list[int] = []
        self.targets: dict[int, SkillTarget] = {}
        self.failure_reason: str | None = None

    def setup(
        self,
        *,
        limits: DriveLimits | None = None,
        gains: PDGains | None = None,
        stall_time_s: float | None = None,
        stall_progress_m: float | None = None,
        **_: Any,
    ) -> None:
        """Robot limits, gains and stall detection; other resources are ignored."""
        self.limits = limits or self.limits
        self.gains = gains or self.gains
        self.stall_time_s = self.stall_time_s if stall_time_s is None else stall_time_s
        self.stall_progress_m = (
            self.stall_progress_m if stall_progress_m is None else stall_progress_m
        )

    # -- lifecycle --------------------------------------------------------------------------
    def initialise(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        missing = [r for r in robots if r not in targets]
        if missing:
            raise ValueError(f"{self.skill_id}: no target for robots {missing}")
        self.robots = list(robots)
        self.targets = {r: targets[r] for r in robots}
        n = len(self.robots)
        self._controller = PDController(n, self.limits, self.gains)
        self._done = np.zeros(n, dtype=bool)
        self._best_progress = np.full(n, np.inf)
        self._best_time = np.full(n, np.nan)
        self._last_time: float | None = None
        self._last_poses = np.full((n, 3), np.nan)
        self._started = False
        self.failure_reason = None
        self._load_targets()

    def retarget(self, targets: Mapping[int, SkillTarget]) -> None:
        """New goals mid-segment (a moving leader): keep done flags off, restart stall timers."""
        self.targets.update({r: targets[r] for r in self.robots if r in targets})
        self._load_targets()
        self._done[:] = False
        self._best_progress[:] = np.inf
        self._controller.reset()

    def _load_targets(self) -> None:
        t = [self.targets[r] for r in self.robots]
        self._goal_xy = np.array([np.asarray(x.position, dtype=float)[:2] for x in t])
        self._goal_heading = np.array([np.nan if x.heading is None else x.heading for x in t])
        self._tolerance = np.array([x.tolerance_m for x in t])
        self._heading_tolerance = np.array(
            [np.inf if x.heading_tolerance_rad is None else x.heading_tolerance_rad for x in t]
        )
        self._speed = np.array(
            [min(float(x.params.get("speed_mps", self.default_speed_mps)), 1e3) for x in t]
        )
        self._reverse = np.array(
            [bool(x.params.get("allow_reverse", self.default_reverse)) for x in t]
        )

    def _poses(self, observation: Observation) -> tuple[np.ndarray, np.ndarray]:
        seen = np.array([r in observation.robot_poses for r in self.robots])
        for i, r in enumerate(self.robots):
            if seen[i]:
                self._last_poses[i] = np.asarray(observation.robot_poses[r], dtype=float)[:3]
        return self._last_poses.copy(), seen

    def update(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        now = float(observation.time_s)
        dt = NOMINAL_DT_S if self._last_time is None else now - self._last_time
        dt = dt if dt > 0.0 else NOMINAL_DT_S
        self._last_time = now
        poses, seen = self._poses(observation)
        known = ~np.isnan(poses[:, 0])
        if not self._started and known.all():
            self._on_start(observation, poses)
            self._started = True
        if not self._started:
            return Status.RUNNING, {r: (0.0, 0.0) for r in self.robots}
        goal_xy, goal_heading, tolerance = self._current_goals(observation, poses)
        out = self._controller(
            poses,
            goal_xy,
            goal_heading,
            dt,
            position_tolerance_m=tolerance,
            max_speed_mps=self._speed,
            reverse=self._reverse,
        )
        heading_ok = np.isnan(goal_heading) | (
            np.abs(out.heading_error_rad) <= self._heading_tolerance
        )
        reached = self._reached(observation, poses, out.at_position & heading_ok, out.distance_m)
        self._done |= reached & seen
        wheels = np.where(self._done[:, None] | ~seen[:, None], 0.0, out.wheels)
        progress = out.distance_m + _HEADING_PROGRESS_M_PER_RAD * np.abs(
            np.where(out.at_position, out.heading_error_rad, 0.0)
        )
        missed = self._missed(observation, poses) & ~self._done
        if missed.any():
            bad = [self.robots[i] for i in np.flatnonzero(missed)]
            self.failure_reason = f"{self.skill_id}: robots {bad}: {self._missed_reason}"
            return Status.FAILURE, {r: (0.0, 0.0) for r in self.robots}
        stalled = self._stalled(now, progress)
        commands = {
            r: (float(wheels[i, 0]), float(wheels[i, 1])) for i, r in enumerate(self.robots)
        }
        if stalled.any():
            stuck = [self.robots[i] for i in np.flatnonzero(stalled)]
            zero = {r: (0.0, 0.0) for r in self.robots}
            if self._on_stall(observation, poses, stalled) is Status.SUCCESS:
                for i in np.flatnonzero(self._done):
                    commands[self.robots[i]] = (0.0, 0.0)
                return self._status(), commands
            limit = float(self._stall_limit()[stalled].max())
            self.failure_reason = (
                f"{self.skill_id}: robots {stuck} made no progress for {limit:.2f} s (blocked?)"
            )
            return Status.FAILURE, zero
        return self._status(), commands

    def _status(self) -> Status:
        return Status.SUCCESS if self._done.all() else Status.RUNNING

    def _stalled(self, now: float, progress: np.ndarray) -> np.ndarray:
        better = progress < self._best_progress - self.stall_progress_m
        first = np.isinf(self._best_progress)
        self._best_progress = np.where(better, progress, self._best_progress)
        self._best_time = np.where(better | first, now, self._best_time)
        return ~self._done & (now - self._best_time > self._stall_limit())

    def _stall_limit(self) -> np.ndarray:
        return np.full(len(self.robots), self.stall_time_s)

    # -- hooks the skills override ------------------------------------------------------------
    def _on_start(self, observation: Observation, poses: np.ndarray) -> None:
        """Freeze anything that depends on where the robots were at the first tick."""

    def _current_goals(
        self, observation: Observation, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._goal_xy, self._goal_heading, self._tolerance

    def _reached(
        self,
        observation: Observation,
        poses: np.ndarray,
        at_goal: np.ndarray,
        distance_m: np.ndarray,
    ) -> np.ndarray:
        return at_goal

    def _on_stall(self, observation: Observation, poses: np.ndarray, stalled: np.ndarray) -> Status:
        """A stall is a failure unless the skill says otherwise (pressing on an object)."""
        return Status.FAILURE

    _missed_reason = ""

    def _missed(self, observation: Observation, poses: np.ndarray) -> np.ndarray:
        """Robots that can no longer succeed (set ``_missed_reason``); default none."""
        return np.zeros(len(self.robots), dtype=bool)


class Approach(PDSkill):
    """Drive to a target zone point, through planned waypoints, with an optional final heading."""

    skill_id: ClassVar[str] = "approach"

    def _load_targets(self) -> None:
        super()._load_targets()
        self._waypoints: list[np.ndarray] = []
        for i, r in enumerate(self.robots):
            params = self.targets[r].params
            wp = np.asarray(params.get("waypoints", np.empty((0, 2))), dtype=float).reshape(-1, 2)
            if len(wp) and np.linalg.norm(wp[-1] - self._goal_xy[i]) < 1e-6:
                wp = wp[:-1]
            self._waypoints.append(wp)
        self._waypoint_index = np.zeros(len(self.robots), dtype=int)
        self._waypoint_tolerance = np.array(
            [float(self.targets[r].params.get("waypoint_tolerance_m", 0.02)) for r in self.robots]
        )

    def _current_goals(
        self, observation: Observation, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        goal_xy = self._goal_xy.copy()
        heading = self._goal_heading.copy()
        tolerance = self._tolerance.copy()
        for i, wp in enumerate(self._waypoints):
            k = self._waypoint_index[i]
            while (
                k < len(wp) and np.linalg.norm(wp[k] - poses[i, :2]) <= self._waypoint_tolerance[i]
            ):
                k += 1
                self._best_progress[i] = np.inf  # a new leg: restart the stall timer
            self._waypoint_index[i] = k
            if k < len(wp):
                goal_xy[i], heading[i], tolerance[i] = wp[k], np.nan, self._waypoint_tolerance[i]
        return goal_xy, heading, tolerance

    def _reached(
        self,
        observation: Observation,
        poses: np.ndarray,
        at_goal: np.ndarray,
        distance_m: np.ndarray,
    ) -> np.ndarray:
        lens = np.array([len(w) for w in self._waypoints])
        return at_goal & (self._waypoint_index >= lens)


class MoveToContact(PDSkill):
    """Creep forwards along the push heading until touching the object at the contact point.

    ``target.position`` is the robot centre at contact, ``target.heading`` the push heading
    (default: facing the contact point from the start). Contact is any of: the proximity
    reading within ``contact_range_m``; the object has moved; the robot stalls within
    ``contact_slack_m`` of the contact point (pressing on it); or, for a robot without a
    proximity reading, the contact point reached along the heading. A robot with a reading
    that passes the contact point by ``contact_slack_m`` without touching fails: the object
    is not where the planner thought.
    """

    skill_id: ClassVar[str] = "move_to_contact"
    default_speed_mps: ClassVar[float] = 0.03
    _LOOKAHEAD_M = 0.03
    _missed_reason = "passed the contact point without touching the object"

    def _on_start(self, observation: Observation, poses: np.ndarray) -> None:
        missing = np.isnan(self._goal_heading)
        delta = self._goal_xy - poses[:, :2]
        self._goal_heading = np.where(
            missing, np.arctan2(delta[:, 1], delta[:, 0]), self._goal_heading
        )
        self._push_dir = np.stack([np.cos(self._goal_heading), np.sin(self._goal_heading)], axis=1)
        self._object_start: dict[str, np.ndarray] = {}
        for r in self.robots:
            oid = self.targets[r].object_id
            if oid is not None and oid in observation.object_poses:
                self._object_start[oid] = np.asarray(observation.object_poses[oid], dtype=float)[:2]

    def _param(self, name: str, default: float) -> np.ndarray:
        return np.array([float(self.targets[r].params.get(name, default)) for r in self.robots])

    def _current_goals(
        self, observation: Observation, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Aim a little past the contact point so the robot keeps creeping into contact.
        aim = self._goal_xy + self._LOOKAHEAD_M * self._push_dir
        return aim, np.full(len(self.robots), np.nan), np.zeros(len(self.robots))

    def _remaining_m(self, poses: np.ndarray) -> np.ndarray:
        return np.sum((self._goal_xy - poses[:, :2]) * self._push_dir, axis=1)

    def _reached(
        self,
        observation: Observation,
        poses: np.ndarray,
        at_goal: np.ndarray,
        distance_m: np.ndarray,
    ) -> np.ndarray:
        remaining = self._remaining_m(poses)
        touching = remaining <= self._tolerance
        contact_range = self._param("contact_range_m", 0.002)
        moved_limit = self._param("object_moved_m", 0.003)
        slack = self._param("contact_slack_m", 0.02)
        for i, r in enumerate(self.robots):
            reading = observation.proximity_m.get(r)
            if reading is not None:
                # A reading says whether we touch; the planned point is only a guess, good to
                # the slack: a reading further out is another object brushed on the way
                # (colour sorting's neighbours), not this one.
                touching[i] = reading <= contact_range[i] and remaining[i] <= slack[i]
            oid = self.targets[r].object_id
            start = self._object_start.get(oid) if oid is not None else None
            if start is not None and oid is not None and oid in observation.object_poses:
                now_xy = np.asarray(observation.object_poses[oid], dtype=float)[:2]
                # The object moving says this robot touches it only if it is at its contact
                # point (a partner's push moves it too).
                if np.linalg.norm(now_xy - start) > moved_limit[i] and remaining[i] <= slack[i]:
                    touching[i] = True
        return touching

    def _stall_limit(self) -> np.ndarray:
        return self._param("contact_stall_s", min(self.stall_time_s, 0.5))

    def _missed(self, observation: Observation, poses: np.ndarray) -> np.ndarray:
        sensed = np.array([r in observation.proximity_m for r in self.robots])
        return sensed & (self._remaining_m(poses) < -self._param("contact_slack_m", 0.02))

    def _on_stall(self, observation: Observation, poses: np.ndarray, stalled: np.ndarray) -> Status:
        pressing = stalled & (self._remaining_m(poses) <= self._param("contact_slack_m", 0.02))
        self._done |= pressing
        return Status.SUCCESS if not (stalled & ~pressing).any() else Status.FAILURE


class Detach(PDSkill):
    """Back straight off the contact by ``distance_m`` (reversing, keeping the heading)."""

    skill_id: ClassVar[str] = "detach"
    default_speed_mps: ClassVar[float] = 0.05
    default_reverse: ClassVar[bool] = True

    def _on_start(self, observation: Observation, poses: np.ndarray) -> None:
        heading = np.where(np.isnan(self._goal_heading), poses[:, 2], self._goal_heading)
        distance = np.array(
            [float(self.targets[r].params.get("distance_m", 0.03)) for r in self.robots]
        )
        back = np.stack([np.cos(heading), np.sin(heading)], axis=1)
        self._goal_xy = poses[:, :2] - distance[:, None] * back
        self._goal_heading = np.full(len(self.robots), np.nan)


class Retreat(PDSkill):
    """Withdraw from the object to ``clearance_m`` from it, or to ``target.position``."""

    skill_id: ClassVar[str] = "retreat"
    default_reverse: ClassVar[bool] = True

    def _on_start(self, observation: Observation, poses: np.ndarray) -> None:
        self._away = np.full((len(self.robots), 2), np.nan)
        for i, r in enumerate(self.robots):
            target = self.targets[r]
            oid = target.object_id
            if (
                oid is not None
                and "clearance_m" in target.params
                and oid in observation.object_poses
            ):
                centre = np.asarray(observation.object_poses[oid], dtype=float)[:2]
                d = poses[i, :2] - centre
                norm = float(np.linalg.norm(d))
                self._away[i] = (
                    d / norm
                    if norm > 1e-9
                    else -np.array([math.cos(poses[i, 2]), math.sin(poses[i, 2])])
                )
        self._update_goals(observation)

    def _update_goals(self, observation: Observation) -> None:
        for i, r in enumerate(self.robots):
            target = self.targets[r]
            oid = target.object_id
            if (
                oid is not None
                and not np.isnan(self._away[i, 0])
                and oid in observation.object_poses
            ):
                centre = np.asarray(observation.object_poses[oid], dtype=float)[:2]
                self._goal_xy[i] = centre + float(target.params["clearance_m"]) * self._away[i]
            table = target.params.get("table_size")
            if table is not None:
                lo = DEFAULT_ROBOT.planning_radius_m  # a robot's footprint inside the table
                self._goal_xy[i] = np.clip(self._goal_xy[i], lo, np.asarray(table, float) - lo)

    def _current_goals(
        self, observation: Observation, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self._update_goals(observation)
        return self._goal_xy, self._goal_heading, self._tolerance


PD_SKILLS: tuple[type[PDSkill], ...] = (
    Approach,
    MoveToContact,
    Detach,
    Retreat,
)

__all__ = [
    "PD_SKILLS",
    "Approach",
    "Detach",
    "MoveToContact",
    "PDSkill",
    "Retreat",
]
