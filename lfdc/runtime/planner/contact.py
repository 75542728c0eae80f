"""Where pushers touch an object: contact points for transport and rotation.

A robot pushing a face should drive along the face's inward normal, so the face to push is
the one whose inward normal best matches the desired push direction; ``n`` robots spread
evenly along it (a pair sits symmetric about the face centre, so the net force passes near
the centre and the box translates). Rotation by pushing uses a couple: two robots on
opposite faces near opposite corners, pushing inwards, with lever arms along the longer
faces. Each contact comes with a pre-contact point ``standoff_m`` further out along the
face normal: the approach skill stops there, facing the face, and move-to-contact drives
straight in, so the robot never sweeps into the object sideways.

Positions are robot centres (a robot radius off the face), headings face the object.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lfdc.errors import PlanError
from lfdc.runtime.planner.feasibility import where
from lfdc.runtime.planner.geometry import ROBOT_RADIUS_M, Disc, Footprint, Polygon, rotation

# A pushed face may be this far off the push (rad) when the rear face's spot is crowded: the
# single pusher's prior steers the object round to the goal from there.
PUSH_FACE_SLACK_RAD = math.radians(60.0)
# ... judged at this standoff (the compiled approaches stop 1-4.5 cm out) whatever the
# segment's own, so the approach and the move-to-contact after it pick the same face.
CROWD_PROBE_M = 0.05


@dataclass(frozen=True)
class ContactPlan:
    """Per pusher: robot centre in contact (n,2), pre-contact point (n,2), heading (n,).

    ``face_normals`` (n,2) are the outward normals of the touched faces (table frame);
    ``face_index`` the polygon edge each robot touches (-1 for a disc).
    """

    contact_xy: np.ndarray
    precontact_xy: np.ndarray
    headings: np.ndarray
    face_normals: np.ndarray
    face_index: np.ndarray


def _faces(polygon: Polygon, object_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge start points (K,2) and outward unit normals (K,2) in the table frame."""
    rot = rotation(float(object_pose[2]))
    v = polygon.array @ rot.T + object_pose[:2]
    edges = np.roll(v, -1, axis=0) - v
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return v, normals


def _push_direction(
    object_pose: np.ndarray,
    push_direction: np.ndarray | None,
    goal_xy: np.ndarray | None,
    prefix: str,
) -> np.ndarray:
    if (push_direction is None) == (goal_xy is None):
        raise ValueError("give exactly one of push_direction and goal_xy")
    d = (
        np.asarray(push_direction, dtype=float)
        if push_direction is not None
        else np.asarray(goal_xy, dtype=float) - object_pose[:2]
    )
    norm = float(np.linalg.norm(d))
    if norm < 1e-9:
        raise PlanError(f"{prefix}push direction is undefined: the object is already at the goal")
    return d / norm


def plan_push_contacts(
    object_pose: np.ndarray,
    footprint: Footprint,
    n_robots: int,
    *,
    push_direction: np.ndarray | None = None,
    goal_xy: np.ndarray | None = None,
    robot_radius_m: float = ROBOT_RADIUS_M,
    standoff_m: float = 0.03,
    min_overlap_m: float = 0.005,
    segment_id: str = "",
    crowded: Callable[[np.ndarray], bool] | None = None,
) -> ContactPlan:
    """Contacts for ``n_robots`` pushing the object along ``push_direction`` or to ``goal_xy``.

    Polygon: the face opposite the push (inward normal closest to the direction), robots at
    the centres of ``n`` equal parts of it (closer together, overhanging, on a short face). Disc: robots on the rear arc, spread by just
    enough angle to keep them a robot diameter apart. Raises :class:`PlanError` if the face
    is too short for the robots side by side.
    """
    prefix = where(segment_id)
    pose = np.asarray(object_pose, dtype=float).reshape(3)
    direction = _push_direction(pose, push_direction, goal_xy, prefix)
    if n_robots < 1:
        raise PlanError(f"{prefix}pushing needs at least one robot, got {n_robots}")
    heading = math.atan2(direction[1], direction[0])
    if isinstance(footprint, Disc):
        r_c = footprint.radius_m + robot_radius_m
        # Chord between neighbours >= a robot diameter.
        ratio = min(robot_radius_m / r_c, 1.0)
        gap = 2.0 * math.asin(ratio)
        if n_robots * gap > math.pi + 1e-9:
            raise PlanError(
                f"{prefix}{n_robots} robots do not fit side by side on the rear half of a "
                f"disc of radius {footprint.radius_m:.3f} m"
            )
        offsets = (np.arange(n_robots) - (n_robots - 1) / 2.0) * gap
        angles = heading + math.pi + offsets
        normals = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        contact = pose[:2] + r_c * normals
        pre = contact + standoff_m * normals
        headings = np.arctan2(-normals[:, 1], -normals[:, 0])
        return ContactPlan(contact, pre, headings, normals, np.full(n_robots, -1))
    starts, normals = _faces(footprint, pose)
    face = _pushed_face(starts, normals, direction, robot_radius_m, crowded)
    a, b = starts[face], starts[(face + 1) % len(starts)]
    length = float(np.linalg.norm(b - a))
    # Even parts of the face, or a robot diameter plus 2 mm apart if the face is short;
    # each robot must still press at least ``min_overlap_m`` inside the face's ends.
    pitch = max(length / n_robots, 2.0 * robot_radius_m + 0.002)
    offsets = (np.arange(n_robots) - (n_robots - 1) / 2.0) * pitch
    if n_robots > 1 and offsets[-1] > length / 2.0 - min_overlap_m:
        raise PlanError(
            f"{prefix}the pushed face is {length:.3f} m long, too short for {n_robots} "
            f"robots of radius {robot_radius_m:.3f} m side by side (needs about "
            f"{2.0 * (offsets[-1] + min_overlap_m):.3f} m)"
        )
    on_face = 0.5 * (a + b) + offsets[:, None] * (b - a) / length
    normal = normals[face]
    contact = on_face + robot_radius_m * normal
    pre = contact + standoff_m * normal
    headings = np.full(n_robots, math.atan2(-normal[1], -normal[0]))
    return ContactPlan(
        contact, pre, headings, np.tile(normal, (n_robots, 1)), np.full(n_robots, face)
    )


