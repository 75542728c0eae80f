"""Goals of contact tasks: per-object cycles of approach, contact, push or turn, detach, retreat.

Robots that work the same object at the same time form one team role; robots that work
alone get a role each. A pushed object's goal is the zone it ended in, or the zone of its
own colour when every pushed object went to the zone of its colour. A cycle that never
pushes or turns its object (a waiting robot stepping out of a partner's way, brushing an
object as it goes) is no part of the task.
Robots that take turns in the demo take them at run time too: a cycle waits for the other
roles' cycles that ended before it touched its object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lfdc.compiler.segments import RobotSegment, turn_snapped
from lfdc.compiler.task_builder import Inferred, TaskBuilder, rounded
from lfdc.dsl import entities as ent
from lfdc.dsl import goals
from lfdc.dsl.graph import Edge, LearnSpec, Provenance, Segment
from lfdc.skills_lib.registry import SkillRegistry

CONTACT_LABELS = ("transport", "rotate")
TOUCHING_LABELS = ("move_to_contact", *CONTACT_LABELS)
CYCLE_ORDER = ("approach", "move_to_contact", "transport", "rotate", "detach", "retreat")


def _approaches_merged(segs: list[RobotSegment]) -> list[RobotSegment]:
    """Consecutive approaches become one, aimed at the object the robot then touches (a
    robot waiting its turn drifts between objects: each drift reads as an approach)."""
    out: list[RobotSegment] = []
    run: list[RobotSegment] = []
    for s in [*(s for s in segs if s.label != "idle"), None]:
        if s is not None and s.label == "approach":
            run.append(s)
            continue
        if run:
            target = s.target if s is not None and s.label in TOUCHING_LABELS else run[-1].target
            out.append(
                RobotSegment(
                    run[0].robot, run[0].start, run[-1].end, target, run[-1].features, "approach"
                )
            )
            run = []
        if s is not None:
            out.append(s)
    return out


def _cycles(segs: list[RobotSegment]) -> list[list[RobotSegment]]:
    """Split a robot's labelled segments into per-object cycles; collapse slip-off repeats.

    A cycle ends where the robot turns to another object, or approaches again after backing
    off (a new turn on the same object)."""
    cycles: list[list[RobotSegment]] = []
    for s in _approaches_merged(segs):
        if cycles and (
            (s.target == cycles[-1][0].target or s.target is None)
            and not (s.label == "approach" and cycles[-1][-1].label in ("detach", "retreat"))
        ):
            cycles[-1].append(s)
        else:
            cycles.append([s])
    out = []
    for cycle in cycles:
        first: dict[str, RobotSegment] = {}
        for s in cycle:
            first.setdefault(s.label, s)
            last = first[s.label]
            first[s.label] = RobotSegment(s.robot, last.start, s.end, s.target, s.features, s.label)
        ordered = sorted(
            first.values(),
            key=lambda s: CYCLE_ORDER.index(s.label) if s.label in CYCLE_ORDER else 99,
        )
        out.append(ordered)
    return out


def library_skill(label: str, registry: SkillRegistry, goal_type: str, robots: int) -> str:
    """The skill a label runs: the newest in the library under that name that takes this goal
    with this many robots (a stored transport skill serves every task that pushes as it
    does); else the next version, to be learned (a stored two-robot transport does not push
    an object one robot pushed alone)."""
    versions = [spec for spec in registry if spec.name == label]
    for spec in reversed(versions):
        if not spec.signature_problems(goal_type, robots, robots):
            return spec.id
    return f"{label}@{versions[-1].version + 1 if versions else 1}"


def infer_contact(
    b: TaskBuilder,
    entities: ent.Entities,
    active: dict[int, list[RobotSegment]],
    registry: SkillRegistry,
) -> Inferred:
    sig = b.sig
    cycles = {
        rid: [c for c in _cycles(segs) if any(s.label in CONTACT_LABELS for s in c)]
        for rid, segs in active.items()
    }
    # Teams: robots whose contact skill on the same object overlaps in time.
    work = [
        (rid, i, next((s for s in c if s.label in CONTACT_LABELS), None))
        for rid, cs in cycles.items()
        for i, c in enumerate(cs)
    ]
    teams: dict[int, list[int]] = {}
    for rid, _, seg in work:
        if seg is None:
            continue
        mates = {
            r
            for r, _, other in work
            if other is not None
            and other.target == seg.target
            and other.start < seg.end
            and seg.start < other.end
        }
        teams[rid] = sorted(mates)
    team_of_all = sorted({tuple(t) for t in teams.values()})
    shared = len(team_of_all) == 1 and len(team_of_all[0]) > 1
    if shared:
        role_of = {r: "pushers" for r in team_of_all[0]}
        entities.roles.append(
            ent.Role(
                id="pushers",
                robots=ent.RobotCount(min=len(team_of_all[0]), max=len(team_of_all[0])),
                demo_robots=list(team_of_all[0]),
                description="push together",
            )
        )
    else:
        pushers = sorted(
            r for r, cs in cycles.items() if any(s.label in CONTACT_LABELS for c in cs for s in c)
        )
        role_of = {r: f"pusher_{chr(ord('a') + i)}" for i, r in enumerate(pushers)}
        for r in pushers:
            entities.roles.append(
                ent.Role(
                    id=role_of[r],
                    robots=ent.RobotCount(min=1, max=1),
                    demo_robots=[r],
                    description="pushes objects on its own",
                )
            )
    b.names.roles = role_of
    by_colour = b.by_colour
    family = "colour_sorting" if by_colour else None
    segments: list[Segment] = []
    edges: list[Edge] = []
    comments: dict[str, str] = {}
    learn: dict[str, list[str]] = {}
    turns: list[_Turn] = []
    leaders = sorted(set(role_of.values()))
    for role in leaders:
        members = sorted(r for r, ro in role_of.items() if ro == role)
        lead = members[0]
        previous: str | None = None
        for cycle in cycles[lead]:
            k = cycle[0].target
            if k is None:
                continue
            obj = b.names.objects[k]
            zone = b.zone_of(k)
            rotating = any(s.label == "rotate" for s in cycle)
            toward = None if rotating or zone is None else b.names.zones[zone]
            mode = "rotate" if rotating else "push"
            first_sid: str | None = None
            touched = min(s.start for s in cycle if s.label in TOUCHING_LABELS)
            for s in cycle:
                frames = [s.start, s.end]
                for mate in members[1:]:
                    twin = next(
                        (
                            t
                            for c in cycles.get(mate, [])
                            for t in c
                            if t.label == s.label and t.target == k
                        ),
                        None,
                    )
                    if twin is not None:
                        frames = [min(frames[0], twin.start), max(frames[1], twin.end)]
                label = s.label
                if label == "approach":
                    goal = goals.ContactGoal(
                        object=obj,
                        toward=toward,
                        mode=mode,
                        standoff_m=rounded(max(0.01, s.feature("gap_end_m")), 0.005),
                    )
                    text = f"drive to the pre-contact points of {obj}" + (
                        f", on its side away from {toward}" if toward else ""
                    )
                elif label == "move_to_contact":
                    goal = goals.ContactGoal(object=obj, toward=toward, mode=mode)
                    text = f"creep in until touching {obj}"
                elif label == "transport":
                    if by_colour:
                        goal = goals.ZoneByAttributeGoal(
                            object=obj, attribute="colour", zones=b.names.zones[zone or 0]
                        )
                        text = f"push {obj} into the zone of its colour"
                    else:
                        ref = b.names.zones[zone] if zone is not None else "table"
                        offset = (0.0, 0.0)
                        if zone is None:
                            end = sig.object_xy[min(s.end, sig.frame_count - 1), k]
                            offset = (rounded(float(end[0]), 0.005), rounded(float(end[1]), 0.005))
                        goal = goals.ObjectPoseGoal(
                            object=obj, reference=ref, offset_m=offset, position_tolerance_m=0.05
                        )
                        text = (
                            f"push {obj} together into {ref}"
                            if shared
                            else f"push {obj} into {ref}"
                        )
                elif label == "rotate":
                    turn = turn_snapped(s.feature("object_turn_rad"))
                    goal = goals.ObjectPoseGoal(
                        object=obj,
                        reference=obj,
                        rotation_rad=round(turn, 5),
                        rotation_tolerance_rad=0.0349,
                        position_tolerance_m=0.05,
                    )
                    text = f"turn {obj} by {math.degrees(turn):.0f} degrees in place"
                elif label == "detach":
                    goal = goals.ClearanceGoal(
                        reference=obj, distance_m=rounded(max(0.02, s.feature("gap_end_m")), 0.005)
                    )
                    text = f"back off {obj}"
                else:
                    goal = goals.ClearanceGoal(
                        reference=obj, distance_m=rounded(max(0.05, s.feature("gap_end_m")), 0.005)
                    )
                    text = f"withdraw from {obj}"
                skill = library_skill(label, registry, goal.type, len(members))
                suffix = f"_{obj}" if len(b.names.objects) > 1 else ""
                sid = f"s_{label}{suffix}" + (f"_{role}" if len(leaders) > 1 else "")
                if sid in comments:  # the robot came back to this object for another go
                    sid += f"_{sum(1 for k in comments if k.startswith(sid)) + 1}"
                start = b.keypoint_at(frames[0], tuple(members))
                end = b.keypoint_at(frames[1], tuple(members))
                seg = Segment(
                    id=sid,
                    roles=[role],
                    label=label,
                    skill=skill,
                    start=start,
                    end=end,
                    goal=goal,
                    timeout_s=60.0 if label in CONTACT_LABELS else 30.0,
                    provenance=Provenance(frames=(frames[0], frames[1]), robots=members),
                )
                if skill not in registry:
                    learn.setdefault(skill, []).append(sid)
                    text += " (a new contact skill, learned with SAC)"
                segments.append(seg)
                comments[sid] = text
                if previous is not None:
                    edges.append(Edge(source=previous, target=sid, at=start))
                previous = sid
                first_sid = first_sid or sid
            assert first_sid is not None and previous is not None  # a cycle is never empty
            turns.append(_Turn(role, first_sid, previous, touched, max(s.end for s in cycle)))
    edges += _turn_edges(turns, {seg.id: seg.start for seg in segments})
    _fix_keypoint_order(segments, b)
    if family is None:  # the scene family `lfdc eval` generates: what the contact work was
        rotations = sum(s.label == "rotate" for s in segments)
        pushes = sum(s.label == "transport" for s in segments)
        family = "object_rotate" if rotations > pushes else "object_transport"
    return Inferred(
        family=family,
        entities=entities,
        keypoints=b.ordered_keypoints(),
        segments=segments,
        edges=edges,
        learn=[LearnSpec(skill=k, segments=v) for k, v in sorted(learn.items())],
        comments=comments,
    )


@dataclass(frozen=True)
class _Turn:
    """One role's cycle on one object: its first and last segment, the demo frame its robots
    first touched the object and the frame the cycle ended."""

    role: str
    first: str
    last: str
    touched: int
    ended: int


def _turn_edges(turns: list[_Turn], starts: dict[str, str]) -> list[Edge]:
    """Each cycle after the latest cycle of every other role that ended before it touched."""
    edges = []
    for turn in turns:
        for role in sorted({t.role for t in turns} - {turn.role}):
            before = [t for t in turns if t.role == role and t.ended <= turn.touched]
            if before:
                last = max(before, key=lambda t: t.ended)
                edges.append(Edge(source=last.last, target=turn.first, at=starts[turn.first]))
    return edges


def _fix_keypoint_order(segments: list[Segment], b: TaskBuilder) -> None:
    """A segment must end at a later keypoint than it starts (robots of a team disagree by a
    few frames; a retreat's ends both snap to the release): else it ends at the next one."""
    for i, seg in enumerate(segments):
        if b.keypoint_frame(seg.end) <= b.keypoint_frame(seg.start):
            segments[i] = seg.model_copy(update={"end": b.keypoint_after(seg.start)})
