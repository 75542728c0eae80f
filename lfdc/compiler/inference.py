"""Task policy inference: labelled robot segments -> roles, goals and a task graph.

Goals are inferred relative to reference entities so the task generalises: a ring's radius
around whatever appeared (the intruder), a line's spacing behind whatever moved by itself
(the leader), an object's pose relative to the zone it was pushed into, or the zone chosen
by the object's own colour when every object went to the zone of its colour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lfdc.compiler.keypoints import DemoKeypoint, appearance_frame
from lfdc.compiler.segments import RobotSegment, turn_snapped
from lfdc.compiler.signals import Signals
from lfdc.compiler.tracks import Tracks
from lfdc.dsl import entities as ent
from lfdc.dsl import goals
from lfdc.dsl.graph import Edge, Keypoint, LearnSpec, Provenance, RobotFeatures, Segment
from lfdc.skills_lib.registry import SkillRegistry

CONTACT_LABELS = ("transport", "rotate")
CYCLE_ORDER = ("approach", "move_to_contact", "transport", "rotate", "detach", "retreat")


def _r(value: float, step: float) -> float:
    """Round to a step (mm for distances): task files read better without noise digits."""
    return round(round(value / step) * step, 6)


@dataclass
class Inferred:
    """What inference produced: the task graph's parts, plus a comment per segment."""

    family: str | None
    entities: ent.Entities
    keypoints: list[Keypoint]
    segments: list[Segment]
    edges: list[Edge]
    learn: list[LearnSpec]
    comments: dict[str, str] = field(default_factory=dict)


@dataclass
class _Names:
    """Demo names (``robot:3``, ``object:0``, ``zone:1``) -> task entity ids."""

    objects: dict[int, str]
    zones: dict[int, str]
    roles: dict[int, str] = field(default_factory=dict)

    def of(self, participant: str) -> str | None:
        kind, _, idx = participant.partition(":")
        table = {"robot": self.roles, "object": self.objects, "zone": self.zones}[kind]
        return table.get(int(idx))


def _object_kinds(sig: Signals) -> list[str]:
    """Intruder: appears after the start. Leader: moves with no robot touching it."""
    kinds = []
    for k in range(len(sig.object_index)):
        if appearance_frame(sig, k) is not None:
            kinds.append("intruder")
            continue
        visible = sig.object_visible[:, k]
        alone = sig.object_moving[:, k] & ~sig.contact[:, :, k].any(axis=1)
        kinds.append("leader" if visible.any() and alone[visible].mean() > 0.2 else "object")
    return kinds


