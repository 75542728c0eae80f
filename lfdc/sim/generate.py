"""Random scenes of a task family, for demonstrations, training, trials and tests.

Everything is drawn from one ``numpy`` generator seeded with ``(seed, family.seed_index)``,
so a scene is a pure function of (family, seed, robots). Bodies are placed by rejection
sampling with a clearance, and every generated scene passes the same checks as a scene file.
Each family draws its own bodies (:attr:`TaskFamily.generate`); the table, the corner
markers' room and the camera are the same for all.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.errors import LfdcError
from lfdc.robot import DEFAULT_ROBOT
from lfdc.sim.scene import (
    MAX_ROBOTS,
    CameraSpec,
    EffectsSpec,
    RobotSpec,
    Scene,
    TableSpec,
    check_scene,
)

if TYPE_CHECKING:
    from lfdc.sim.families.registry import FamilyRegistry

COLOURS = sorted(PALETTE_BGR)
# Corner markers' centres are this far in from the table's corners; keep them clear.
CORNER_CLEARANCE_M = (0.035, 0.036)


class Placer:
    """Rejection sampler keeping every footprint apart by a clearance."""

    def __init__(self, rng: np.random.Generator, table: TableSpec) -> None:
        self.rng = rng
        self.table = table
        self.discs: list[tuple[float, float, float]] = []  # x, y, bounding radius

    def free(self, x: float, y: float, r: float, clearance: float) -> bool:
        if not (r <= x <= self.table.width_m - r and r <= y <= self.table.height_m - r):
            return False
        return all(math.hypot(x - ox, y - oy) >= r + orr + clearance for ox, oy, orr in self.discs)

    def place(
        self, xr: tuple[float, float], yr: tuple[float, float], r: float, clearance: float = 0.02
    ) -> tuple[float, float]:
        for _ in range(2000):
            x = float(self.rng.uniform(*xr))
            y = float(self.rng.uniform(*yr))
            if self.free(x, y, r, clearance):
                self.discs.append((x, y, r))
                return x, y
        raise LfdcError(
            f"could not place a body of radius {r:.3f} m in x{xr} y{yr}: table too full"
        )

    def reserve(self, x: float, y: float, r: float) -> None:
        self.discs.append((x, y, r))


def random_heading(rng: np.random.Generator) -> float:
    return float(rng.uniform(-math.pi, math.pi))


def robots_in(
    placer: Placer,
    rng: np.random.Generator,
    n: int,
    xr: tuple[float, float],
    yr: tuple[float, float],
) -> list[RobotSpec]:
    out = []
    for i in range(n):
        x, y = placer.place(xr, yr, DEFAULT_ROBOT.size_m * 0.71, clearance=0.02)
        out.append(
            RobotSpec(id=i, x=round(x, 4), y=round(y, 4), theta=round(random_heading(rng), 4))
        )
    return out


def default_camera(seed: int) -> CameraSpec:
    """The generator's camera: mild noise, blur, light gradient and tilt, seeded by the scene."""
    return CameraSpec(
        effects=EffectsSpec(
            seed=seed, noise_sigma=3.0, blur_sigma_px=0.6, lighting_gradient=0.15, tilt_px=2.0
        )
    )


def generate_scene(
    family: str, seed: int, robots: int | None = None, *, families: FamilyRegistry | None = None
) -> Scene:
    """A random scene of ``family``; the same (family, seed, robots) gives the same scene."""
    from lfdc.sim.families import FAMILIES

    spec = (families or FAMILIES).get(family)
    n = robots if robots is not None else spec.default_robots
    if not 1 <= n <= min(spec.max_robots, MAX_ROBOTS):
        raise LfdcError(
            f"{family} scenes take 1..{min(spec.max_robots, MAX_ROBOTS)} robots on this table, got {n}"
        )
    rng = np.random.default_rng([seed, spec.seed_index])
    table = TableSpec()
    placer = Placer(rng, table)
    inset, radius = CORNER_CLEARANCE_M
    for cx in (inset, table.width_m - inset):
        for cy in (inset, table.height_m - inset):
            placer.reserve(cx, cy, radius)
    rob, objects, zones = spec.generate(rng, placer, n, seed)
    scene = Scene(
        task=family,
        seed=seed,
        table=table,
        camera=default_camera(seed),
        robots=rob,
        objects=objects,
        zones=zones,
    )
    check_scene(scene, None, f"<generated {family} seed {seed}>")
    return scene


__all__ = ["COLOURS", "Placer", "default_camera", "generate_scene", "random_heading", "robots_in"]