def _pushed_face(
    starts: np.ndarray,
    normals: np.ndarray,
    direction: np.ndarray,
    robot_radius_m: float,
    crowded: Callable[[np.ndarray], bool] | None,
) -> int:
    """The face whose inward normal is closest to the push; with ``crowded`` (whether a
    robot centre there would stand in another object's way), the next best face within
    PUSH_FACE_SLACK_RAD of the push when the best one's pre-contact spot is crowded."""
    order = np.argsort(normals @ direction)  # most opposed (the rear face) first
    best = int(order[0])
    if crowded is None:
        return best
    for face in order:
        if -float(normals[face] @ direction) < math.cos(PUSH_FACE_SLACK_RAD):
            break
        middle = 0.5 * (starts[face] + starts[(face + 1) % len(starts)])
        if not crowded(middle + (robot_radius_m + CROWD_PROBE_M) * normals[face]):
            return int(face)
    return best


def _couple_point(
    starts: np.ndarray,
    ends: np.ndarray,
    normals: np.ndarray,
    lengths: np.ndarray,
    face: int,
    sign: float,
    inset: float,
) -> np.ndarray:
    """Where on ``face`` a turning push bears (``inset`` from the end giving the torque)."""
    tangent = (ends[face] - starts[face]) / lengths[face]
    return 0.5 * (starts[face] + ends[face]) + sign * (0.5 * lengths[face] - inset) * tangent


def plan_rotate_contacts(
    object_pose: np.ndarray,
    footprint: Footprint,
    *,
    direction: Literal["ccw", "cw"] = "ccw",
    n_robots: int = 2,
    robot_radius_m: float = ROBOT_RADIUS_M,
    corner_inset_m: float | None = None,
    standoff_m: float = 0.03,
    segment_id: str = "",
    near_xy: np.ndarray | None = None,
) -> ContactPlan:
    """Two contacts forming a couple that turns the object ``direction`` (CCW or CW).

    On each face of the longest pair of opposite parallel faces, a robot pushes inwards
    ``corner_inset_m`` (default: a robot radius) from the end of the face that gives the
    torque the requested sign; the two forces cancel and the torques add. Only polygons
    with opposite parallel faces (boxes) can be turned this way. ``near_xy`` (the robots'
    positions): where pairs are equally long (a square), the pair whose points are nearest
    them, so a plan made again from where the robots went keeps their faces.
    """
    prefix = where(segment_id)
    if n_robots != 2:
        raise PlanError(f"{prefix}rotating by pushing is planned for 2 robots, got {n_robots}")
    if isinstance(footprint, Disc):
        raise PlanError(f"{prefix}a disc cannot be rotated by pushing: it has no faces to lever")
    pose = np.asarray(object_pose, dtype=float).reshape(3)
    starts, normals = _faces(footprint, pose)
    k = len(starts)
    ends = np.roll(starts, -1, axis=0)
    lengths = np.linalg.norm(ends - starts, axis=1)
    # Pairs of antiparallel faces; take the pair with the longest faces (longest lever).
    best: tuple[float, int, int] | None = None
    pairs: list[tuple[float, int, int]] = []
    for i in range(k):
        for j in range(i + 1, k):
            if float(normals[i] @ normals[j]) < -0.999:
                score = float(min(lengths[i], lengths[j]))
                pairs.append((score, i, j))
                if best is None or score > best[0]:
                    best = (score, i, j)
    if best is None:
        raise PlanError(f"{prefix}the object has no pair of opposite parallel faces to push")
    inset = robot_radius_m if corner_inset_m is None else corner_inset_m
    if best[0] < 2.0 * inset + 1e-9:
        raise PlanError(
            f"{prefix}faces of {best[0]:.3f} m are too short to push near a corner {inset:.3f} m in"
        )
    sign = 1.0 if direction == "ccw" else -1.0
    if near_xy is not None:
        tied = [p for p in pairs if p[0] >= best[0] - 1e-9]
        near = np.asarray(near_xy, dtype=float).reshape(-1, 2)

        def travel(pair: tuple[float, int, int]) -> float:
            points = [
                _couple_point(starts, ends, normals, lengths, f, sign, inset) for f in pair[1:]
            ]
            return float(sum(np.linalg.norm(near - p, axis=1).min() for p in points))

        best = min(tied, key=travel)
    contacts, pres, heads, norms, faces = [], [], [], [], []
    for face in best[1:]:
        # Force f = -normal at point p (relative to the centre): torque = cross(p, -normal).
        # With p = c + s * tangent (tangent CCW along the boundary), cross(tangent, -normal)
        # = +1 for a CCW polygon (tangent is normal rotated +90 deg), so torque grows with s:
        # CCW wants the far end (s > 0).
        normal = normals[face]
        point = _couple_point(starts, ends, normals, lengths, face, sign, inset)
        contact = point + robot_radius_m * normal
        contacts.append(contact)
        pres.append(contact + standoff_m * normal)
        heads.append(math.atan2(-normal[1], -normal[0]))
        norms.append(normal)
        faces.append(face)
    return ContactPlan(
        np.array(contacts), np.array(pres), np.array(heads), np.array(norms), np.array(faces)
    )
