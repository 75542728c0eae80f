"""Intruder attack: when an intruder appears, the robots surround it in an even ring.

The scene: an intruder of random shape, colour and size appears 1-2 s in, somewhere near
the table's middle; the robots start anywhere else. Success (the paper's): every robot on
the ring of the task's radius, evenly spaced, the intruder inside their hull.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from lfdc.sim.demonstrators.base import IDLE, Demonstrator, Program, angle_of
from lfdc.sim.families.registry import SceneParts, TaskFamily
from lfdc.sim.placement import COLOURS, Placer, random_heading, robots_in
from lfdc.sim.scene import LeaderPath, ObjectSpec, Scene, ZoneSpec
from lfdc.sim.success import (
    RING_GAP_TOL_RAD,
    RING_HOLD_S,
    RING_RADIUS_TOL_M,
    Rollout,
    Verdict,
    judged_robot_poses,
    object_index,
    ring_held,
)

RING_RADIUS_M = 0.12
# Evaluation scenes (lfdc eval): the intruder moves after appearing in half of them, those
# whose default_rng([scene seed, MOVING_STREAM]).random() < MOVING_FRACTION; the same
# generator draws its route, so the other draws of the scene stay as they were.
MOVING_STREAM = 31
MOVING_FRACTION = 0.5
MOVING_AFTER_S = 0.5  # it starts moving this long after appearing
MOVING_DISTANCE_M = (0.04, 0.07)  # one straight drift
MOVING_SPEED_MPS = (0.015, 0.025)


def generate(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """The intruder and ``n`` robots (the ring's room kept free of robots)."""
    objects: list[ObjectSpec] = []
    zones: list[ZoneSpec] = []
    size = float(rng.uniform(0.04, 0.06))
    ix, iy = float(rng.uniform(0.30, 0.50)), float(rng.uniform(0.25, 0.35))
    placer.reserve(ix, iy, 0.16)  # the ring the robots will form
    objects.append(
        ObjectSpec(
            id="intruder",
            kind="intruder",
            shape=str(rng.choice(["box", "cylinder", "triangle"])),  # type: ignore[arg-type]
            colour=str(rng.choice(COLOURS)),
            size_m=round(size, 4),
            mass_kg=1.0,
            friction=1.0,
            x=round(ix, 4),
            y=round(iy, 4),
            theta=round(random_heading(rng), 4),
            appear_s=round(float(rng.uniform(1.0, 2.0)), 2),
        )
    )
    rob = robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.55))
    return rob, objects, zones


def moving_intruder(scene: Scene) -> Scene:
    """``scene`` with, for half the seeds (see ``MOVING_STREAM``), an intruder that drifts
    along a straight line after it appears; the other half unchanged."""
    rng = np.random.default_rng([scene.seed, MOVING_STREAM])
    if rng.random() >= MOVING_FRACTION:
        return scene
    objects = []
    for o in scene.objects:
        if o.kind == "intruder":
            ang = float(rng.uniform(-math.pi, math.pi))
            dist = float(rng.uniform(*MOVING_DISTANCE_M))
            end = (round(o.x + dist * math.cos(ang), 4), round(o.y + dist * math.sin(ang), 4))
            path = LeaderPath(
                waypoints=[(o.x, o.y), end],
                speed_mps=round(float(rng.uniform(*MOVING_SPEED_MPS)), 4),
                start_s=round(o.appear_s + MOVING_AFTER_S, 2),
            )
            o = o.model_copy(update={"path": path})
        objects.append(o)
    return scene.model_copy(update={"objects": objects})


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
        if not np.all(np.abs(r - RING_RADIUS_M) < RING_RADIUS_TOL_M):
            return False
        ang = np.sort([angle_of(q - c) for q in p])
        gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * math.pi]))
        return bool(gaps.min() > 0.6 * 2 * math.pi / self.n)


def check(rollout: Rollout, params: Mapping[str, Any]) -> Verdict:
    """The robots encircle the intruder over the last ``RING_HOLD_S``."""
    poses = judged_robot_poses(rollout, params)
    j = object_index(rollout, "intruder")
    return ring_held(
        poses[:, :, :2],
        rollout.object_poses[:, j, :2],
        float(params.get("radius_m", RING_RADIUS_M)),
        hold_s=float(params.get("hold_s", RING_HOLD_S)),
        dt_s=rollout.dt_s,
        radius_tol_m=float(params.get("radius_tol_m", RING_RADIUS_TOL_M)),
        gap_tol_rad=float(params.get("gap_tol_rad", RING_GAP_TOL_RAD)),
    )


FAMILY = TaskFamily(
    name="intruder_attack",
    seed_index=0,
    generate=generate,
    demonstrator=IntruderAttack,
    check=check,
    default_robots=3,
    check_params={"formation_ring": {"radius_m": "radius_m"}},
    reference_kind="intruder",
    description="surround an intruder that appears, in an evenly spaced ring",
    evaluation_variant=moving_intruder,
)
