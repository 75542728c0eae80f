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
# ... and this far from the partner's way to the object: two turning robots' half-diagonals
# (a square robot sweeps its half-diagonal as it turns on the spot) plus the margin.
PARTNER_CLEAR_M = 2 * ROBOT_HALF_M * math.sqrt(2) + LANE_MARGIN_M
# An object is done when its centre is this far inside its zone (the push stops there) ...
SORTED_MARGIN_M = 0.025
# ... and pushed again, at the end, when knocked out of the zone altogether. Each object gets
# at most this many turns in all, so a demonstration that keeps failing still ends.
TURNS_PER_OBJECT = 3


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
    """Each robot in turn pushes its share of the coloured objects into the matching zones,
    then whoever is nearest pushes back any object a pass knocked out of its zone."""

    max_time_s = 120.0

    def setup(self) -> None:
        scene = self.scene
        self.items = [o for o in scene.objects if o.kind == "object"]
        self.zone_of = {
            o.id: next(z for z in scene.zones if z.colour == o.colour) for o in self.items
        }
        poses = self.world.robot_poses()[:, :2]
        workers = min(self.n, 2)
        queue: dict[int, list[str]] = {i: [] for i in range(workers)}
        by_x = sorted(self.items, key=lambda o: o.x)
        left_first = sorted(range(workers), key=lambda i: poses[i][0])
        share = math.ceil(len(by_x) / workers)
        for k, o in enumerate(by_x):
            queue[left_first[min(k // share, workers - 1)]].append(o.id)
        # Push the object nearest its zone first.
        for q in queue.values():
            q.sort(key=lambda oid: float(np.hypot(*(self.obj(oid)[:2] - self._goal(oid)))))
        # The robots take turns, so they never get in each other's way mid-push: turn k
        # belongs to robot owner[k] and moves order[k].
        turns = [(i, q[k]) for k in range(share) for i, q in queue.items() if k < len(q)]
        self.owner = [i for i, _ in turns]
        self.order = [oid for _, oid in turns]
        self.workers = workers
        self.turn = 0

    def _goal(self, oid: str) -> np.ndarray:
        z = self.zone_of[oid]
        return np.array([z.x, z.y])

    def program(self, i: int) -> Program:
        if i >= self.workers:
            return
        while self.turn < len(self.order) or self._requeue():
            if self.owner[self.turn] != i:
                yield self.keep_clear(i)
                continue
            oid = self.order[self.turn]
            if not self.in_zone(oid, margin_m=SORTED_MARGIN_M):  # one in its zone is left alone
                goal = self._goal(oid)

                def done(oid: str = oid) -> bool:
                    return self.in_zone(oid, margin_m=SORTED_MARGIN_M)

                def where(goal: np.ndarray = goal) -> np.ndarray:
                    return goal

                yield from self.push(i, oid, where, 0.0, done, speed=0.05)
                yield from self.detach_and_retreat(i, oid, back_m=0.05)
            self.turn += 1

    def _requeue(self) -> bool:
        """After the last turn: give each object knocked out of its zone one more turn, to the
        robot nearest it (False when every object is in its zone, or out of turns)."""
        poses = self.world.robot_poses()[: self.workers, :2]
        for o in self.items:
            if self.in_zone(o.id) or self.order.count(o.id) >= TURNS_PER_OBJECT:
                continue
            dist = np.hypot(*(poses - self.obj(o.id)[:2]).T)
            self.owner.append(int(np.argmin(dist)))
            self.order.append(o.id)
        return self.turn < len(self.order)

    def may_nudge(self, oid: str) -> bool:
        """An object already in its zone is driven round, never brushed aside."""
        return oid not in self.zone_of or not self.in_zone(oid)

    def keep_clear(self, i: int) -> Tick:
        """One tick of waiting: still, unless the robot stands where the partner must get
        past (on its way to the object being pushed, close round that object, or in the
        object's lane from just behind it to its zone); then it steps out of the way, as a
        person clears the way for a partner."""
        oid = self.order[self.turn]
        c, goal = self.obj(oid)[:2], self._goal(oid)
        d = goal - c
        length = float(np.hypot(*d))
        if length < 1e-6:
            return IDLE, None, None
        d = d / length
        half_width = self.specs[oid].size_m / 2 + ROBOT_HALF_M * math.sqrt(2) + LANE_MARGIN_M
        partner = self.pose(self.owner[self.turn])[:2]
        p = self.pose(i)[:2]
        for a, b, clear_m in (
            (partner, c, PARTNER_CLEAR_M),
            (c - d * LANE_BEHIND_M, goal, half_width),
        ):
            aim = self._out_of(p, a, b, clear_m)
            if aim is not None:
                return self.teleop.goto(i, self.pose(i), aim, 0.08, tol_m=0.0), "retreat", oid
        return IDLE, None, None

    def _out_of(
        self, p: np.ndarray, a: np.ndarray, b: np.ndarray, clear_m: float
    ) -> np.ndarray | None:
        """A point just over ``clear_m`` from the segment a-b, beside ``p`` (on the table),
        when ``p`` is closer than that to it; None when it is clear already."""
        ab = b - a
        t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
        nearest = a + t * ab
        off = p - nearest
        dist = float(np.hypot(*off))
        if dist >= clear_m:
            return None
        away = (
            off / dist
            if dist > 1e-9
            else np.array([-ab[1], ab[0]]) / max(float(np.hypot(*ab)), 1e-9)
        )
        w, h = self.scene.table.width_m, self.scene.table.height_m
        margin = ROBOT_HALF_M * 2
        lo, hi = np.array([margin, margin]), np.array([w - margin, h - margin])
        aim = nearest + away * (clear_m + LANE_MARGIN_M)
        if not (np.all(aim >= lo) and np.all(aim <= hi)):
            aim = nearest - away * (clear_m + LANE_MARGIN_M)  # the other side
        return np.clip(aim, lo, hi)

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
