"""What the runtime can execute, declared the way unified-planning's engines declare their
problem kinds, so ``lfdc validate`` can tell a task file the runtime would refuse.

Kept free of imports: validating a file must not load the planners. A test checks the
declaration against the goal resolvers the executor really has.
"""

from __future__ import annotations

EXECUTABLE_GOAL_TYPES: frozenset[str] = frozenset(
    {
        "formation_ring",
        "formation_line",
        "relative_pose",
        "clearance",
        "contact",
        "object_pose",
        "zone_by_attribute",
    }
)

__all__ = ["EXECUTABLE_GOAL_TYPES"]
