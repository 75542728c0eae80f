"""Faults drawn for a trial: which robot, when and for how long, from the scene's seed.

``with_faults(scene, kinds)`` returns the scene with the named faults switched on. Every
draw comes from its own generator seeded with ``(scene.seed, FAULT_STREAM, kind index)``,
so a scene's faults never change when other kinds are added or asked for alongside, and a
trial with faults reproduces from its scene seed alone.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from lfdc.errors import LfdcError
from lfdc.sim.scene import FAULT_KINDS, FaultKind, FaultsSpec, RobotFault, Scene, SlipFault
from lfdc.suggest import did_you_mean

FAULT_STREAM = 23  # mixed into the seed: no other draw of a scene uses this stream
# When a robot fault starts: the robots are on their way (intruders appear 1-2 s in,
# leaders start 3.5-4.5 s in).
FAULT_START_S = (1.5, 5.0)
MARKER_HIDDEN_S = (1.0, 2.0)  # a marker covered for a while
STUCK_S = (2.0, 4.0)  # wheels stalled for a few seconds
SLIP_S = (3.0, 6.0)
SLIP_TRACTION = (0.3, 0.6)  # fraction of the wheels' motion the robot makes while slipping


def parse_faults(text: str | Iterable[str] | None) -> tuple[FaultKind, ...]:
    """``"hand,stuck"`` -> ("hand", "stuck"); an unknown name is one clear error."""
    if text is None:
        return ()
    names = [n.strip() for n in (text.split(",") if isinstance(text, str) else text)]
    out: list[FaultKind] = []
    for name in names:
        if not name:
            continue
        if name not in FAULT_KINDS:
            raise LfdcError(
                f"unknown fault '{name}'{did_you_mean(name, FAULT_KINDS)}; "
                f"one or more of {', '.join(FAULT_KINDS)}"
            )
        if name not in out:
            out.append(name)  # type: ignore[arg-type]
    return tuple(out)


def with_faults(scene: Scene, kinds: Iterable[FaultKind]) -> Scene:
    """``scene`` with the faults of ``kinds``, each drawn from the scene's seed."""
    kinds = tuple(kinds)
    if not kinds:
        return scene
    update: dict[str, object] = {}
    robots = [r.id for r in scene.robots]
    for kind in kinds:
        rng = np.random.default_rng([scene.seed, FAULT_STREAM, FAULT_KINDS.index(kind)])
        if kind == "hand":
            continue
        robot = int(rng.choice(robots))
        start = round(float(rng.uniform(*FAULT_START_S)), 2)
        span = {"marker": MARKER_HIDDEN_S, "stuck": STUCK_S, "slip": SLIP_S}[kind]
        duration = round(float(rng.uniform(*span)), 2)
        if kind == "slip":
            traction = round(float(rng.uniform(*SLIP_TRACTION)), 2)
            update[kind] = SlipFault(
                robot=robot, start_s=start, duration_s=duration, traction=traction
            )
        else:
            update[kind] = RobotFault(robot=robot, start_s=start, duration_s=duration)
    faults = scene.faults.model_copy(update=update)
    camera = scene.camera
    if "hand" in kinds:
        effects = camera.effects.model_copy(update={"hand_occluder": True})
        camera = camera.model_copy(update={"effects": effects})
    return scene.model_copy(update={"faults": faults, "camera": camera})


__all__ = ["FAULT_STREAM", "FaultsSpec", "parse_faults", "with_faults"]
