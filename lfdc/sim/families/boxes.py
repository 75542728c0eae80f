"""The scene of the two box tasks: one box to push, and a goal zone when it is to be moved.

Object transport and object rotate share it, so their boxes are drawn alike: 8-10 cm,
0.15-0.25 kg, friction 0.3-0.5, turned up to 0.4 rad; a rotate box carries a white dot so
a camera sees its heading; a transport zone is 25-40 cm from the box.
"""

from __future__ import annotations

import math

import numpy as np

from lfdc.sim.families.registry import SceneParts
from lfdc.sim.placement import COLOURS, Placer, robots_in
from lfdc.sim.scene import ObjectSpec, ZoneSpec


def box_scene(rng: np.random.Generator, placer: Placer, n: int, *, with_zone: bool) -> SceneParts:
    """The box, the goal zone when ``with_zone``, and ``n`` robots kept clear of the box."""
    objects: list[ObjectSpec] = []
    zones: list[ZoneSpec] = []
    size = float(rng.uniform(0.08, 0.10))
    if with_zone:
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
            marked=not with_zone,
        )
    )
    if with_zone:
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
    rob = robots_in(placer, rng, n, (0.05, 0.75), (0.05, 0.55))
    return rob, objects, zones
