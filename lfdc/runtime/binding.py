"""Binding a task's entities to the current scene: objects, zones and robots per role.

A task file names entities by kind and attributes, never by the demo's identities, so the
same task runs on scenes with other colours, shapes and robot counts. Objects and zones
bind by attribute match (a ``null`` attribute matches anything); robots are shared out
among roles within each role's ``robots: {min, max}`` and matched to them by a linear
assignment on travel cost to what each role works on first
(:func:`lfdc.runtime.allocation.assign`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdc.dsl.entities import ObjectEntity, ZoneEntity
from lfdc.dsl.goals import goal_references
from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.vocab import size_class_of
from lfdc.errors import PlanError
from lfdc.runtime.allocation import assign
from lfdc.sim.scene import ObjectSpec, Scene, ZoneSpec


@dataclass(frozen=True)
class Binding:
    """Entity id -> scene ids: ``objects`` (one scene object each), ``zones`` (one or more
    scene zones each; a colourless zone entity binds every zone) and ``roles`` (robot ids)."""

    objects: dict[str, str]
    zones: dict[str, tuple[str, ...]]
    roles: dict[str, tuple[int, ...]]

    def robots_of(self, role_ids: list[str]) -> list[int]:
        """Robot ids of the given roles, in role order, without repeats."""
        out: list[int] = []
        for role in role_ids:
            out.extend(r for r in self.roles.get(role, ()) if r not in out)
        return out


def object_matches(entity: ObjectEntity, obj: ObjectSpec) -> bool:
    """Whether a scene object fits an object entity (kind, then every non-null attribute)."""
    if entity.kind != obj.kind:
        return False
    if entity.colour is not None and entity.colour != obj.colour:
        return False
    if entity.shape is not None and entity.shape != obj.shape:
        return False
    return entity.size_class is None or entity.size_class == size_class_of(obj.size_m)


def zone_matches(entity: ZoneEntity, zone: ZoneSpec) -> bool:
    """Whether a scene zone fits a zone entity (``colour: null`` matches every zone)."""
    return entity.colour is None or entity.colour == zone.colour


def bind_objects(task: TaskGraph, scene: Scene) -> dict[str, str]:
    """Each object entity -> a distinct scene object; the most specific entities pick first."""
    out: dict[str, str] = {}
    taken: set[str] = set()

    def specificity(e: ObjectEntity) -> int:
        return -sum(a is not None for a in (e.colour, e.shape, e.size_class))

    for entity in sorted(task.entities.objects, key=specificity):
        candidates = [
            o.id for o in scene.objects if object_matches(entity, o) and o.id not in taken
        ]
        if not candidates:
            wanted = ", ".join(
                f"{k}={v}"
                for k, v in (
                    ("kind", entity.kind),
                    ("colour", entity.colour),
                    ("shape", entity.shape),
                    ("size_class", entity.size_class),
                )
                if v is not None
            )
            have = ", ".join(f"{o.id} ({o.kind}, {o.colour} {o.shape})" for o in scene.objects)
            raise PlanError(
                f"object entity '{entity.id}' ({wanted}) matches no free scene object; "
                f"the scene has: {have or 'no objects'}"
            )
        out[entity.id] = candidates[0]
        taken.add(candidates[0])
    return out


def bind_zones(task: TaskGraph, scene: Scene) -> dict[str, tuple[str, ...]]:
    """Each zone entity -> the scene zones it stands for."""
    out: dict[str, tuple[str, ...]] = {}
    for entity in task.entities.zones:
        found = tuple(z.id for z in scene.zones if zone_matches(entity, z))
        if not found:
            raise PlanError(
                f"zone entity '{entity.id}' (colour={entity.colour}) matches no scene zone"
            )
        out[entity.id] = found
    return out


def role_sizes(task: TaskGraph, n_robots: int) -> dict[str, int]:
    """How many robots each role gets: its ``min`` first, then up to ``max`` in file order.

    A role without ``max`` takes every robot left over (a ring of 5 from a demo of 3).
    """
    roles = task.entities.roles
    need = sum(r.robots.min for r in roles)
    if n_robots < need:
        detail = ", ".join(f"{r.id} >= {r.robots.min}" for r in roles)
        raise PlanError(f"the task needs {need} robots ({detail}), the scene has {n_robots}")
    sizes = {r.id: r.robots.min for r in roles}
    spare = n_robots - need
    for role in sorted(roles, key=lambda r: r.robots.max is None):  # bounded roles first
        cap = (role.robots.max if role.robots.max is not None else n_robots) - sizes[role.id]
        extra = min(spare, cap)
        sizes[role.id] += extra
        spare -= extra
    return sizes


def _role_anchor(
    task: TaskGraph, role_id: str, scene: Scene, objects: dict[str, str]
) -> np.ndarray:
    """Where a role works first: the scene position of its first segment's goal entity."""
    by_id = {o.id: o for o in scene.objects}
    zones = {z.id: z for z in scene.zones}
    for seg in task.segments:
        if role_id not in seg.roles:
            continue
        for _, ref in goal_references(seg.goal):
            if ref in objects:
                o = by_id[objects[ref]]
                return np.array([o.x, o.y])
            if ref in zones:
                return np.array([zones[ref].x, zones[ref].y])
        break
    return np.array([scene.table.width_m / 2, scene.table.height_m / 2])


def bind(task: TaskGraph, scene: Scene) -> Binding:
    """Bind every entity of ``task`` to ``scene``; raises :class:`PlanError` saying what is missing."""
    objects = bind_objects(task, scene)
    zones = bind_zones(task, scene)
    sizes = role_sizes(task, len(scene.robots))
    robot_ids = [r.id for r in scene.robots]
    robot_xy = np.array([[r.x, r.y] for r in scene.robots]).reshape(-1, 2)
    columns: list[str] = []
    anchors: list[np.ndarray] = []
    for role in task.entities.roles:
        anchor = _role_anchor(task, role.id, scene, objects)
        columns += [role.id] * sizes[role.id]
        anchors += [anchor] * sizes[role.id]
    roles: dict[str, list[int]] = {r.id: [] for r in task.entities.roles}
    if columns:
        cost = np.linalg.norm(robot_xy[:, None, :] - np.array(anchors)[None, :, :], axis=2)
        result = assign(cost)
        for row, col in enumerate(result.slot_of_robot):
            if col >= 0:
                roles[columns[col]].append(robot_ids[row])
    return Binding(objects, zones, {k: tuple(sorted(v)) for k, v in roles.items()})


__all__ = ["Binding", "bind", "bind_objects", "bind_zones", "object_matches", "role_sizes"]
