"""Colour sorting: the robots push each coloured object into the zone of its colour.

The scene: four objects of four colours in a row across the middle, four zones of those
colours near the corners in random order. Success: every object's centre in a zone of its
colour.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from lfdc.sim.demonstrators.base import IDLE, ROBOT_HALF_M, Demonstrator, Program, Tick
from lfdc.sim.families.registry import SceneParts, TaskFamily
from lfdc.sim.placement import COLOURS, Placer, robots_in
from lfdc.sim.scene import ObjectSpec, ZoneSpec
from lfdc.sim.success import Rollout, Verdict, all_sorted

# A waiting robot keeps out of the pushed object's lane: from this far behind the object, as
# wide as the object and a turning robot plus this margin either side.
LANE_BEHIND_M = 0.08
LANE_MARGIN_M = 0.02


def generate(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """Four objects, four zones of their colours, ``n`` robots between them."""
    objects: list[ObjectSpec] = []
    zones: list[ZoneSpec] = []
    colours = [str(c) for c in rng.choice(COLOURS, size=4, replace=False)]
    slots = [(0.18, 0.10), (0.62, 0.10), (0.18, 0.50), (0.62, 0.50)]
    order = rng.permutation(4)
    for k, colour in enumerate(colours):
        zx, zy = slots[int(order[k])]
        zones.append(
            ZoneSpec(
                id=f"zone_{colour}",
                colour=colour,
                x=round(zx + float(rng.uniform(-0.02, 0.02)), 4),
                y=round(zy + float(rng.uniform(-0.01, 0.01)), 4),
                width_m=0.14,
                height_m=0.12,
            )
        )
    xs = [0.22, 0.35, 0.48, 0.61]
    for k, colour in enumerate(colours):
        size = float(rng.uniform(0.045, 0.055))
        x = xs[k] + float(rng.uniform(-0.015, 0.015))
        y = 0.30 + float(rng.uniform(-0.03, 0.03))
        placer.reserve(x, y, size * 0.71 + 0.03)
        objects.append(
            ObjectSpec(
                id=f"obj_{colour}",
                shape=str(rng.choice(["box", "cylinder"])),  # type: ignore[arg-type]
                colour=colour,
                size_m=round(size, 4),
                mass_kg=round(float(rng.uniform(0.08, 0.12)), 3),
                friction=round(float(rng.uniform(0.3, 0.45)), 3),
                x=round(x, 4),
                y=round(y, 4),
                theta=round(float(rng.uniform(-0.5, 0.5)), 4),
            )
        )
    for z in zones:
        placer.reserve(z.x, z.y, 0.05)
    rob = robots_in(placer, rng, n, (0.05, 0.75), (0.20, 0.40))
    return rob, objects, zones


class ColourSorting(Demonstrator):
    """Each robot in turn pushes its share of the coloured objects into the matching zones."""

    max_time_s = 120.0

    def setup(self) -> None:
        scene = self.scene
        self.items = [o for o in scene.objects if o.kind == "object"]
        self.zone_of = {
            o.id: next(z for z in scene.zones if z.colour == o.colour) for o in self.items
        }
        poses = self.world.robot_poses()[:, :2]
        workers = min(self.n, 2)
        self.queue: dict[int, list[str]] = {i: [] for i in range(workers)}
        by_x = sorted(self.items, key=lambda o: o.x)
        left_first = sorted(range(workers), key=lambda i: poses[i][0])
        share = math.ceil(len(by_x) / workers)
        for k, o in enumerate(by_x):
            self.queue[left_first[min(k // share, workers - 1)]].append(o.id)
        # Push the object nearest its zone first.
        for q in self.queue.values():
            q.sort(key=lambda oid: float(np.hypot(*(self.obj(oid)[:2] - self._goal(oid)))))
        # The robots take turns, so they never get in each other's way mid-push.
        self.order = [q[k] for k in range(share) for q in self.queue.values() if k < len(q)]
        self.turn = 0

    def _goal(self, oid: str) -> np.ndarray:
        z = self.zone_of[oid]
        return np.array([z.x, z.y])

    def program(self, i: int) -> Program:
        for oid in self.queue.get(i, []):
            while self.order[self.turn] != oid:
                yield self.keep_clear(i)
            goal = self._goal(oid)

            def done(oid: str = oid) -> bool:
                return self.in_zone(oid, margin_m=0.025)

            def where(goal: np.ndarray = goal) -> np.ndarray:
                return goal

            yield from self.push(i, oid, where, 0.0, done, speed=0.05)
            yield from self.detach_and_retreat(i, oid, back_m=0.05)
            self.turn += 1
        while self.turn < len(self.order):  # the others' pushes still to come
            yield self.keep_clear(i)

    def keep_clear(self, i: int) -> Tick:
        """One tick of waiting: still, unless the robot stands where the partner must get
        past (close round the object being pushed, or in its lane from just behind it to its
        zone); then it backs out of the way, as a person clears the way for a partner."""
        oid = self.order[self.turn]
        c, goal = self.obj(oid)[:2], self._goal(oid)
        d = goal - c
        length = float(np.hypot(*d))
        if length < 1e-6:
            return IDLE, None, None
        d = d / length
        n = np.array([-d[1], d[0]])
        p = self.pose(i)[:2]
        along, across = float((p - c) @ d), float((p - c) @ n)
        half_width = self.specs[oid].size_m / 2 + ROBOT_HALF_M * math.sqrt(2) + LANE_MARGIN_M
        if not (-LANE_BEHIND_M <= along <= length + half_width and abs(across) < half_width):
            return IDLE, None, None
        side = 1.0 if across >= 0 else -1.0
        aim = p + n * side * (half_width - abs(across) + LANE_MARGIN_M)
        w, h = self.scene.table.width_m, self.scene.table.height_m
        margin = ROBOT_HALF_M * 2
        if not (margin <= aim[0] <= w - margin and margin <= aim[1] <= h - margin):
            aim = p - n * side * (half_width + abs(across) + LANE_MARGIN_M)  # the other side
        aim = np.clip(aim, margin, [w - margin, h - margin])
        return self.teleop.goto(i, self.pose(i), aim, 0.08, tol_m=0.0), "retreat", oid

    def in_zone(self, oid: str, margin_m: float = 0.0) -> bool:
        c = self.obj(oid)[:2]
        z = self.zone_of[oid]
        return (
            abs(c[0] - z.x) <= z.width_m / 2 - margin_m
            and abs(c[1] - z.y) <= z.height_m / 2 - margin_m
        )

    def success(self) -> bool:
        return all(self.in_zone(o.id) for o in self.items)


def check(rollout: Rollout, params: Mapping[str, Any]) -> Verdict:
    """Every object's last position inside a zone of its colour."""
    return all_sorted(rollout.object_poses[-1, :, :2], rollout.object_colours, rollout.zones)


FAMILY = TaskFamily(
    name="colour_sorting",
    seed_index=4,
    generate=generate,
    demonstrator=ColourSorting,
    check=check,
    default_robots=2,
    reference_kind="object",
    description="push each object into the zone of its colour",
)
