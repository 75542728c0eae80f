"""The task families of the paper, each one record in its own module, and their registry.

``FAMILIES`` is the registry the CLI, the recorder, the evaluator and the benchmarks use;
adding a family is a module with a :class:`TaskFamily` record and one line below.
"""

from __future__ import annotations

from lfdc.sim.families import (
    colour_sorting,
    intruder_attack,
    leader_follower,
    object_rotate,
    object_transport,
)
from lfdc.sim.families.registry import FamilyRegistry, TaskFamily, UnknownFamilyError

PAPER_FAMILIES: tuple[TaskFamily, ...] = (
    intruder_attack.FAMILY,
    leader_follower.FAMILY,
    object_transport.FAMILY,
    object_rotate.FAMILY,
    colour_sorting.FAMILY,
)

FAMILIES = FamilyRegistry(PAPER_FAMILIES)

__all__ = ["FAMILIES", "PAPER_FAMILIES", "FamilyRegistry", "TaskFamily", "UnknownFamilyError"]
