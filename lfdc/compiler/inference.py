"""Task policy inference: labelled robot segments -> roles, goals and a task graph.

Goals are inferred relative to reference entities so the task generalises: a ring's radius
around whatever appeared (the intruder), a line's spacing behind whatever moved by itself
(the leader), an object's pose relative to the zone it was pushed into, or the zone chosen
by the object's own colour when every object went to the zone of its colour.
"""

from __future__ import annotations

from lfdc.compiler.behaviour_inference import infer_behaviour
from lfdc.compiler.contact_inference import infer_contact
from lfdc.compiler.keypoints import DemoKeypoint
from lfdc.compiler.segments import RobotSegment
from lfdc.compiler.signals import Signals
from lfdc.compiler.task_builder import Inferred, TaskBuilder
from lfdc.compiler.tracks import Tracks
from lfdc.errors import VisionError
from lfdc.skills_lib.registry import SkillRegistry


def infer_task(
    tracks: Tracks,
    sig: Signals,
    keypoints: list[DemoKeypoint],
    segments: list[RobotSegment],
    registry: SkillRegistry,
) -> Inferred:
    """Roles, entities, goals, keypoints, segments and edges from labelled robot segments."""
    b = TaskBuilder(tracks, sig, keypoints)
    by_robot: dict[int, list[RobotSegment]] = {}
    for s in segments:
        by_robot.setdefault(s.robot, []).append(s)
    entities = b.entities(by_robot)
    active = {rid: segs for rid, segs in by_robot.items() if any(s.label != "idle" for s in segs)}
    if not active:
        raise VisionError(f"{tracks.source}: no robot did anything the compiler recognises")
    kinds = b.kinds
    if "intruder" in kinds:
        return infer_behaviour(b, entities, active, "intruder")
    if "leader" in kinds:
        return infer_behaviour(b, entities, active, "leader")
    return infer_contact(b, entities, active, registry)