class _Builder:
    def __init__(self, tracks: Tracks, sig: Signals, keypoints: list[DemoKeypoint]) -> None:
        self.tracks, self.sig, self.demo_kps = tracks, sig, keypoints
        self.keypoints: dict[int, Keypoint] = {}  # frame -> keypoint
        self.kinds = _object_kinds(sig)

    # --- keypoints ----------------------------------------------------------------------

    def features_at(self, frame: int) -> list[RobotFeatures]:
        sig, out = self.sig, []
        for j, rid in enumerate(sig.robot_ids):
            xy, th = sig.robot_xy[frame, j], float(sig.robot_theta[frame, j])
            rot = np.array([[math.cos(th), math.sin(th)], [-math.sin(th), math.cos(th)]])
            feat: dict = {"robot": rid, "role": self.names.roles.get(rid)}
            if sig.gap.shape[2]:
                k = int(
                    np.nanargmin(
                        np.where(np.isfinite(sig.gap[frame, j]), sig.gap[frame, j], np.inf)
                    )
                )
                oxy = sig.object_xy[frame, k]
                feat.update(
                    object=self.names.objects.get(k),
                    object_contact=bool(sig.contact[frame, j, k]),
                    object_rel_m=tuple(float(v) for v in np.round(rot @ (oxy - xy), 4)),
                    object_moving=bool(sig.object_moving[frame, k]),
                    object_abs_m=tuple(float(v) for v in np.round(oxy, 4)),
                    object_object_contact=bool(sig.object_contact[frame, k].any()),
                )
            if len(sig.robot_ids) > 1:
                d = np.hypot(*(sig.robot_xy[frame] - xy).T)
                d[j] = np.inf
                m = int(np.argmin(d))
                feat.update(
                    robot_near=bool(sig.robot_near[frame, j].any()),
                    robot_rel_m=tuple(
                        float(v) for v in np.round(rot @ (sig.robot_xy[frame, m] - xy), 4)
                    ),
                    robot_moving=bool(sig.robot_moving[frame, m]),
                )
            feat["robot_abs_m"] = tuple(float(v) for v in np.round(xy, 4))
            out.append(RobotFeatures(**feat))
        return out

    def keypoint_at(
        self, frame: int, robots: tuple[int, ...] = (), prefer: str | None = None
    ) -> str:
        """The id of the keypoint that explains a boundary at ``frame`` (made if new)."""
        frame = int(min(max(frame, 0), self.sig.frame_count - 1))

        def relevant(kp: DemoKeypoint) -> bool:
            # A trigger of the world (an intruder appearing) only starts a segment when asked
            # for; otherwise a boundary is explained by an interaction of the robots involved.
            if kp.type == "behaviour_trigger":
                return prefer == "behaviour_trigger"
            return not robots or bool(set(kp.robots) & set(robots))

        near = [kp for kp in self.demo_kps if abs(kp.frame - frame) <= 3 and relevant(kp)]
        if prefer:
            near.sort(key=lambda kp: (kp.type != prefer, abs(kp.frame - frame)))
        else:
            near.sort(key=lambda kp: abs(kp.frame - frame))
        if near:
            kp = near[0]
            key = kp.frame
            kind, event = kp.type, kp.event
            parts = [n for n in (self.names.of(p) for p in kp.participants) if n]
        else:
            key, kind, event = frame, "boundary", "start" if frame == 0 else "end"
            parts = [self.names.roles[r] for r in robots if r in self.names.roles]
            if frame not in (0, self.sig.frame_count - 1):
                kind, event = "behaviour_trigger", "stop_moving"  # f(Rr): the robots change pace
        if key not in self.keypoints:
            self.keypoints[key] = Keypoint(
                id=f"k{len(self.keypoints)}_{kind.split('_')[0]}_{key}",
                frame=key,
                time_s=round(key / self.sig.fps, 4),
                type=kind,
                event=event,
                participants=sorted(dict.fromkeys(parts)),
                features=self.features_at(key),
            )
        return self.keypoints[key].id

    def ordered_keypoints(self) -> list[Keypoint]:
        return [self.keypoints[f] for f in sorted(self.keypoints)]

    def keypoint_frame(self, kp_id: str) -> int:
        return next(k.frame for k in self.keypoints.values() if k.id == kp_id)

    # --- entities -----------------------------------------------------------------------

    def entities(self, segments: dict[int, list[RobotSegment]]) -> ent.Entities:
        sig, tracks = self.sig, self.tracks
        objects: list[ent.ObjectEntity] = []
        names: dict[int, str] = {}
        plain = [k for k, kind in enumerate(self.kinds) if kind == "object"]
        for k, kind in enumerate(self.kinds):
            track = tracks.objects[sig.object_index[k]]
            if kind in ("intruder", "leader"):
                name = kind if self.kinds.count(kind) == 1 else f"{kind}_{k}"
                objects.append(ent.ObjectEntity(id=name, kind=kind, demo_track=track.track_id))
            else:
                name = "box" if len(plain) == 1 else f"item_{plain.index(k) + 1}"
                shape = track.shape if len(plain) == 1 else None
                objects.append(
                    ent.ObjectEntity(id=name, kind="object", shape=shape, demo_track=track.track_id)
                )
            names[k] = name
        zone_tracks = [o for o in tracks.objects if o.kind == "zone"]
        by_colour = self._sorted_by_colour(segments, zone_tracks)
        if by_colour:
            zones = [ent.ZoneEntity(id="zones")]
            zone_names = {z: "zones" for z in range(len(zone_tracks))}
        elif len(zone_tracks) == 1:
            zones = [ent.ZoneEntity(id="goal", demo_track=zone_tracks[0].track_id)]
            zone_names = {0: "goal"}
        else:
            zones = []
            for o in zone_tracks:
                same = sum(z.colour == o.colour for z in zones)
                name = f"zone_{o.colour}" + (f"_{same + 1}" if same else "")
                zones.append(ent.ZoneEntity(id=name, colour=o.colour, demo_track=o.track_id))
            zone_names = {z: zones[z].id for z in range(len(zones))}
        self.names = _Names(names, zone_names)
        self.by_colour = by_colour
        return ent.Entities(roles=[], objects=objects, zones=zones)

    def _sorted_by_colour(self, segments: dict[int, list[RobotSegment]], zone_tracks: list) -> bool:
        """Pushed objects end in the zone of their own colour (two at least, none elsewhere).

        An object that ends in no zone the camera saw (a zone hidden under it) counts neither
        way, so one missed zone does not hide the sorting rule.
        """
        if len({z.colour for z in zone_tracks}) < 2:
            return False
        pushed = {s.target for segs in segments.values() for s in segs if s.label == "transport"}
        matches = 0
        for k in pushed:
            zone = self._zone_of(k)
            if zone is None:
                continue
            if zone_tracks[zone].colour != self.tracks.objects[self.sig.object_index[k]].colour:
                return False
            matches += 1
        return matches >= 2

    def _zone_of(self, k: int, frame: int = -1) -> int | None:
        inside = np.flatnonzero(self.sig.in_zone[frame, k])
        return int(inside[0]) if len(inside) else None


