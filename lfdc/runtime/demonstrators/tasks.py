"""The five paper tasks as teleoperation scripts (intruder attack ... colour sorting)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.runtime.demonstrators.base import IDLE, Demonstrator, Program, angle_of
from lfdc.runtime.demonstrators.teleop import unit

RING_RADIUS_M = 0.12
FOLLOW_SPACING_M = 0.08


class IntruderAttack(Demonstrator):
    """When the intruder appears, the robots surround it in an evenly spaced ring."""

    def setup(self) -> None:
        self.intruder = next(o for o in self.scene.objects if o.kind == "intruder")
        self.slots: list[np.ndarray] | None = None
        self.radius = RING_RADIUS_M + float(self.rng.uniform(-0.005, 0.005))

    def _assign(self) -> list[np.ndarray]:
        c = self.obj(self.intruder.id)[:2]
        poses = self.world.robot_poses()[:, :2]
        order = sorted(range(self.n), key=lambda i: angle_of(poses[i] - c))
        best, best_cost = None, math.inf
        for k in range(72):
            phi0 = 2 * math.pi * k / 72
            slots = [
                c
                + self.radius
                * np.array(
                    [
                        math.cos(phi0 + 2 * math.pi * j / self.n),
                        math.sin(phi0 + 2 * math.pi * j / self.n),
                    ]
                )
                for j in range(self.n)
            ]
            slots.sort(key=lambda s: angle_of(s - c))
            for shift in range(self.n):
                cost = sum(
                    float(np.hypot(*(poses[order[j]] - slots[(j + shift) % self.n])))
                    for j in range(self.n)
                )
                if cost < best_cost:
                    best_cost = cost
                    best = {order[j]: slots[(j + shift) % self.n] for j in range(self.n)}
        assert best is not None
        return [best[i] for i in range(self.n)]

    def program(self, i: int) -> Program:
        oid = self.intruder.id
        while not self.world.object_visible()[oid]:
            yield IDLE, None, None
        if self.slots is None:
            self.slots = self._assign()
        slot = self.slots[i] + self.rng.uniform(-0.004, 0.004, 2)
        c = self.obj(oid)[:2]
        yield from self.approach(
            i,
            lambda: slot,
            avoid=oid,
            target=oid,
            face=lambda: angle_of(c - self.pose(i)[:2]),
            overshoot=True,
        )

    def success(self) -> bool:
        c = self.obj(self.intruder.id)[:2]
        p = self.world.robot_poses()[:, :2]
        r = np.hypot(*(p - c).T)
        if not np.all(np.abs(r - RING_RADIUS_M) < 0.03):
            return False
        ang = np.sort([angle_of(q - c) for q in p])
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * math.pi]))
        return bool(gaps.min() > 0.6 * 2 * math.pi / self.n)


class LeaderFollower(Demonstrator):
    """Robots line up behind the moving leader at ~8 cm spacing and follow its trail."""

    def setup(self) -> None:
        scene = self.scene
        self.leader = next(o for o in scene.objects if o.kind == "leader")
        path = self.leader.path
        assert path is not None  # the scene model guarantees a leader has a path
        points = path.points()
        p0, p1 = np.array(points[0]), np.array(points[1])
        self.dir0 = unit(p1 - p0)
        self.trail = [p0.copy()]
        self.trail_s = [0.0]
        self.end_s = path.start_s + path.length_m() / path.speed_mps
        self.order = self._assign()

    def _assign(self) -> list[int]:
        poses = self.world.robot_poses()[:, :2]
        best, best_cost = list(range(self.n)), math.inf
        for perm in itertools.permutations(range(self.n)):
            cost = sum(float(np.hypot(*(poses[i] - self.slot_at(perm[i])))) for i in range(self.n))
            if cost < best_cost:
                best, best_cost = list(perm), cost
        return best

    def control(self) -> np.ndarray:
        p = self.obj(self.leader.id)[:2]
        step = float(np.hypot(*(p - self.trail[-1])))
        if step > 0.002:
            self.trail.append(p.copy())
            self.trail_s.append(self.trail_s[-1] + step)
        return super().control()

    def slot_at(self, rank: int) -> np.ndarray:
        """The point on the leader's trail ``(rank + 1) * spacing`` behind it."""
        s = self.trail_s[-1] - FOLLOW_SPACING_M * (rank + 1)
        if s <= 0:
            return self.trail[0] + self.dir0 * s
        k = int(np.searchsorted(self.trail_s, s)) - 1
        k = max(0, min(k, len(self.trail) - 2))
        f = (s - self.trail_s[k]) / max(self.trail_s[k + 1] - self.trail_s[k], 1e-9)
        return self.trail[k] + f * (self.trail[k + 1] - self.trail[k])

    def program(self, i: int) -> Program:
        rank = self.order[i]
        yield from self.wait(self.teleop.reaction_delay_s())
        while self.world.time_s < self.end_s + 1.0:
            p = self.pose(i)
            g = self.slot_at(rank)
            moving = self.leader.path.start_s <= self.world.time_s <= self.end_s  # type: ignore[union-attr]
            ff = self.leader.path.speed_mps if moving else 0.0  # type: ignore[union-attr]
            yield self.teleop.goto(i, p, g, 0.12, feedforward_mps=ff), "approach", self.leader.id

    def success(self) -> bool:
        p = self.world.robot_poses()[:, :2]
        return all(
            float(np.hypot(*(p[i] - self.slot_at(self.order[i])))) < 0.03 for i in range(self.n)
        )


