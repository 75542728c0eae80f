"""Resolvers of the contact tasks' goals: where pushers touch an object, and where the object
must end.

``contact`` goals go through the contact planner (:mod:`lfdc.runtime.planner.contact`): for a
push, the face opposite the direction to the ``toward`` entity (the goal zone); for a turn,
opposite corners of the longest pair of faces. With ``standoff_m`` the targets are the
pre-contact points (the approach skill stops there, facing the face); without, the contact
points themselves (move-to-contact drives straight in). Robots take the contacts that cost
the least total travel, so the approach and the contact segment agree on who goes where.

``object_pose`` goals are about the object, not the robots: the target given to the (learned)
skill carries the object's goal in ``params`` (``object_goal_xy``, ``object_goal_theta``,
tolerances, the table), fixed when the segment starts and kept across its retries, so a
half turn is always measured from where the object was when turning began.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.dsl.goals import ContactGoal, ObjectPoseGoal, ZoneByAttributeGoal
from lfdc.errors import PlanError
from lfdc.robot import DEFAULT_ROBOT
from lfdc.runtime.allocation import allocate_slots
from lfdc.runtime.goals import (
    FACE_TOLERANCE_RAD,
    GoalResolver,
    WorldView,
    approach_path,
    robot_obstacle,
    try_approach_path,
)
from lfdc.runtime.planner import (
    ROBOT_RADIUS_M,
    ContactPlan,
    Obstacle,
    footprint_for,
    plan_push_contacts,
    plan_rotate_contacts,
)
from lfdc.skills_lib.base import SkillTarget

# How close an approach must come to its pre-contact point: the contact skill then drives
# in along the face normal from wherever within this the robot stopped.
PRECONTACT_TOLERANCE_M = 0.01
# A robot at its contact point may stand this far off it (it stops where it touches).
CONTACT_TOLERANCE_M = 0.02
# Turning pushers press this fraction of the object's side in from its corners: the longest
# lever that still bears on the face (the demonstrators' and the learned skill's; at a robot
# radius in, the pushing prior turned 7 of 30 boxes, from here 22 of 30).
ROTATE_CORNER_INSET = 0.08
# A robot comes in to its pre-contact point straight along the face normal from this far out.
ENTRY_M = 0.05
# Neighbours at their pre-contact points stand at least this far apart, so each can turn in
# place to face the object (a square robot sweeps its half-diagonal): the robot's diagonal
# plus a margin. Move-to-contact closes in on the (nearer) contact points as it creeps in.
PRECONTACT_PITCH_M = DEFAULT_ROBOT.size_m * math.sqrt(2) + 0.006
# A waiting robot of another role is an obstacle to the approach path unless it stands this
# close to the robot's own spot (then no path could reach the spot; the right of way sorts
# them out).
WAITING_CLEAR_M = 2 * DEFAULT_ROBOT.size_m
# A contact spot is crowded closer than this to the table's edge, or than another object's
# circumradius plus a turning robot's half-diagonal plus CROWD_MARGIN_M to its centre.
CROWD_EDGE_M = DEFAULT_ROBOT.size_m
ROBOT_HALF_DIAGONAL_M = DEFAULT_ROBOT.size_m / math.sqrt(2)
CROWD_MARGIN_M = 0.005


class ContactResolver(GoalResolver):
    """``contact``: the planner's (pre-)contact points, one per robot, facing the object."""

    goal: ContactGoal

    @property
    def tolerance_m(self) -> float:
        return PRECONTACT_TOLERANCE_M * 2 if self.goal.standoff_m > 0 else CONTACT_TOLERANCE_M

    def _toward_xy(self, view: WorldView) -> np.ndarray:
        toward = self.goal.toward
        if toward is None:
            raise PlanError(f"segment '{self.segment.id}': a push contact needs 'toward' (a zone)")
        zones = self.binding.zones.get(toward)
        if zones:
            zone = (
                zones[0] if len(zones) == 1 else self.zone_of_colour(view, self.goal.object, toward)
            )
            return np.asarray(view.zone_centres[zone], dtype=float)
        return self.object_pose(view, toward)[:2]

    def plan(self, view: WorldView) -> ContactPlan:
        oid = self.scene_object(self.goal.object)
        pose = self.object_pose(view, self.goal.object)
        spec = view.objects[oid]
        footprint = footprint_for(spec.shape, spec.size_m)
        standoff = self.goal.standoff_m
        if self.goal.mode == "rotate":
            return self._rotate_plan(view, pose, footprint, spec.size_m)
        return plan_push_contacts(
            pose, footprint, len(self.robots), goal_xy=self._toward_xy(view),
            standoff_m=standoff, segment_id=self.segment.id,
            # One pusher may take a side face (its prior steers); a team keeps the rear one.
            crowded=self._crowded(view, oid) if len(self.robots) == 1 else None,
        )  # fmt: skip

    def _crowded(self, view: WorldView, oid: str) -> Callable[[np.ndarray], bool]:
        """Whether a robot centre at a point would stand in another object's way or at the
        table's edge (colour sorting's objects stand a few centimetres apart)."""
        others = [
            (
                np.asarray(view.object_poses[o][:2], dtype=float),
                footprint_for(spec.shape, spec.size_m).bounding_radius_m,
            )
            for o, spec in view.objects.items()
            if o != oid and o in view.object_poses
        ]
        w, h = view.table_size

        def crowded(xy: np.ndarray) -> bool:
            if not (CROWD_EDGE_M <= xy[0] <= w - CROWD_EDGE_M):
                return True
            if not (CROWD_EDGE_M <= xy[1] <= h - CROWD_EDGE_M):
                return True
            return any(
                float(np.linalg.norm(xy - c)) < r + ROBOT_HALF_DIAGONAL_M + CROWD_MARGIN_M
                for c, r in others
            )

        return crowded

    def _rotate_plan(
        self, view: WorldView, pose: np.ndarray, footprint: Any, size_m: float
    ) -> ContactPlan:
        """The turn's contacts. A square box's two pairs of faces turn it equally well, and
        a camera may report its heading a quarter turn off from one frame to the next: the
        pair nearest the robots is planned, so move-to-contact keeps the faces the approach
        went to (it planned the other pair and failed at once before)."""
        return plan_rotate_contacts(
            pose,
            footprint,
            n_robots=len(self.robots),
            standoff_m=self.goal.standoff_m,
            corner_inset_m=ROTATE_CORNER_INSET * size_m,
            segment_id=self.segment.id,
            near_xy=np.array([view.robot_poses[r][:2] for r in self.robots]),
        )

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        plan = self.plan(view)
        points = plan.contact_xy if self.goal.standoff_m <= 0 else spread(plan.precontact_xy)
        robot_xy = np.array([view.robot_poses[r][:2] for r in self.robots])
        slot_of = allocate_slots(self.robots, robot_xy, points, segment_id=self.segment.id)
        oid = self.scene_object(self.goal.object)
        obstacles = self.obstacles(view)
        out = {}
        for r in self.robots:
            k = slot_of[r]
            params: dict[str, Any] = {}
            if self.goal.standoff_m > 0:  # around the object, and off the others' spots
                others = (
                    [  # the others' spots, and robots of other roles where they wait
                        robot_obstacle(points[slot_of[o]], f"robot {o}'s spot")
                        for o in self.robots
                        if o != r
                    ]
                    + [
                        robot_obstacle(q, f"robot {o}")
                        for o, q in view.robot_poses.items()
                        if o not in self.robots
                        and np.linalg.norm(q[:2] - points[k]) > WAITING_CLEAR_M
                    ]
                )
                params["waypoints"] = self._entry_path(
                    view, r, points[k], plan.face_normals[k], obstacles, others
                )
            out[r] = SkillTarget(
                position=points[k],
                heading=float(plan.headings[k]),
                tolerance_m=PRECONTACT_TOLERANCE_M if self.goal.standoff_m > 0 else 0.003,
                heading_tolerance_rad=FACE_TOLERANCE_RAD,
                object_id=oid,
                params=params,
            )
        self.targets = out
        return out

    def _entry_path(
        self,
        view: WorldView,
        robot: int,
        spot: np.ndarray,
        normal: np.ndarray,
        obstacles: list[Obstacle],
        others: list[Obstacle],
    ) -> np.ndarray:
        """A path that ends coming straight in along the face normal, from ``ENTRY_M`` out,
        so a robot never cuts across its neighbour's spot beside it on the same face."""
        entry = spot + ENTRY_M * np.asarray(normal, dtype=float)
        w, h = view.table_size
        inside = ROBOT_RADIUS_M <= entry[0] <= w - ROBOT_RADIUS_M and (
            ROBOT_RADIUS_M <= entry[1] <= h - ROBOT_RADIUS_M
        )
        start = view.robot_poses[robot]
        if inside:  # the entry may be crowded (colour sorting): then the spot itself
            path = try_approach_path(
                start, entry, obstacles, others, view.table_size, self.segment.id
            )
            if path is not None:
                return np.vstack([path, spot[None, :]])
        return approach_path(start, spot, obstacles, others, view.table_size, self.segment.id)


