"""Where a contact episode starts: a random scene of the family with the robots at contact.

The apriori skills (approach, move_to_contact) leave the pushers at the contact planner's
contact poses; an episode starts there, each robot a few millimetres and degrees off, so
the policy learns from the pose it will be handed at run time without paying for the
approach in every episode. A scene with several objects (colour sorting) plays one of them,
drawn from the scene's seed, pushed into the zone of its colour; the others stay where they
are, in the way as they would be at run time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lfdc.runtime.planner.contact import ContactPlan, plan_push_contacts, plan_rotate_contacts
from lfdc.runtime.planner.geometry import footprint_for
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import Scene
from lfdc.skills_lib.learned.observation import ContactGoal, ContactMode
from lfdc.skills_lib.learned.prior import ROTATE_ARM_FRACTION

FAMILY_OF_MODE: dict[ContactMode, str] = {
    "transport": "object_transport",
    "rotate": "object_rotate",
}
# How far off its planned contact pose a robot starts: what approach + move_to_contact
# leave (their tolerances are about a centimetre and a few degrees).
START_POSITION_NOISE_M = 0.004
START_HEADING_NOISE_RAD = 0.1
START_BACK_M = 0.002  # start just clear of the face, never inside the box
HALF_TURN_RAD = math.pi


@dataclass(frozen=True)
class EpisodeStart:
    """A scene with the robots at contact, the object to move and its goal."""

    scene: Scene
    object_id: str
    goal: ContactGoal
    scene_seed: int


def contact_plan(
    mode: ContactMode,
    object_pose: np.ndarray,
    size_m: float,
    goal: ContactGoal,
    robots: int = 2,
) -> ContactPlan:
    """The contact planner's plan for this goal (the one the runtime's resolver uses)."""
    footprint = footprint_for(goal.object_shape, size_m)
    if mode == "transport":
        return plan_push_contacts(object_pose, footprint, robots, goal_xy=np.asarray(goal.goal_xy))
    inset = (0.5 - ROTATE_ARM_FRACTION) * size_m
    return plan_rotate_contacts(object_pose, footprint, direction="ccw", corner_inset_m=inset)


def contact_start(
    mode: ContactMode,
    scene_seed: int,
    rng: np.random.Generator,
    *,
    position_tolerance_m: float = 0.05,
    rotation_tolerance_rad: float = math.radians(2.0),
    rotation_rad: float = HALF_TURN_RAD,
    robots: int = 2,
    family: str = "",
) -> EpisodeStart:
    """Scene ``scene_seed`` of ``family`` (default: the mode's own) with ``robots`` robots at
    contact (plus noise)."""
    scene = generate_scene(family or FAMILY_OF_MODE[mode], scene_seed, robots)
    movable = [o for o in scene.objects if o.kind == "object"]
    box = movable[int(rng.integers(len(movable)))] if len(movable) > 1 else movable[0]
    pose = np.array([box.x, box.y, box.theta])
    table = (scene.table.width_m, scene.table.height_m)
    if mode == "transport":
        zone = next((z for z in scene.zones if z.colour == box.colour), scene.zones[0])
        goal = ContactGoal(
            (zone.x, zone.y), None, box.size_m, table, position_tolerance_m, object_shape=box.shape
        )
    else:
        goal = ContactGoal(
            (box.x, box.y),
            box.theta + rotation_rad,
            box.size_m,
            table,
            position_tolerance_m,
            rotation_tolerance_rad,
            object_shape=box.shape,
        )
    plan = contact_plan(mode, pose, box.size_m, goal, robots)
    xy = plan.contact_xy + START_BACK_M * plan.face_normals
    xy = xy + rng.uniform(-START_POSITION_NOISE_M, START_POSITION_NOISE_M, xy.shape)
    noise = rng.uniform(-START_HEADING_NOISE_RAD, START_HEADING_NOISE_RAD, robots)
    heading = plan.headings + noise
    robots = [
        r.model_copy(update={"x": float(x), "y": float(y), "theta": float(th)})
        for r, (x, y), th in zip(scene.robots, xy, heading, strict=True)
    ]
    return EpisodeStart(scene.model_copy(update={"robots": robots}), box.id, goal, scene_seed)


__all__ = ["FAMILY_OF_MODE", "EpisodeStart", "contact_plan", "contact_start"]
