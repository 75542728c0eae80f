"""Shared state of task inference: names of entities, the keypoints made so far, theta_r.

:class:`TaskBuilder` turns demo frames into task-file keypoints (with the paper's segment
vector theta_r for every robot) and demo tracks into entities described by attributes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lfdc.compiler.keypoints import DemoKeypoint, appearance_frame
from lfdc.compiler.segments import RobotSegment
from lfdc.compiler.signals import Signals
from lfdc.compiler.tracks import Tracks
from lfdc.dsl import entities as ent
from lfdc.dsl.graph import Edge, Keypoint, LearnSpec, RobotFeatures, Segment


def rounded(value: float, step: float) -> float:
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
class EntityNames:
    """Demo names (``robot:3``, ``object:0``, ``zone:1``) -> task entity ids."""

    objects: dict[int, str]
    zones: dict[int, str]
    roles: dict[int, str] = field(default_factory=dict)

    def of(self, participant: str) -> str | None:
        kind, _, idx = participant.partition(":")
        table = {"robot": self.roles, "object": self.objects, "zone": self.zones}[kind]
        return table.get(int(idx))


def object_kinds(sig: Signals) -> list[str]:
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


class TaskBuilder:
    def __init__(self, tracks: Tracks, sig: Signals, keypoints: list[DemoKeypoint]) -> None:
        self.tracks, self.sig, self.demo_kps = tracks, sig, keypoints
        self.keypoints: dict[int, Keypoint] = {}  # frame -> keypoint
        self.kinds = object_kinds(sig)

    # --- keypoints ----------------------------------------------------------------------

    def features_at(self, frame: int) -> list[RobotFeatures]:
        sig, out = self.sig, []
        for j, rid in enumerate(sig.robot_ids):
            if self.names.roles and rid not in self.names.roles:
                continue  # a robot no role holds (it never pushed): no part of the task is it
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
        return self._add_keypoint(key, kind, event, parts)

    def _add_keypoint(self, frame: int, kind: str, event: str, parts: list[str]) -> str:
        """The keypoint at ``frame`` (made with these type, event and participants if new)."""
        if frame not in self.keypoints:
            self.keypoints[frame] = Keypoint(
                id=f"k{len(self.keypoints)}_{kind.split('_')[0]}_{frame}",
                frame=frame,
                time_s=round(frame / self.sig.fps, 4),
                type=kind,
                event=event,
                participants=sorted(dict.fromkeys(parts)),
                features=self.features_at(frame),
            )
        return self.keypoints[frame].id

    def keypoint_after(self, kp_id: str) -> str:
        """Where a segment starting at ``kp_id`` ends when its own end is not later (a segment
        must span time): the next interaction or trigger, else the demo's end (made if new).

        An interaction is preferred to the demo's end, at which a segment would hold its goal.
        """
        frame = self.keypoint_frame(kp_id)
        later = [f for f in sorted(self.keypoints) if f > frame]
        interactions = [f for f in later if self.keypoints[f].type != "boundary"]
        if interactions or later:
            return self.keypoints[(interactions or later)[0]].id
        last = self.sig.frame_count - 1
        if last <= frame:
            return kp_id  # it starts at the last frame: nothing later exists to end at
        return self._add_keypoint(last, "boundary", "end", [])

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
        self.names = EntityNames(names, zone_names)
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
            zone = self.zone_of(k)
            if zone is None:
                continue
            if zone_tracks[zone].colour != self.tracks.objects[self.sig.object_index[k]].colour:
                return False
            matches += 1
        return matches >= 2

    def zone_of(self, k: int, frame: int = -1) -> int | None:
        inside = np.flatnonzero(self.sig.in_zone[frame, k])
        return int(inside[0]) if len(inside) else None
