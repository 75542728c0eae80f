"""Which resolver turns each goal type into targets: the runtime's executable goal types.

:mod:`lfdc.runtime.capabilities` declares the same set without importing the planners, for
``lfdc validate``; a test keeps the two equal.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from lfdc.dsl.graph import Segment
from lfdc.errors import PlanError
from lfdc.runtime.binding import Binding
from lfdc.runtime.contact_goals import (
    ContactResolver,
    ObjectPoseResolver,
    ZoneByAttributeResolver,
)
from lfdc.runtime.goals import (
    ClearanceResolver,
    GoalResolver,
    LineResolver,
    RelativePoseResolver,
    RingResolver,
)

RESOLVERS: dict[str, type[GoalResolver]] = {
    "formation_ring": RingResolver,
    "formation_line": LineResolver,
    "relative_pose": RelativePoseResolver,
    "clearance": ClearanceResolver,
    "contact": ContactResolver,
    "object_pose": ObjectPoseResolver,
    "zone_by_attribute": ZoneByAttributeResolver,
}


def make_resolver(
    segment: Segment,
    robots: Sequence[int],
    binding: Binding,
    memory: dict[str, Any] | None = None,
) -> GoalResolver:
    """The resolver for the segment's goal type; :class:`PlanError` for unsupported ones
    (which ``lfdc validate`` reports first, from :mod:`lfdc.runtime.capabilities`)."""
    cls = RESOLVERS.get(segment.goal.type)
    if cls is None:
        raise PlanError(
            f"segment '{segment.id}': the runtime cannot execute '{segment.goal.type}' goals "
            f"yet (it executes: {', '.join(sorted(RESOLVERS))})"
        )
    if not robots:
        raise PlanError(f"segment '{segment.id}': its roles {segment.roles} have no robots")
    return cls(segment, robots, binding, memory)


__all__ = ["RESOLVERS", "make_resolver"]
