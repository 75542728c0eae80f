"""Who and what a task talks about: robot roles, objects, zones and reference frames.

Entities are described by attributes, not by the demo's identities: a role is filled by
whichever robots the allocator assigns, an object entity binds to whichever scene object
matches its kind and attributes. ``demo_*`` fields are provenance only.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from lfdc.dsl.vocab import ColourName, Shape, SizeClass, StrictModel


class RobotCount(StrictModel):
    """How many robots a role takes; ``max: null`` means as many as the scene has."""

    min: int = Field(default=1, ge=1)
    max: int | None = Field(default=None, ge=1)

    @model_validator(mode="after")
    def _ordered(self) -> RobotCount:
        if self.max is not None and self.max < self.min:
            raise ValueError(f"max ({self.max}) is below min ({self.min})")
        return self


class Role(StrictModel):
    """A part robots play in the task (encircler, follower, pusher)."""

    id: str
    description: str = ""
    robots: RobotCount = RobotCount()
    demo_robots: list[Annotated[int, Field(ge=0)]] = Field(
        default_factory=list, description="marker ids in the demo"
    )


class ObjectEntity(StrictModel):
    """An object picked out by kind and attributes; a ``null`` attribute matches any value."""

    id: str
    kind: Literal["object", "intruder", "leader"] = "object"
    colour: ColourName | None = None
    shape: Shape | None = None
    size_class: SizeClass | None = None
    demo_track: int | None = Field(default=None, description="track id in the demo")


class ZoneEntity(StrictModel):
    """Flat goal zones; ``colour: null`` stands for every zone (chosen per object)."""

    id: str
    colour: ColourName | None = None
    demo_track: int | None = None


class ReferenceFrame(StrictModel):
    """A named frame: the table's, or one attached to an entity."""

    id: str
    attached_to: str | None = Field(default=None, description="entity id; null = table")


class Entities(StrictModel):
    """Everything a task refers to."""

    roles: list[Role]
    objects: list[ObjectEntity] = Field(default_factory=list)
    zones: list[ZoneEntity] = Field(default_factory=list)
    frames: list[ReferenceFrame] = Field(default_factory=list)

    def ids(self) -> dict[str, str]:
        """Entity id -> what it is (``role``, ``object``, ``zone``, ``frame``, ``table``)."""
        out = {"table": "table"}
        for group, items in (
            ("role", self.roles),
            ("object", self.objects),
            ("zone", self.zones),
            ("frame", self.frames),
        ):
            for item in items:
                out.setdefault(item.id, group)
        return out
