"""Random scenes by family name: the one entry point demos, trials, training and tests use.

A scene is a pure function of (family, seed, robots): see
:meth:`lfdc.sim.families.registry.TaskFamily.generate_scene`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Mapping

    import numpy as np

    from lfdc.sim.families.registry import FamilyRegistry
    from lfdc.sim.scene import Scene

# Training scenes (every learner's and the baseline's) draw seeds from [TRAIN_SEED_BASE,
# TRAIN_SEED_BASE + TRAIN_SEED_SPAN); evaluations and benchmarks use seeds below it, so no
# evaluated scene was ever trained on.
TRAIN_SEED_BASE = 1_000_000
TRAIN_SEED_SPAN = 1_000_000


def training_scene_seed(rng: np.random.Generator, options: Mapping[str, object] | None) -> int:
    """An env's next scene seed: ``options["scene_seed"]`` if given, else a training seed."""
    if options and "scene_seed" in options:
        return int(options["scene_seed"])  # type: ignore[call-overload]
    return TRAIN_SEED_BASE + int(rng.integers(TRAIN_SEED_SPAN))


def generate_scene(
    family: str, seed: int, robots: int | None = None, *, families: FamilyRegistry | None = None
) -> Scene:
    """A random scene of ``family`` (from ``families``, default the registered ones)."""
    from lfdc.sim.families import FAMILIES

    return (families or FAMILIES).get(family).generate_scene(seed, robots)


def evaluation_scene(
    family: str,
    seed: int,
    robots: int | None = None,
    *,
    variants: bool = True,
    families: FamilyRegistry | None = None,
) -> Scene:
    """The scene a trial runs on: :func:`generate_scene` and, with ``variants``, the
    family's evaluation variant
    (:attr:`~lfdc.sim.families.registry.TaskFamily.evaluation_variant`), if it has one."""
    from lfdc.sim.families import FAMILIES

    record = (families or FAMILIES).get(family)
    scene = record.generate_scene(seed, robots)
    if not variants or record.evaluation_variant is None:
        return scene
    return record.evaluation_variant(scene)


__all__ = ["evaluation_scene", "generate_scene"]
