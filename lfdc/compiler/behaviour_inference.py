"""Goals of behaviour tasks: a ring around what appeared, a line behind what moved by itself."""

from __future__ import annotations

import numpy as np

from lfdc.compiler.keypoints import appearance_frame
from lfdc.compiler.segments import RobotSegment
from lfdc.compiler.signals import Signals
from lfdc.compiler.task_builder import Inferred, TaskBuilder, rounded
from lfdc.dsl import entities as ent
from lfdc.dsl import goals
from lfdc.dsl.graph import Provenance, Segment


def infer_behaviour(
    b: TaskBuilder, entities: ent.Entities, active: dict[int, list[RobotSegment]], kind: str
) -> Inferred:
    sig = b.sig
    k = b.kinds.index(kind)
    robots = sorted(active)
    role = "encircler" if kind == "intruder" else "follower"
    b.names.roles = {r: role for r in robots}
    entities.roles.append(
        ent.Role(
            id=role,
            robots=ent.RobotCount(min=1 if kind == "leader" else 2),
            demo_robots=robots,
            description="every robot takes a slot on the ring"
            if kind == "intruder"
            else "robots line up behind the leader",
        )
    )
    j_of = {rid: j for j, rid in enumerate(sig.robot_ids)}
    target = b.names.objects[k]
    if kind == "intruder":
        start = b.keypoint_at(appearance_frame(sig, k) or 0, prefer="behaviour_trigger")
        end_frame = max(max(s.end for s in active[r] if s.label != "idle") for r in robots)
        last = min(end_frame, sig.frame_count - 1)
        c = sig.object_xy[last, k]
        radii = [float(np.hypot(*(sig.robot_xy[last, j_of[r]] - c))) for r in robots]
        goal = goals.FormationRingGoal(
            target=target, radius_m=rounded(float(np.mean(radii)), 0.005), tolerance_m=0.02
        )
        comment = f"every encircler drives to its slot on an even ring of {goal.radius_m * 100:.1f} cm around the intruder"
        end = b.keypoint_at(last, tuple(robots))
        timeout = 30.0
    else:
        moving = np.flatnonzero(sig.object_moving[:, k])
        first = int(moving[0]) if len(moving) else 0
        last_move = int(moving[-1]) if len(moving) else sig.frame_count - 1
        start = b.keypoint_at(first, prefer="behaviour_trigger")
        spacing = _line_spacing(sig, k, [j_of[r] for r in robots], first, last_move)
        goal = goals.FormationLineGoal(
            leader=target, spacing_m=rounded(spacing, 0.005), tolerance_m=0.03
        )
        comment = f"line up behind the leader, one robot every {goal.spacing_m * 100:.1f} cm, and keep the line"
        end = b.keypoint_at(sig.frame_count - 1)
        timeout = max(60.0, 2 * sig.frame_count / sig.fps)
    if b.keypoint_frame(end) <= b.keypoint_frame(start):
        end = b.keypoint_after(start)  # the robots were done before the trigger was seen
    segment = Segment(
        id="s_encircle" if kind == "intruder" else "s_follow",
        roles=[role],
        label="approach",
        skill="approach@1",
        start=start,
        end=end,
        goal=goal,
        timeout_s=timeout,
        provenance=Provenance(
            frames=(b.keypoint_frame(start), b.keypoint_frame(end)), robots=robots
        ),
    )
    return Inferred(
        family="intruder_attack" if kind == "intruder" else "leader_follower",
        entities=entities,
        keypoints=b.ordered_keypoints(),
        segments=[segment],
        edges=[],
        learn=[],
        comments={segment.id: comment},
    )


def _line_spacing(sig: Signals, k: int, js: list[int], first: int, last: int) -> float:
    """Median gap along the line (leader to first robot, then robot to robot) while it moved."""
    frames = range(first + (last - first) // 2, last + 1, max(1, (last - first) // 40 or 1))
    gaps = []
    for f in frames:
        pts = [sig.object_xy[f, k]]
        rest = sorted(js, key=lambda j: float(np.hypot(*(sig.robot_xy[f, j] - pts[0]))))
        pts += [sig.robot_xy[f, j] for j in rest]
        gaps += [float(np.hypot(*(pts[i + 1] - pts[i]))) for i in range(len(pts) - 1)]
    return float(np.median(gaps)) if gaps else 0.08
