"""Random scenes per task family, for demonstrations, training and tests.

Everything is drawn from one ``numpy`` generator seeded with ``seed``, so a scene is a pure
function of (task, seed, robots). Bodies are placed by rejection sampling with a clearance,
and every generated scene passes the same checks as a scene file.
"""

from __future__ import annotations

import math

import numpy as np

from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.errors import LfdcError
from lfdc.runtime.scene import (
    TASK_FAMILIES,
    CameraSpec,
    CirclePath,
    EffectsSpec,
    LeaderPath,
    ObjectSpec,
    RobotSpec,
    Scene,
    TableSpec,
    ZoneSpec,
    check_scene,
    object_outline,
)

COLOURS = sorted(PALETTE_BGR)
ROBOT_SIZE_M = 0.04
DEFAULT_ROBOTS = {
    "intruder_attack": 3,
    "leader_follower": 3,
    "object_transport": 2,
    "object_rotate": 2,
    "colour_sorting": 2,
}


class _Placer:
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


def _heading(rng: np.random.Generator) -> float:
    return float(rng.uniform(-math.pi, math.pi))


def _robots_in(
    placer: _Placer,
    rng: np.random.Generator,
    n: int,
    xr: tuple[float, float],
    yr: tuple[float, float],
) -> list[RobotSpec]:
    out = []
    for i in range(n):
        x, y = placer.place(xr, yr, ROBOT_SIZE_M * 0.71, clearance=0.02)
        out.append(RobotSpec(id=i, x=round(x, 4), y=round(y, 4), theta=round(_heading(rng), 4)))
    return out


def _effects(seed: int) -> CameraSpec:
    return CameraSpec(
        effects=EffectsSpec(
            seed=seed, noise_sigma=3.0, blur_sigma_px=0.6, lighting_gradient=0.15, tilt_px=2.0
        )
    )


def generate(task: str, seed: int, robots: int | None = None) -> Scene:
    """See :func:`lfdc.runtime.scene.generate_scene`."""
    if task not in TASK_FAMILIES:
        from lfdc.dsl.yamlio import did_you_mean

        raise LfdcError(
            f"unknown task '{task}'{did_you_mean(task, TASK_FAMILIES)}; one of {', '.join(TASK_FAMILIES)}"
        )
    if robots is not None and not 1 <= robots <= 10:
        raise LfdcError(f"robots must be 1..10, got {robots}")
    rng = np.random.default_rng([seed, TASK_FAMILIES.index(task)])
    table = TableSpec()
    placer = _Placer(rng, table)
    # Keep the corner markers clear.
    for cx in (0.035, table.width_m - 0.035):
        for cy in (0.035, table.height_m - 0.035):
            placer.reserve(cx, cy, 0.036)
    n = robots if robots is not None else DEFAULT_ROBOTS[task]
    objects: list[ObjectSpec] = []
    zones: list[ZoneSpec] = []
    rob: list[RobotSpec]
    if task == "intruder_attack":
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
                theta=round(_heading(rng), 4),
                appear_s=round(float(rng.uniform(1.0, 2.0)), 2),
            )
        )
        rob = _robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.55))
    elif task == "leader_follower":
        if n > 5:
            raise LfdcError(f"leader_follower supports at most 5 robots on this table, got {n}")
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
        rob = _robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.13))
    elif task in ("object_transport", "object_rotate"):
        size = float(rng.uniform(0.08, 0.10))
        if task == "object_transport":
            bx, by = placer.place((0.18, 0.62), (0.18, 0.42), size * 0.71, 0.02)
        else:
            bx, by = placer.place((0.30, 0.50), (0.25, 0.35), size * 0.71, 0.02)
        objects.append(
            ObjectSpec(
                id="box",
                shape="box",
                colour=str(rng.choice(COLOURS)),
                size_m=round(size, 4),
                mass_kg=round(float(rng.uniform(0.15, 0.25)), 3),
                friction=round(float(rng.uniform(0.3, 0.5)), 3),
                x=round(bx, 4),
                y=round(by, 4),
                theta=round(float(rng.uniform(-0.4, 0.4)), 4),
                marked=task == "object_rotate",
            )
        )
        if task == "object_transport":
            for _ in range(1000):
                zx, zy = float(rng.uniform(0.12, 0.68)), float(rng.uniform(0.12, 0.48))
                if 0.25 <= math.hypot(zx - bx, zy - by) <= 0.40:
                    break
            zones.append(
                ZoneSpec(
                    id="goal",
                    colour=str(rng.choice(COLOURS)),
                    x=round(zx, 4),
                    y=round(zy, 4),
                    width_m=0.15,
                    height_m=0.15,
                )
            )
        # Keep the box's surroundings free for the pushers to get around it.
        placer.discs[-1] = (bx, by, size * 0.71 + 0.05)
        rob = _robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.55))
    else:  # colour_sorting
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
        rob = _robots_in(placer, rng, n, (0.05, 0.75), (0.20, 0.40))
    scene = Scene(
        task=task,  # type: ignore[arg-type]
        seed=seed,
        table=table,
        camera=_effects(seed),
        robots=rob,
        objects=objects,
        zones=zones,
    )
    check_scene(scene, None, f"<generated {task} seed {seed}>")
    return scene


__all__ = ["generate", "object_outline"]
