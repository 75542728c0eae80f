"""From a segment's goal to one :class:`SkillTarget` per robot, through the planners.

A goal in the task file is relative (a ring around whatever the intruder binds to, a line
behind the leader); a :class:`GoalResolver` turns it into table-frame targets for the
robots of the current scene each time the executor asks. Resolvers of goals that move
(``moving``: a line behind a walking leader) are asked again every control tick; the others
once per attempt. ``holds`` is the goal's own condition, judged with the task file's
tolerance, which is looser than the tracking tolerance the skill is given, so a skill that
says it has arrived has met the goal.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from lfdc.dsl.goals import (
    ClearanceGoal,
    FormationLineGoal,
    FormationRingGoal,
    RelativePoseGoal,
)
from lfdc.dsl.graph import Segment
from lfdc.errors import PlanError
from lfdc.runtime.allocation import allocate_slots
from lfdc.runtime.binding import Binding
from lfdc.runtime.planner import (
    ROBOT_RADIUS_M,
    Disc,
    LinePlanner,
    Obstacle,
    RingPlanner,
    footprint_for,
    plan_approach_path,
)
from lfdc.sim.scene import ObjectSpec
from lfdc.skills_lib.base import SkillTarget

# The skill is asked to get this fraction of the goal tolerance close, so that its own
# "arrived" implies the goal condition with margin for the last few millimetres of drift.
TRACKING_FRACTION = 0.5
FACE_TOLERANCE_RAD = 0.2
# A ring re-centres on its target once the target has moved this far from its centre: more
# than a camera's jitter, less than the ring's radial tolerance.
RING_FOLLOW_M = 0.01
# Clearance of approach paths beyond the planner's robot radius (0.022 m): a 4 cm square
# robot reaches 0.028 m from its centre, and it cuts each corner of its path by up to the
# waypoint tolerance (0.02 m), so 5 mm brushes the intruder now and then (1 trial in 100).
PATH_CLEARANCE_M = 0.02
MIN_PATH_CLEARANCE_M = 0.005


@dataclass(frozen=True)
class WorldView:
    """What resolvers may look at on one control tick (table frame, SI units).

    ``object_poses`` holds only objects on the table (an intruder before it appears is
    absent); ``trails`` the recent track (K,2) of every object that moves by itself;
    ``zone_centres`` and ``zone_colours`` each scene zone's centre and colour.
    """

    time_s: float
    robot_poses: Mapping[int, np.ndarray]
    object_poses: Mapping[str, np.ndarray]
    objects: Mapping[str, ObjectSpec]
    table_size: tuple[float, float]
    trails: Mapping[str, np.ndarray] = field(default_factory=dict)
    zone_centres: Mapping[str, np.ndarray] = field(default_factory=dict)
    zone_colours: Mapping[str, str] = field(default_factory=dict)


class GoalResolver(ABC):
    """Turns one segment's goal into per-robot targets; one instance per attempt.

    ``memory`` lives as long as the segment, across its retries: what a goal fixes when the
    segment first starts (the pose a turn is measured from) is kept there.
    """

    moving: bool = False

    def __init__(
        self,
        segment: Segment,
        robots: Sequence[int],
        binding: Binding,
        memory: dict[str, Any] | None = None,
    ) -> None:
        self.segment = segment
        self.robots = list(robots)
        self.binding = binding
        self.memory: dict[str, Any] = {} if memory is None else memory
        self.targets: dict[int, SkillTarget] = {}
        self.goal = segment.goal
        self.prepare()

    def prepare(self) -> None:  # noqa: B027 - optional hook
        """Build what resolving needs once per attempt (a planner)."""

    def scene_object(self, entity: str) -> str:
        """The scene object an entity is bound to."""
        try:
            return self.binding.objects[entity]
        except KeyError:
            raise PlanError(
                f"segment '{self.segment.id}': entity '{entity}' is not bound to a scene object"
            ) from None

    def object_pose(self, view: WorldView, entity: str) -> np.ndarray:
        oid = self.scene_object(entity)
        if oid not in view.object_poses:
            raise PlanError(f"segment '{self.segment.id}': object '{oid}' is not on the table")
        return np.asarray(view.object_poses[oid], dtype=float)

    def zone_of_colour(self, view: WorldView, entity: str, zones_entity: str) -> str:
        """The scene zone, among those ``zones_entity`` stands for, of the object's colour."""
        colour = view.objects[self.scene_object(entity)].colour
        zones = self.binding.zones.get(zones_entity, ())
        match = [z for z in zones if view.zone_colours.get(z) == colour]
        if not match:
            raise PlanError(
                f"segment '{self.segment.id}': no zone of '{zones_entity}' is {colour}, the "
                f"colour of '{entity}'"
            )
        return match[0]

    def obstacles(self, view: WorldView) -> list[Obstacle]:
        """Every object on the table, as something an approach path must go around."""
        out = []
        for oid, pose in view.object_poses.items():
            spec = view.objects[oid]
            out.append(
                Obstacle(
                    (float(pose[0]), float(pose[1]), float(pose[2])),
                    footprint_for(spec.shape, spec.size_m),
                    oid,
                )
            )
        return out

    @abstractmethod
    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        """Targets for every robot of the segment (stored in ``self.targets``)."""

    def errors_m(self, view: WorldView) -> np.ndarray:
        """Each robot's distance from its current target."""
        return np.array(
            [
                float(np.linalg.norm(view.robot_poses[r][:2] - self.targets[r].position[:2]))
                for r in self.robots
            ]
        )

    @property
    def tolerance_m(self) -> float:
        return float(getattr(self.segment.goal, "tolerance_m", 0.02))

    def holds(self, view: WorldView) -> bool:
        """Whether the goal condition holds now."""
        return bool(self.targets) and bool(np.all(self.errors_m(view) <= self.tolerance_m))

    def tracking_tolerance_m(self) -> float:
        return TRACKING_FRACTION * self.tolerance_m


