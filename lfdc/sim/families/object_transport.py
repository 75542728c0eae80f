"""Object transport: two robots push a box together into a goal zone.

Success (the paper's): the box's centre within the tolerance (5 cm) of the goal (the zone's
centre unless the task says otherwise).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from lfdc.sim.demonstrators.base import Demonstrator, Program
from lfdc.sim.demonstrators.teleop import unit
from lfdc.sim.families.boxes import box_scene
from lfdc.sim.families.registry import SceneParts, TaskFamily
from lfdc.sim.placement import Placer
from lfdc.sim.success import OBJECT_AT_TOL_M, Rollout, Verdict, object_at


def generate(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """A box to push and the goal zone 25-40 cm away."""
    return box_scene(rng, placer, n, with_zone=True)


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


def check(rollout: Rollout, params: Mapping[str, Any]) -> Verdict:
    """The box's last position within ``tol_m`` of ``goal_xy`` (default: the zone's centre)."""
    zone_centre = rollout.zones[0][1] if rollout.zones else (0.0, 0.0)
    return object_at(
        rollout.object_poses[-1, 0, :2],
        np.asarray(params.get("goal_xy", zone_centre)),
        tol_m=float(params.get("tol_m", OBJECT_AT_TOL_M)),
    )


FAMILY = TaskFamily(
    name="object_transport",
    seed_index=2,
    generate=generate,
    demonstrator=ObjectTransport,
    check=check,
    default_robots=2,
    reference_kind="object",
    description="push a box together into the goal zone",
)