def _cycles(segs: list[RobotSegment]) -> list[list[RobotSegment]]:
    """Split a robot's labelled segments into per-object cycles; collapse slip-off repeats."""
    cycles: list[list[RobotSegment]] = []
    for s in segs:
        if s.label == "idle":
            continue
        if cycles and (s.target == cycles[-1][0].target or s.target is None):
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


def infer_task(
    tracks: Tracks,
    sig: Signals,
    keypoints: list[DemoKeypoint],
    segments: list[RobotSegment],
    registry: SkillRegistry,
) -> Inferred:
    """Roles, entities, goals, keypoints, segments and edges from labelled robot segments."""
    b = _Builder(tracks, sig, keypoints)
    by_robot: dict[int, list[RobotSegment]] = {}
    for s in segments:
        by_robot.setdefault(s.robot, []).append(s)
    entities = b.entities(by_robot)
    active = {rid: segs for rid, segs in by_robot.items() if any(s.label != "idle" for s in segs)}
    if not active:
        from lfdc.errors import VisionError

        raise VisionError(f"{tracks.source}: no robot did anything the compiler recognises")
    kinds = b.kinds
    if "intruder" in kinds:
        return _behaviour(b, entities, active, "intruder")
    if "leader" in kinds:
        return _behaviour(b, entities, active, "leader")
    return _contact(b, entities, active, registry)


def _behaviour(
    b: _Builder, entities: ent.Entities, active: dict[int, list[RobotSegment]], kind: str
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
            target=target, radius_m=_r(float(np.mean(radii)), 0.005), tolerance_m=0.02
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
            leader=target, spacing_m=_r(spacing, 0.005), tolerance_m=0.03
        )
        comment = f"line up behind the leader, one robot every {goal.spacing_m * 100:.1f} cm, and keep the line"
        end = b.keypoint_at(sig.frame_count - 1)
        timeout = max(60.0, 2 * sig.frame_count / sig.fps)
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


def _contact(
    b: _Builder,
    entities: ent.Entities,
    active: dict[int, list[RobotSegment]],
    registry: SkillRegistry,
) -> Inferred:
    sig = b.sig
    cycles = {rid: _cycles(segs) for rid, segs in active.items()}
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
            zone = b._zone_of(k)
            rotating = any(s.label == "rotate" for s in cycle)
            toward = None if rotating or zone is None else b.names.zones[zone]
            mode = "rotate" if rotating else "push"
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
                skill = f"{label}@1"
                if label == "approach":
                    goal = goals.ContactGoal(
                        object=obj,
                        toward=toward,
                        mode=mode,
                        standoff_m=_r(max(0.01, s.feature("gap_end_m")), 0.005),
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
                            offset = (_r(float(end[0]), 0.005), _r(float(end[1]), 0.005))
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
                        reference=obj, distance_m=_r(max(0.02, s.feature("gap_end_m")), 0.005)
                    )
                    text = f"back off {obj}"
                else:
                    goal = goals.ClearanceGoal(
                        reference=obj, distance_m=_r(max(0.05, s.feature("gap_end_m")), 0.005)
                    )
                    text = f"withdraw from {obj}"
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


def _fix_keypoint_order(segments: list[Segment], b: _Builder) -> None:
    """A segment must not end before it starts (robots of a team disagree by a few frames)."""
    for i, seg in enumerate(segments):
        if b.keypoint_frame(seg.end) < b.keypoint_frame(seg.start):
            segments[i] = seg.model_copy(update={"end": seg.start})