def spread(points: np.ndarray, pitch_m: float = PRECONTACT_PITCH_M) -> np.ndarray:
    """Points on one line (a face's pre-contact points) moved apart about their centre until
    neighbours are at least ``pitch_m`` apart."""
    if len(points) < 2:
        return points
    centre = points.mean(axis=0)
    offsets = points - centre
    gaps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    scale = max(1.0, pitch_m / max(float(gaps.min()), 1e-9))
    return centre + scale * offsets


class ObjectPoseResolver(GoalResolver):
    """``object_pose``: the object's goal, relative to a zone or to its own start pose."""

    goal: ObjectPoseGoal

    @property
    def tolerance_m(self) -> float:
        return self.goal.position_tolerance_m

    def object_goal(self, view: WorldView) -> tuple[np.ndarray, float | None]:
        """(goal xy, goal heading or None), fixed at the segment's first attempt."""
        if "object_goal" in self.memory:
            return self.memory["object_goal"]  # type: ignore[no-any-return]
        goal, pose = self.goal, self.object_pose(view, self.goal.object)
        zones = self.binding.zones.get(goal.reference)
        if goal.reference == goal.object:
            c, s = math.cos(pose[2]), math.sin(pose[2])
            ox, oy = goal.offset_m
            xy = pose[:2] + np.array([c * ox - s * oy, s * ox + c * oy])
        elif zones:
            if len(zones) > 1:
                raise PlanError(
                    f"segment '{self.segment.id}': '{goal.reference}' stands for {len(zones)} "
                    "zones; an object pose is relative to one"
                )
            xy = np.asarray(view.zone_centres[zones[0]], dtype=float) + np.asarray(goal.offset_m)
        else:
            raise PlanError(
                f"segment '{self.segment.id}': an object pose relative to '{goal.reference}' "
                "(a zone, or the object itself) cannot be planned"
            )
        theta = None
        if goal.rotation_rad is not None:
            theta = float(wrap_angle(float(pose[2]) + goal.rotation_rad))
        self.memory["object_goal"] = (xy, theta)
        return xy, theta

    def resolve(self, view: WorldView) -> dict[int, SkillTarget]:
        xy, theta = self.object_goal(view)
        oid = self.scene_object(self.goal.object)
        params = {
            "object_goal_xy": xy,
            "object_goal_theta": theta,
            "object_size_m": view.objects[oid].size_m,
            "object_shape": view.objects[oid].shape,
            "position_tolerance_m": self.goal.position_tolerance_m,
            "table_size": view.table_size,
        }
        rotation_tolerance = getattr(self.goal, "rotation_tolerance_rad", None)
        if rotation_tolerance is not None:  # a zone_by_attribute goal has none: skills' default
            params["rotation_tolerance_rad"] = rotation_tolerance
        self.targets = {
            r: SkillTarget(
                position=np.asarray(view.robot_poses[r][:2], dtype=float),
                object_id=oid,
                params=params,
            )
            for r in self.robots
        }
        return self.targets

    def object_errors(self, view: WorldView) -> tuple[float, float]:
        """The object's distance from its goal (m) and heading error (rad, 0 without one)."""
        xy, theta = self.object_goal(view)
        pose = self.object_pose(view, self.goal.object)
        turn = 0.0 if theta is None else abs(float(wrap_angle(float(pose[2]) - theta)))
        return float(np.linalg.norm(pose[:2] - xy)), turn

    def errors_m(self, view: WorldView) -> np.ndarray:
        """Every robot is as far from done as the object is from its goal."""
        return np.full(len(self.robots), self.object_errors(view)[0])

    def holds(self, view: WorldView) -> bool:
        distance, turn = self.object_errors(view)
        rotation = getattr(self.goal, "rotation_rad", None)
        return distance <= self.goal.position_tolerance_m and (
            rotation is None or turn <= self.goal.rotation_tolerance_rad  # type: ignore[union-attr]
        )


class ZoneByAttributeResolver(ObjectPoseResolver):
    """``zone_by_attribute``: into the zone (of the goal's ``zones``) of the object's colour."""

    goal: ZoneByAttributeGoal  # type: ignore[assignment]

    def object_goal(self, view: WorldView) -> tuple[np.ndarray, float | None]:
        if "object_goal" not in self.memory:
            goal = self.goal
            if goal.attribute != "colour":
                raise PlanError(
                    f"segment '{self.segment.id}': zones have a colour, not a {goal.attribute}"
                )
            zone = self.zone_of_colour(view, goal.object, goal.zones)
            self.memory["object_goal"] = (np.asarray(view.zone_centres[zone], dtype=float), None)
        return self.memory["object_goal"]  # type: ignore[no-any-return]


def zone_centres(zones: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Scene zone id -> centre (table frame), for :class:`WorldView`."""
    return {zid: np.array([z.x, z.y]) for zid, z in zones.items()}


__all__ = [
    "ContactResolver",
    "ObjectPoseResolver",
    "ZoneByAttributeResolver",
    "spread",
    "zone_centres",
]