class RingResolver(GoalResolver):
    """``formation_ring``: :class:`RingPlanner` slots, approach paths around the objects.

    The ring follows its target: asked every tick, it keeps its targets (the same object)
    while the target stays within ``RING_FOLLOW_M`` of where the ring was planned, and moves
    the whole ring with it, each robot keeping its slot, once it has gone further.
    """

    moving = True

    goal: FormationRingGoal

    def prepare(self) -> None:
        self.planner = RingPlanner(
            len(self.robots), min_separation_m=max(self.goal.min_separation_m, 0.05)
        )

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        target = self.object_pose(view, self.goal.target)
        planned = self.memory.get("ring_centre")
        if self.targets and planned is not None:
            shift = target[:2] - planned
            if float(np.linalg.norm(shift)) < RING_FOLLOW_M:
                return self.targets  # unchanged: the skill is not retargeted
            return self._follow(view, target, shift)
        self.memory["ring_centre"] = target[:2].copy()
        robot_xy = np.array([view.robot_poses[r][:2] for r in self.robots])
        obstacles = self.obstacles(view)
        plan = self.planner.solve(
            target[:2], self.goal.radius_m, robot_xy, view.table_size, obstacles, self.segment.id
        )
        slots = {r: plan.slots[int(plan.assignment[i])] for i, r in enumerate(self.robots)}
        out = {}
        for i, r in enumerate(self.robots):
            k = int(plan.assignment[i])
            slot = plan.slots[k]
            # Other robots' slots are where they will sit: keep the path off them too.
            others = [robot_obstacle(q, f"robot {o}'s slot") for o, q in slots.items() if o != r]
            waypoints = approach_path(
                view.robot_poses[r], slot, obstacles, others, view.table_size, self.segment.id
            )
            out[r] = SkillTarget(
                position=slot,
                heading=float(plan.headings[k]) if self.goal.face_target else None,
                tolerance_m=self.tracking_tolerance_m(),
                heading_tolerance_rad=FACE_TOLERANCE_RAD if self.goal.face_target else None,
                object_id=self.scene_object(self.goal.target),
                params={"waypoints": waypoints},
            )
        self.targets = out
        return out

    def _follow(
        self, view: WorldView, target: np.ndarray, shift: np.ndarray
    ) -> dict[int, SkillTarget]:
        """The ring moved by ``shift`` with its target: same slots, same headings, new paths."""
        self.memory["ring_centre"] = target[:2].copy()
        obstacles = self.obstacles(view)
        out = {}
        for r, old in self.targets.items():
            slot = np.asarray(old.position, dtype=float) + shift
            waypoints = approach_path(
                view.robot_poses[r], slot, obstacles, (), view.table_size, self.segment.id
            )
            out[r] = replace(old, position=slot, params={"waypoints": waypoints})
        self.targets = out
        return out


class LineResolver(GoalResolver):
    """``formation_line``: slots back along the leader's track, re-solved every tick.

    Robots are matched to slots (nearest the leader first) once, at the first resolve, by
    least total travel; swapping places mid-line would cross the robots' paths.
    """

    moving = True

    goal: FormationLineGoal

    def prepare(self) -> None:
        self.planner = LinePlanner(len(self.robots))
        self.rank: dict[int, int] | None = None

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        leader_id = self.scene_object(self.goal.leader)
        leader = self.object_pose(view, self.goal.leader)
        trail = view.trails.get(leader_id)
        plan = self.planner.solve(
            leader, trail, self.goal.spacing_m, view.table_size, self.segment.id
        )
        if self.rank is None:
            robot_xy = np.array([view.robot_poses[r][:2] for r in self.robots])
            self.rank = allocate_slots(
                self.robots, robot_xy, plan.slots, segment_id=self.segment.id
            )
        # Go around the leader (it pushes whatever is in its way), re-planned every tick.
        obstacles = self.obstacles(view)
        out = {}
        for r in self.robots:
            slot = plan.slots[self.rank[r]]
            waypoints = approach_path(
                view.robot_poses[r], slot, obstacles, (), view.table_size, self.segment.id
            )
            out[r] = SkillTarget(
                position=slot,
                tolerance_m=self.tracking_tolerance_m(),
                object_id=leader_id,
                params={"waypoints": waypoints},
            )
        self.targets = out
        return out

    def tracking_tolerance_m(self) -> float:
        # A follower that stops at the edge of a looser zone lags the leader by that much.
        return min(0.25 * self.tolerance_m, 0.006)