class ObjectTransport(Demonstrator):
    """Two robots push the box together into the goal zone, then detach and retreat."""

    def setup(self) -> None:
        scene = self.scene
        self.box = next(o for o in scene.objects if o.kind == "object")
        self.zone = scene.zones[0]
        c = np.array([self.box.x, self.box.y])
        d = unit(np.array([self.zone.x, self.zone.y]) - c)
        n = np.array([-d[1], d[0]])
        poses = self.world.robot_poses()[:, :2]
        side = float((poses[0] - c) @ n) >= float((poses[1] - c) @ n) if self.n > 1 else True
        self.lateral = {0: 0.023 if side else -0.023, 1: -0.023 if side else 0.023}

    def goal(self) -> np.ndarray:
        return np.array([self.zone.x, self.zone.y])

    def delivered(self) -> bool:
        """Well inside the zone: the centre 3 cm or more from every edge."""
        c = self.obj(self.box.id)[:2]
        z = self.zone
        return abs(c[0] - z.x) <= z.width_m / 2 - 0.03 and abs(c[1] - z.y) <= z.height_m / 2 - 0.03

    def program(self, i: int) -> Program:
        if i > 1:
            return
        team = (0, 1) if self.n > 1 else (0,)
        yield from self.push(i, self.box.id, self.goal, self.lateral[i], self.delivered, team=team)
        yield from self.detach_and_retreat(i, self.box.id)

    def success(self) -> bool:
        c = self.obj(self.box.id)[:2]
        z = self.zone
        return abs(c[0] - z.x) <= z.width_m / 2 and abs(c[1] - z.y) <= z.height_m / 2


class ObjectRotate(Demonstrator):
    """Two robots push on opposite corners to turn the box half a turn, then back off."""

    def setup(self) -> None:
        scene = self.scene
        self.box = next(o for o in scene.objects if o.kind == "object")
        self.turned = 0.0
        self.last = float(self.obj(self.box.id)[2])
        self.goal_turn = math.pi + float(self.rng.uniform(-0.03, 0.03))
        self.arm = 0.42 * self.box.size_m

    def control(self) -> np.ndarray:
        th = float(self.obj(self.box.id)[2])
        self.turned += wrap_angle(th - self.last)
        self.last = th
        return super().control()

    def _local(self, i: int, lead: float, extra: float) -> np.ndarray:
        c = self.obj(self.box.id)
        sgn = 1.0 if i == 0 else -1.0
        half = self.box.size_m / 2 + 0.02
        local = np.array([sgn * self.arm, -sgn * (half + extra)])
        a = float(c[2]) + lead
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        return c[:2] + rot @ local

    def program(self, i: int) -> Program:
        if i > 1:
            return
        oid = self.box.id
        sgn = 1.0 if i == 0 else -1.0
        face = lambda: float(self.obj(oid)[2]) + sgn * math.pi / 2  # noqa: E731
        yield from self.approach(
            i, lambda: self._local(i, 0.0, 0.03), avoid=oid, target=oid, face=face
        )
        for _ in range(round(3.0 / self.tick_s)):
            if self.touching(i, oid):
                break
            yield (
                self.teleop.goto(i, self.pose(i), self._local(i, 0.0, -0.01), 0.04, tol_m=0.0),
                "move_to_contact",
                oid,
            )
        self.ready.add(i)
        yield from self.wait_for_team((0, 1))
        for _ in range(round(60.0 / self.tick_s)):
            if self.turned >= self.goal_turn:
                break
            remaining = self.goal_turn - self.turned
            lead = min(0.35, 0.1 + remaining)
            yield (
                self.teleop.goto(
                    i,
                    self.pose(i),
                    self._local(i, lead, -0.015),
                    0.05,
                    feedforward_mps=0.02,
                    tol_m=0.0,
                ),
                "rotate",
                oid,
            )
        yield from self.detach_and_retreat(i, oid)

    def success(self) -> bool:
        return abs(self.turned - math.pi) < math.radians(10)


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
                yield IDLE, None, None
            goal = self._goal(oid)

            def done(oid: str = oid) -> bool:
                return self.in_zone(oid, margin_m=0.025)

            def where(goal: np.ndarray = goal) -> np.ndarray:
                return goal

            yield from self.push(i, oid, where, 0.0, done, speed=0.05)
            yield from self.detach_and_retreat(i, oid, back_m=0.05)
            self.turn += 1

    def in_zone(self, oid: str, margin_m: float = 0.0) -> bool:
        c = self.obj(oid)[:2]
        z = self.zone_of[oid]
        return (
            abs(c[0] - z.x) <= z.width_m / 2 - margin_m
            and abs(c[1] - z.y) <= z.height_m / 2 - margin_m
        )

    def success(self) -> bool:
        return all(self.in_zone(o.id) for o in self.items)


DEMONSTRATORS: dict[str, type[Demonstrator]] = {
    "intruder_attack": IntruderAttack,
    "leader_follower": LeaderFollower,
    "object_transport": ObjectTransport,
    "object_rotate": ObjectRotate,
    "colour_sorting": ColourSorting,
}
