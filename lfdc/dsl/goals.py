"""Goals g_m of segments, always relative to reference entities.

A goal never stores the demo's absolute positions as the thing to reach: a ring is a
radius around whatever the intruder entity binds to, a line is a spacing behind the
leader, an object pose is an offset from a zone. That is what lets a task compiled from one
demo run on scenes with other positions, colours, sizes and robot counts.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from lfdc.dsl.vocab import StrictModel

Vec2 = tuple[float, float]
Distance = Annotated[float, Field(ge=0.0, description="metres")]
PositiveDistance = Annotated[float, Field(gt=0.0, description="metres")]


class RelativePoseGoal(StrictModel):
    """Reach a pose given in the frame of a reference entity (its position and heading)."""

    type: Literal["relative_pose"] = "relative_pose"
    reference: str = Field(description="entity id the offset is measured from")
    offset_m: Vec2 = Field(description="(x, y) in the reference entity's frame, metres")
    heading_rad: float | None = Field(
        default=None, description="final heading relative to the reference, radians"
    )
    tolerance_m: PositiveDistance = 0.015


class FormationRingGoal(StrictModel):
    """Evenly spaced ring of every robot of the segment's roles around a target entity."""

    type: Literal["formation_ring"] = "formation_ring"
    target: str = Field(description="entity id at the ring's centre")
    radius_m: PositiveDistance
    spacing: Literal["even"] = "even"
    face_target: bool = True
    tolerance_m: PositiveDistance = 0.02
    min_separation_m: Distance = 0.05


class FormationLineGoal(StrictModel):
    """A line of robots behind a (moving) leader, one every ``spacing_m``."""

    type: Literal["formation_line"] = "formation_line"
    leader: str = Field(description="entity id the line follows")
    spacing_m: PositiveDistance
    first_gap_m: PositiveDistance | None = Field(
        default=None, description="leader to first robot; defaults to spacing_m"
    )
    tolerance_m: PositiveDistance = 0.03


class ContactGoal(StrictModel):
    """Touch an object at planned contact points, ready to push it towards ``toward``."""

    type: Literal["contact"] = "contact"
    object: str = Field(description="entity id to touch")
    toward: str | None = Field(
        default=None, description="entity the later push heads for (a zone); decides the face"
    )
    mode: Literal["push", "rotate"] = "push"
    standoff_m: Distance = 0.0


class ObjectPoseGoal(StrictModel):
    """Bring an object to a pose relative to a reference entity (a zone, the table)."""

    type: Literal["object_pose"] = "object_pose"
    object: str
    reference: str = Field(description="entity id (zone or frame) the pose is relative to")
    offset_m: Vec2 = (0.0, 0.0)
    rotation_rad: float | None = Field(
        default=None, description="turn relative to the object's heading at segment start"
    )
    position_tolerance_m: PositiveDistance = 0.05
    rotation_tolerance_rad: PositiveDistance = 0.0349  # 2 degrees


class ZoneByAttributeGoal(StrictModel):
    """Bring an object into the zone that shares its attribute (colour sorting)."""

    type: Literal["zone_by_attribute"] = "zone_by_attribute"
    object: str
    attribute: Literal["colour", "shape"] = "colour"
    zones: str = Field(description="zone entity id whose instances are chosen among")
    position_tolerance_m: PositiveDistance = 0.05


class ClearanceGoal(StrictModel):
    """Move away from an entity until at least ``distance_m`` clear of it (detach, retreat)."""

    type: Literal["clearance"] = "clearance"
    reference: str
    distance_m: PositiveDistance


Goal = Annotated[
    RelativePoseGoal
    | FormationRingGoal
    | FormationLineGoal
    | ContactGoal
    | ObjectPoseGoal
    | ZoneByAttributeGoal
    | ClearanceGoal,
    Field(discriminator="type"),
]


def goal_references(goal: object) -> list[tuple[str, str]]:
    """(field name, entity id) for every entity a goal names, for reference checks."""
    names = ("reference", "target", "leader", "object", "toward", "zones")
    out = []
    for name in names:
        value = getattr(goal, name, None)
        if isinstance(value, str):
            out.append((name, value))
    return out
