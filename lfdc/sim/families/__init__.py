"""The task families of the paper, each one record in its own module, and their registry.

``FAMILIES`` is the registry the CLI, the recorder, the evaluator and the benchmarks use;
adding a family is a module with a :class:`TaskFamily` record and one line below. Families
load when first asked for, so checking a family's name imports no simulator.
"""

from __future__ import annotations

from lfdc.sim.families.registry import FamilyRegistry, TaskFamily, UnknownFamilyError

PAPER_FAMILIES: dict[str, str] = {
    "intruder_attack": "lfdc.sim.families.intruder_attack:FAMILY",
    "leader_follower": "lfdc.sim.families.leader_follower:FAMILY",
    "object_transport": "lfdc.sim.families.object_transport:FAMILY",
    "object_rotate": "lfdc.sim.families.object_rotate:FAMILY",
    "colour_sorting": "lfdc.sim.families.colour_sorting:FAMILY",
}

FAMILIES = FamilyRegistry(entry_points=PAPER_FAMILIES)

__all__ = ["FAMILIES", "PAPER_FAMILIES", "FamilyRegistry", "TaskFamily", "UnknownFamilyError"]
