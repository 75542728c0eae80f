"""Leader follower: the robots line up behind a moving leader and follow its trail.

The scene: a leader (a cylinder on a rail) starts 3.5-4.5 s in along a polyline or an arc;
the robots start along the bottom edge. Success: each robot within the tolerance of its
slot back along the leader's path for the last seconds of the run.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from lfdc.sim.demonstrators.base import Demonstrator, Program
from lfdc.sim.demonstrators.teleop import unit
from lfdc.sim.families.registry import SceneParts, TaskFamily
from lfdc.sim.placement import COLOURS, Placer, robots_in
from lfdc.sim.scene import CirclePath, LeaderPath, ObjectSpec, ZoneSpec
from lfdc.sim.success import (
    LINE_HOLD_S,
    LINE_TOL_M,
    Rollout,
    Verdict,
    judged_robot_poses,
    line_held,
    object_index,
)

FOLLOW_SPACING_M = 0.08


def generate(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """The leader on its route and ``n`` robots along the bottom edge."""
    objects: list[ObjectSpec] = []
    zones: list[ZoneSpec] = []
    # A separate stream picks the route's kind, so polyline scenes keep their seeds.
    circle = n <= 4 and np.random.default_rng([seed, 99]).random() < 0.4
    if circle:
        cx, cy = float(rng.uniform(0.42, 0.48)), float(rng.uniform(0.32, 0.35))
        radius = float(rng.uniform(0.13, 0.15))
        path = LeaderPath(
            circle=CirclePath(
                cx=round(cx, 4), cy=round(cy, 4), radius_m=round(radius, 4),
                start_rad=round(-math.pi / 2, 6),
                sweep_rad=round(float(rng.uniform(1.1, 1.5)) * math.pi, 4),
            ),
            speed_mps=round(float(rng.uniform(0.035, 0.045)), 4),
            start_s=round(float(rng.uniform(3.5, 4.5)), 2),
        )  # fmt: skip
    else:
        x0 = 0.10 + 0.08 * n  # room for the followers' line behind the start
        y0 = float(rng.uniform(0.22, 0.30))
        y1 = float(rng.uniform(0.40, 0.46))
        x1 = float(rng.uniform(0.62, 0.68))
        x2 = float(rng.uniform(0.36, 0.44))
        pts = [(x0, y0), (x1, y0), (x1, y1), (max(x2, 0.12), y1)]
        path = LeaderPath(
            waypoints=[(round(px, 4), round(py, 4)) for px, py in pts],
            speed_mps=round(float(rng.uniform(0.035, 0.045)), 4),
            start_s=round(float(rng.uniform(3.5, 4.5)), 2),
        )
    (sx, sy), (nx, ny) = path.points()[:2]
    objects.append(
        ObjectSpec(
            id="leader",
            kind="leader",
            shape="cylinder",
            colour=str(rng.choice(COLOURS)),
            size_m=0.05,
            x=round(sx, 4),
            y=round(sy, 4),
            theta=round(math.atan2(ny - sy, nx - sx), 4),
            path=path,
        )
    )
    placer.reserve(sx, sy, 0.04)
    rob = robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.13))
    return rob, objects, zones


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


def check(rollout: Rollout, params: Mapping[str, Any]) -> Verdict:
    """The robots held their slots behind the leader for the last ``hold_s``."""
    poses = judged_robot_poses(rollout, params)
    j = object_index(rollout, "leader")
    return line_held(
        poses[:, :, :2],
        rollout.object_poses[:, j],
        float(params.get("spacing_m", FOLLOW_SPACING_M)),
        tol_m=float(params.get("tol_m", LINE_TOL_M)),
        hold_s=float(params.get("hold_s", LINE_HOLD_S)),
        dt_s=rollout.dt_s,
    )


FAMILY = TaskFamily(
    name="leader_follower",
    seed_index=1,
    generate=generate,
    demonstrator=LeaderFollower,
    check=check,
    default_robots=3,
    max_robots=5,
    check_params={"formation_line": {"spacing_m": "spacing_m"}},
    reference_kind="leader",
    description="line up behind a moving leader and follow its trail",
)
