"""What the executor notices about objects over time: motion, trails and triggers.

Behaviour-trigger keypoints (the intruder ``appear``-s, the leader ``start_moving``-s) and
moving goals (a line along the leader's track) need more than one snapshot; an
:class:`ObjectTracker` keeps, per object, where it started, when it first moved, when it
last moved and its recent track.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.dsl.graph import Keypoint

STILL_AFTER_S = 0.5  # ``stop_moving``: no motion for this long
MOTION_EPS_M = 1e-4  # per control tick; below this an object counts as still


@dataclass
class ObjectTrack:
    """One object's motion history."""

    start_xy: np.ndarray
    last_xy: np.ndarray
    trail: list[np.ndarray] = field(default_factory=list)
    moved_s: float | None = None  # first time it was ``moved_m`` from its start
    last_motion_s: float = 0.0
    start_theta: float | None = None  # headings, for objects whose turning counts as motion
    last_theta: float | None = None


class ObjectTracker:
    """Motion histories of every object, updated once per control tick."""

    def __init__(
        self,
        poses: Mapping[str, np.ndarray],
        *,
        moved_m: float = 0.003,
        trail_step_m: float = 0.002,
        motion_eps_m: float = MOTION_EPS_M,
        lever_m: Mapping[str, float] | None = None,
    ) -> None:
        """``lever_m``: objects whose turning is motion too (a box turned in place), each
        with the distance from its centre whose arc counts (half its size: its faces' middle
        moves that far times the turn); other objects move only by their centre."""
        self.moved_m = moved_m
        self.trail_step_m = trail_step_m
        self.motion_eps_m = motion_eps_m
        self.lever_m = dict(lever_m or {})
        self.tracks: dict[str, ObjectTrack] = {}
        self.update(0.0, poses)

    def update(self, now: float, poses: Mapping[str, np.ndarray]) -> None:
        """Record ``poses`` (the objects known now); an object first known now starts a
        track where it is (a camera sees an object some ticks after it is there)."""
        for oid, p in poses.items():
            if oid not in self.tracks:
                xy = np.asarray(p, dtype=float)[:2].copy()
                theta = self._heading(oid, p)
                self.tracks[oid] = ObjectTrack(
                    xy, xy.copy(), [xy.copy()], last_motion_s=now, start_theta=theta,
                    last_theta=theta,
                )  # fmt: skip
        for oid, track in self.tracks.items():
            if oid not in poses:
                continue
            xy = np.asarray(poses[oid], dtype=float)[:2]
            theta = self._heading(oid, poses[oid])
            step = float(np.linalg.norm(xy - track.last_xy))
            away = float(np.linalg.norm(xy - track.start_xy))
            if theta is not None and track.last_theta is not None:
                lever = self.lever_m[oid]
                step = max(step, lever * abs(float(wrap_angle(theta - track.last_theta))))
                away = max(away, lever * abs(float(wrap_angle(theta - track.start_theta))))
            if step > self.motion_eps_m:
                track.last_motion_s = now
            track.last_xy, track.last_theta = xy.copy(), theta
            if track.moved_s is None and away > self.moved_m:
                track.moved_s = now
            if np.linalg.norm(xy - track.trail[-1]) > self.trail_step_m:
                track.trail.append(xy.copy())

    def _heading(self, oid: str, pose: np.ndarray) -> float | None:
        if oid not in self.lever_m or len(pose) < 3:
            return None
        return float(pose[2])

    def trails(self) -> dict[str, np.ndarray]:
        """Recorded tracks (K,2), oldest first, of the objects that have moved."""
        return {oid: np.array(t.trail) for oid, t in self.tracks.items() if len(t.trail) > 1}

    def still_for(self, oid: str, now: float, seconds: float) -> bool:
        """Whether ``oid`` has not moved for ``seconds`` (an object not known yet has not)."""
        if oid not in self.tracks:
            return False
        return now - self.tracks[oid].last_motion_s >= seconds

    def triggered(
        self,
        keypoint: Keypoint,
        bound: Mapping[str, str],
        visible_poses: Mapping[str, np.ndarray],
        now: float,
    ) -> bool:
        """Whether a keypoint has happened; only behaviour triggers wait on the world.

        ``bound`` maps entity ids to scene object ids; ``visible_poses`` holds the objects
        on the table now.
        """
        if keypoint.type != "behaviour_trigger":
            return True
        oids = [bound[p] for p in keypoint.participants if p in bound]
        if keypoint.event == "appear":
            return all(o in visible_poses for o in oids)
        if keypoint.event == "leave":
            return all(o not in visible_poses for o in oids)
        if keypoint.event == "start_moving":
            return all(o in self.tracks and self.tracks[o].moved_s is not None for o in oids)
        if keypoint.event == "stop_moving":
            return all(
                o in self.tracks
                and self.tracks[o].moved_s is not None
                and self.still_for(o, now, STILL_AFTER_S)
                for o in oids
            )
        return True


__all__ = ["ObjectTrack", "ObjectTracker"]