class RelativePoseResolver(GoalResolver):
    """``relative_pose``: an offset in the reference object's frame (same for every robot)."""

    goal: RelativePoseGoal

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        ref = self.object_pose(view, self.goal.reference)
        c, s = math.cos(ref[2]), math.sin(ref[2])
        ox, oy = self.goal.offset_m
        goal = ref[:2] + np.array([c * ox - s * oy, s * ox + c * oy])
        heading = None if self.goal.heading_rad is None else float(ref[2] + self.goal.heading_rad)
        obstacles = self.obstacles(view)
        out = {
            r: SkillTarget(
                position=goal,
                heading=heading,
                tolerance_m=self.tracking_tolerance_m(),
                heading_tolerance_rad=None if heading is None else FACE_TOLERANCE_RAD,
                params={
                    "waypoints": approach_path(
                        view.robot_poses[r], goal, obstacles, (), view.table_size, self.segment.id
                    )
                },
            )
            for r in self.robots
        }
        self.targets = out
        return out


class ClearanceResolver(GoalResolver):
    """``clearance``: get ``distance_m`` clear of the reference object (detach, retreat)."""

    goal: ClearanceGoal

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        ref = self.object_pose(view, self.goal.reference)
        oid = self.scene_object(self.goal.reference)
        out = {}
        for r in self.robots:
            p = np.asarray(view.robot_poses[r], dtype=float)
            away = p[:2] - ref[:2]
            norm = float(np.linalg.norm(away)) or 1.0
            out[r] = SkillTarget(
                position=ref[:2] + self.goal.distance_m * away / norm,
                tolerance_m=0.01,
                object_id=oid,
                params={
                    "clearance_m": self.goal.distance_m,
                    "distance_m": self.goal.distance_m,
                    "table_size": view.table_size,
                },
            )
        self.targets = out
        return out

    def holds(self, view: WorldView) -> bool:
        ref = self.object_pose(view, self.goal.reference)
        d = [float(np.linalg.norm(view.robot_poses[r][:2] - ref[:2])) for r in self.robots]
        return min(d) >= self.goal.distance_m - 0.01


def robot_obstacle(xy: np.ndarray, name: str) -> Obstacle:
    """A robot's footprint (its planning disc) at ``xy``, for paths to keep off."""
    return Obstacle((float(xy[0]), float(xy[1]), 0.0), Disc(ROBOT_RADIUS_M), name)


def approach_path(
    start_pose: np.ndarray,
    goal_xy: np.ndarray,
    obstacles: Sequence[Obstacle],
    soft_obstacles: Sequence[Obstacle],
    table_size: tuple[float, float],
    segment_id: str,
) -> np.ndarray:
    """Waypoints around ``obstacles`` and, where a path exists, ``soft_obstacles`` too.

    Falls back to the straight line when no path clears even the hard obstacles (a robot
    already touching one): the skill's stall check and the executor's watchdog take over.
    """
    path = try_approach_path(start_pose, goal_xy, obstacles, soft_obstacles, table_size, segment_id)
    return path if path is not None else np.asarray(goal_xy, dtype=float).reshape(1, 2)


def try_approach_path(
    start_pose: np.ndarray,
    goal_xy: np.ndarray,
    obstacles: Sequence[Obstacle],
    soft_obstacles: Sequence[Obstacle],
    table_size: tuple[float, float],
    segment_id: str,
) -> np.ndarray | None:
    """:func:`approach_path`'s waypoints, or None where no path clears the hard obstacles."""
    for clearance in (PATH_CLEARANCE_M, MIN_PATH_CLEARANCE_M):
        for obs in ([*obstacles, *soft_obstacles], list(obstacles)):
            try:
                return plan_approach_path(
                    start_pose, goal_xy, obs, table_size, clearance_m=clearance,
                    segment_id=segment_id,
                )  # fmt: skip
            except PlanError:
                continue
    return None


__all__ = [
    "ClearanceResolver",
    "GoalResolver",
    "LineResolver",
    "RelativePoseResolver",
    "RingResolver",
    "WorldView",
    "approach_path",
    "robot_obstacle",
    "try_approach_path",
]
