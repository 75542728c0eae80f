"""The task-family registry: one record per family of randomised scenes.

A family (intruder attack, leader follower, ...) is everything the simulator knows about one
kind of task: how to draw a random scene of it, who demonstrates it, how a trial of it is
judged and with which of the task file's numbers. Adding a family is one module with one
:class:`TaskFamily` record, registered here; nothing else in lfdc lists families. Like
Gymnasium's registry, but an object, so a test can register a family of its own.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from lfdc.errors import LfdcError
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:
    import numpy as np

    from lfdc.sim.demonstrators.base import Demonstrator
    from lfdc.sim.placement import Placer
    from lfdc.sim.scene import ObjectSpec, RobotSpec, Scene, ZoneSpec
    from lfdc.sim.success import Rollout, Verdict

SceneParts = tuple["list[RobotSpec]", "list[ObjectSpec]", "list[ZoneSpec]"]
Generator = Callable[
    ["np.random.Generator", "Placer", int, int], SceneParts
]  # rng, placer, robots, seed
Check = Callable[["Rollout", Mapping[str, Any]], "Verdict"]


class UnknownFamilyError(LfdcError, KeyError):
    """A task family name that no record carries."""

    def __str__(self) -> str:  # KeyError quotes its message; this is a sentence
        return str(self.args[0])


@dataclass(frozen=True)
class TaskFamily:
    """One family of tasks: its scenes, its demonstrator and its success check.

    ``seed_index`` is mixed into the scene generator's seed, so a family's scenes never
    change when others are added: give each family its own and never reuse one.
    ``check_params`` names the task-file numbers the check reads, per goal type
    (``{"formation_ring": {"radius_m": "radius_m"}}``: the check's ``radius_m`` is the ring
    goal's ``radius_m``); the robots of those segments are the ones judged.
    ``reference_kind`` is the kind of object the task is about (the baseline observes it).
    """

    name: str
    seed_index: int
    generate: Generator
    demonstrator: type[Demonstrator]
    check: Check
    default_robots: int
    max_robots: int = 10
    check_params: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    reference_kind: str | None = None
    description: str = ""
    # What ``lfdc eval`` (and ``lfdc run`` on a random scene) changes in a generated scene:
    # harder cases no demo shows (an intruder that moves); demos use the plain scene.
    evaluation_variant: Callable[[Scene], Scene] | None = None

    def generate_scene(self, seed: int, robots: int | None = None) -> Scene:
        """A random scene of this family; the same (seed, robots) gives the same scene.

        Everything is drawn from one generator seeded with ``(seed, seed_index)``; the
        family draws its bodies, and the scene passes the same checks as a scene file.
        """
        import numpy as np

        from lfdc.sim.placement import CORNER_CLEARANCE_M, Placer, default_camera
        from lfdc.sim.scene import MAX_ROBOTS, Scene, TableSpec, check_scene

        n = robots if robots is not None else self.default_robots
        most = min(self.max_robots, MAX_ROBOTS)
        if not 1 <= n <= most:
            raise LfdcError(f"{self.name} scenes take 1..{most} robots on this table, got {n}")
        rng = np.random.default_rng([seed, self.seed_index])
        table = TableSpec()
        placer = Placer(rng, table)
        inset, radius = CORNER_CLEARANCE_M
        for cx in (inset, table.width_m - inset):
            for cy in (inset, table.height_m - inset):
                placer.reserve(cx, cy, radius)
        robot_specs, objects, zones = self.generate(rng, placer, n, seed)
        scene = Scene(
            task=self.name,
            seed=seed,
            table=table,
            camera=default_camera(seed),
            robots=robot_specs,
            objects=objects,
            zones=zones,
        )
        check_scene(scene, None, f"<generated {self.name} seed {seed}>")
        return scene

    def judge(self, rollout: Rollout, **params: Any) -> Verdict:
        """Judge a recorded rollout of this family (see :mod:`lfdc.sim.success`)."""
        from lfdc.sim.success import Verdict

        if len(rollout.robot_poses) == 0:
            return Verdict(False, "nothing was recorded")
        return self.check(rollout, params)


class FamilyRegistry:
    """Task families by name, in registration order.

    A family may be registered by its entry point (``"module:ATTR"``, Gymnasium's way): the
    module is imported only when the family is first asked for, so checking a name (``lfdc
    validate``) imports no simulator.
    """

    def __init__(
        self, families: tuple[TaskFamily, ...] = (), entry_points: dict[str, str] | None = None
    ) -> None:
        self._families: dict[str, TaskFamily | str] = {}
        for name, entry_point in (entry_points or {}).items():
            self._families[name] = entry_point
        for family in families:
            self.register(family)

    def register(self, family: TaskFamily) -> None:
        if family.name in self._families:
            raise ValueError(f"task family '{family.name}' is already registered")
        taken = {f.seed_index: f.name for f in self}
        if family.seed_index in taken:
            raise ValueError(
                f"task family '{family.name}': seed_index {family.seed_index} is "
                f"'{taken[family.seed_index]}'s; each family needs its own"
            )
        self._families[family.name] = family

    def unregister(self, name: str) -> None:
        self._families.pop(name, None)

    def get(self, name: str) -> TaskFamily:
        try:
            family = self._families[name]
        except KeyError:
            raise UnknownFamilyError(
                f"unknown task family '{name}'{did_you_mean(name, self.names())}; "
                f"one of {', '.join(self.names())}"
            ) from None
        if isinstance(family, str):  # an entry point: load it now
            module, _, attr = family.partition(":")
            family = getattr(importlib.import_module(module), attr)
            self._families[name] = family
        return family

    def names(self) -> tuple[str, ...]:
        return tuple(self._families)

    def __contains__(self, name: object) -> bool:
        return name in self._families

    def __iter__(self) -> Iterator[TaskFamily]:
        return iter([self.get(name) for name in self.names()])

    def __len__(self) -> int:
        return len(self._families)
