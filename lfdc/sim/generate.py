"""Random scenes by family name: the one entry point demos, trials, training and tests use.

A scene is a pure function of (family, seed, robots): see
:meth:`lfdc.sim.families.registry.TaskFamily.generate_scene`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdc.sim.families.registry import FamilyRegistry
    from lfdc.sim.scene import Scene


def generate_scene(
    family: str, seed: int, robots: int | None = None, *, families: FamilyRegistry | None = None
) -> Scene:
    """A random scene of ``family`` (from ``families``, default the registered ones)."""
    from lfdc.sim.families import FAMILIES

    return (families or FAMILIES).get(family).generate_scene(seed, robots)


__all__ = ["generate_scene"]
