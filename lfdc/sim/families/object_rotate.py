"""Object rotate: two robots push on opposite corners to turn a box half a turn.

Success (the paper's): the box turned by the target angle (180 degrees) within 2 degrees,
either way for a half turn.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.sim.demonstrators.base import Demonstrator, Program
from lfdc.sim.families.boxes import box_scene
from lfdc.sim.families.registry import SceneParts, TaskFamily
from lfdc.sim.placement import Placer
from lfdc.sim.success import TURN_TOL_RAD, Rollout, Verdict, object_turned


def generate(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """A marked box near the table's middle, with room around it."""
    return box_scene(rng, placer, n, with_zone=False)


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


def check(rollout: Rollout, params: Mapping[str, Any]) -> Verdict:
    """The box's heading from the first to the last sample turned by ``target_rad``."""
    return object_turned(
        float(rollout.object_poses[0, 0, 2]),
        float(rollout.object_poses[-1, 0, 2]),
        target_rad=float(params.get("target_rad", math.pi)),
        tol_rad=float(params.get("tol_rad", TURN_TOL_RAD)),
    )


FAMILY = TaskFamily(
    name="object_rotate",
    seed_index=3,
    generate=generate,
    demonstrator=ObjectRotate,
    check=check,
    default_robots=2,
    check_params={"object_pose": {"target_rad": "rotation_rad"}},
    reference_kind="object",
    description="turn a box half a turn in place by pushing opposite corners",
)
