"""Placing bodies in a random scene: what every family's scene generator shares.

Bodies are placed by rejection sampling with a clearance from one seeded ``numpy``
generator; the table, the corner markers' room and the camera are the same for all families
(:meth:`lfdc.sim.families.registry.TaskFamily.generate_scene` puts them together).
"""

from __future__ import annotations

import math

import numpy as np

from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.errors import LfdcError
from lfdc.robot import DEFAULT_ROBOT
from lfdc.sim.scene import (
    CameraSpec,
    EffectsSpec,
    RobotSpec,
    TableSpec,
)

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


__all__ = [
    "COLOURS",
    "CORNER_CLEARANCE_M",
    "Placer",
    "default_camera",
    "random_heading",
    "robots_in",
]
