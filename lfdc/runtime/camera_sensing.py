"""What the executor knows of the world each control tick: exact state, or the camera's view.

A :class:`Sensor` turns the world into a :class:`Sensed` snapshot once per control tick.
:class:`StateSensor` reads the simulator's exact poses (the old behaviour). With
:class:`CameraSensor` the world is rendered by the scene's overhead camera with its effects
and faults, and the frame goes through lfdc's own vision (the compiler's ArUco
:class:`~lfdc.compiler.vision.tracker.RobotTracker`, colour/shape detector and
:class:`~lfdc.compiler.vision.tracker.ObjectTracker`, the table homography fitted once from
the first frame's corner markers); the executor acts on what it returns, one frame late
(the camera's latency). A robot or object not seen keeps its predicted pose and is marked
unseen; an object exists for the runtime only once the camera has seen it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol

import cv2
import numpy as np

from lfdc.errors import LfdcError
from lfdc.sim.scene import MAX_ROBOT_ID, Scene
from lfdc.sim.world import World

if TYPE_CHECKING:
    from lfdc.compiler.vision.profile import CameraProfile

SensingKind = Literal["camera", "state"]
SENSING_KINDS: tuple[SensingKind, ...] = ("camera", "state")

# A robot unseen for longer than this is not extrapolated further: it stands where it was
# heading, and the executor holds it still until it is seen again.
PREDICT_HORIZON_S = 0.3
# A lost object may be picked up again by a new track of its colour this close to its pose.
REACQUIRE_M = 0.08
# Tracks seen this often are objects (a track of one or two frames may be noise or a hand).
CONFIRMED_HITS = 3


class VisionSetupError(LfdcError):
    """The camera cannot see what sensing needs (the table's corner markers)."""


@dataclass(frozen=True)
class Sensed:
    """One tick's knowledge: robots in ``robot_ids`` order, objects the runtime knows of."""

    time_s: float
    robot_poses: np.ndarray  # (N, 3)
    robot_seen: np.ndarray  # (N,) bool: measured in this frame, not predicted
    object_poses: dict[str, np.ndarray]  # only objects the sensor knows are on the table
    object_seen: dict[str, bool]


class Sensor(Protocol):
    """Called once per control tick with the world as it is now."""

    kind: SensingKind
    # Per-tick motion below this is noise, not motion (the executor's still/moving tests).
    motion_eps_m: float
    last_sensed: Sensed | None  # what the last call returned (drawn by ``lfdc run --record``)

    def sense(self, world: World) -> Sensed: ...


class StateSensor:
    """The simulator's exact poses, no delay; an object is known once it is on the table."""

    kind: SensingKind = "state"
    motion_eps_m = 1e-4
    last_sensed: Sensed | None = None

    def sense(self, world: World) -> Sensed:
        rp = world.robot_poses()
        op = world.object_poses()
        visible = world.object_visible()
        objects = {o: op[o] for o in world.object_ids if visible[o]}
        self.last_sensed = Sensed(
            world.time_s, rp, np.ones(len(rp), dtype=bool), objects, {o: True for o in objects}
        )
        return self.last_sensed


def _profile_for(scene: Scene) -> CameraProfile:
    """The shipped overhead profile with the scene's table size and marker dictionary."""
    from lfdc.compiler.vision.profile import default_profile

    profile = default_profile()
    table = profile.table.model_copy(
        update={"width_m": scene.table.width_m, "height_m": scene.table.height_m}
    )
    aruco = profile.aruco.model_copy(update={"dictionary": scene.camera.dictionary})
    robots = profile.robots.model_copy(
        update={"id_max": MAX_ROBOT_ID, "size_m": scene.robot_defaults.marker_side_m}
    )
    return profile.model_copy(update={"table": table, "aruco": aruco, "robots": robots})


class CameraSensor:
    """Render, detect and track each control tick; report the previous frame's result."""

    kind: SensingKind = "camera"
    motion_eps_m = 1e-3  # tracked centres wander ~0.1-0.5 mm per frame under noise

    def __init__(self, scene: Scene, control_dt_s: float) -> None:
        from lfdc.compiler.vision.aruco import MarkerDetector
        from lfdc.compiler.vision.homography import CornerFitter
        from lfdc.compiler.vision.objects import ColourShapeDetector
        from lfdc.compiler.vision.occluders import OccluderMap
        from lfdc.compiler.vision.pipeline import _marker_side_px
        from lfdc.compiler.vision.tracker import ObjectTracker, RobotTracker
        from lfdc.sim.camera import OverheadCamera

        self.scene = scene
        self.dt_s = control_dt_s
        self.camera = OverheadCamera(scene.camera, scene.table)
        self.profile = _profile_for(scene)
        self._marker_side_px = _marker_side_px
        self._fitter = CornerFitter(self.profile)
        self._markers_cls = MarkerDetector
        self._markers = MarkerDetector(self.profile)
        spec = self.profile.tracking
        table = self.profile.object_profile()
        self._detector = ColourShapeDetector(table, spec.object_downscale, spec.detection)
        # A hand over the table: what it covers is held, and nothing inside it is an object.
        self._occluders = OccluderMap(
            spec.occluders, (scene.table.width_m, scene.table.height_m), table
        )
        fps = 1.0 / control_dt_s
        self._robots = RobotTracker(
            self.profile.robots.id_min, self.profile.robots.id_max, fps, spec
        )
        self._objects = ObjectTracker(spec, fps)
        self._h: np.ndarray | None = None
        self._half_px = 0.0
        self._frame = 0
        self._need_full = True
        self._robot_ids = [r.id for r in scene.robots]
        start = np.array([(r.x, r.y, r.theta) for r in scene.robots], dtype=float)
        self._pose = start.reshape(-1, 3)
        self._vel = np.zeros_like(self._pose)
        self._last_seen_s = np.full(len(self._robot_ids), -math.inf)
        self._specs = {o.id: o for o in scene.objects}
        self._obj_pose: dict[str, np.ndarray] = {}
        self._obj_track: dict[str, int] = {}
        self._pending: Sensed | None = None
        self.last_frame: np.ndarray | None = None
        self.last_sensed: Sensed | None = None

    def sense(self, world: World) -> Sensed:
        """Track the frame of ``world`` now; return what the last frame showed."""
        current = self._track(self.camera.render(world.state()), world.time_s)
        out = self._pending if self._pending is not None else current
        self._pending = current
        self.last_sensed = out
        return out

    # -- one frame ---------------------------------------------------------------------------
    def _track(self, frame: np.ndarray, now: float) -> Sensed:
        self.last_frame = frame
        if self._h is None:
            self._fit_homography(frame)
        assert self._h is not None
        n = self._frame
        full = self._need_full or n % self.profile.tracking.full_search_every == 0
        if full:
            found = self._markers.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
        else:
            windows = self._robots.search_regions(n, self._half_px, frame.shape[:2])
            found = self._markers.detect_in(frame, windows)
        self._occluders.update(n, frame, self._h, self._robots.positions(n))
        _, _, lost = self._robots.update(n, found.ids, found.corners_px, self._h)
        self._need_full = lost
        seen = self._update_robots(n, now)
        dets = self._detector.detect(frame, self._h, with_zones=False)
        self._objects.update(n, [d for d in dets if d.kind == "object"], self._occluders)
        obj_seen = self._update_objects()
        self._frame += 1
        return Sensed(now, self._pose.copy(), seen, dict(self._obj_pose), obj_seen)

    def _fit_homography(self, frame: np.ndarray) -> None:
        found = self._markers.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
        fit = self._fitter.fit(found)
        if fit is None:
            raise VisionSetupError(
                f"camera sensing: the table's corner markers {self._fitter.corner_ids} are not "
                f"all seen in the first frame ({self._fitter.corners_seen(found)} of 4); "
                "use --sensing state or check the scene's camera"
            )
        self._h = fit[0]
        marker_px = self._marker_side_px(self._h, self.profile)
        self._markers = self._markers_cls(self.profile, marker_px)
        self._half_px = marker_px / math.sqrt(2) + self.profile.tracking.roi_margin_px

    def _update_robots(self, n: int, now: float) -> np.ndarray:
        seen = np.zeros(len(self._robot_ids), dtype=bool)
        for i, rid in enumerate(self._robot_ids):
            row = self._robots.rows.get(rid, {}).get(n)
            if row is not None:
                pose = np.array(row)
                if math.isfinite(self._last_seen_s[i]) and now > self._last_seen_s[i]:
                    step = pose - self._pose[i]
                    step[2] = math.remainder(step[2], 2 * math.pi)
                    self._vel[i] = step / (now - self._last_seen_s[i])
                self._pose[i] = pose
                self._last_seen_s[i] = now
                seen[i] = True
            elif now - self._last_seen_s[i] <= PREDICT_HORIZON_S:
                self._pose[i] = self._pose[i] + self._vel[i] * self.dt_s
                self._pose[i, 2] = math.remainder(self._pose[i, 2], 2 * math.pi)
        return seen

    def _update_objects(self) -> dict[str, bool]:
        live = {t.track_id: t for t in self._objects.live if t.hits >= CONFIRMED_HITS}
        claimed = set(self._obj_track.values()) & set(live)
        seen: dict[str, bool] = {}
        for oid, spec in self._specs.items():
            tid = self._obj_track.get(oid)
            if tid not in live:
                tid = self._claim(oid, spec.colour, live, claimed)
            if tid is None:
                if oid in self._obj_pose:
                    seen[oid] = False
                continue
            t = live[tid]
            fresh = t.missed == 0
            x, y = (float(v) for v in t.kf.position)
            theta = (
                t.theta
                if math.isfinite(t.theta)
                else float(self._obj_pose.get(oid, [0, 0, spec.theta])[2])
            )
            self._obj_pose[oid] = np.array([x, y, theta])
            seen[oid] = fresh
        return seen

    def _claim(
        self, oid: str, colour: str, live: dict[int, object], claimed: set[int]
    ) -> int | None:
        """A free live track of the object's colour: near its last pose, or, for an object
        never seen yet, the nearest to where the scene put it."""
        last = self._obj_pose.get(oid)
        spec = self._specs[oid]
        ref = last[:2] if last is not None else np.array([spec.x, spec.y])
        best, best_d = None, math.inf
        for tid, t in live.items():
            if tid in claimed or t.colour != colour:  # type: ignore[attr-defined]
                continue
            d = float(np.hypot(*(np.asarray(t.kf.position) - ref)))  # type: ignore[attr-defined]
            if (last is None or d <= REACQUIRE_M) and d < best_d:
                best, best_d = tid, d
        if best is not None:
            self._obj_track[oid] = best
            claimed.add(best)
        return best


SEEN_BGR = (60, 220, 60)
UNSEEN_BGR = (40, 40, 230)
OBJECT_BGR = (0, 220, 255)
HEADING_M = 0.03  # length of the drawn heading tick


def draw_sensed(
    frame: np.ndarray, sensed: Sensed, robot_ids: list[int], table_to_px: np.ndarray
) -> np.ndarray:
    """``frame`` with what the executor acted on drawn over it: robots (green seen, red
    predicted) with their heading, objects as crosses; ``table_to_px`` maps metres to pixels."""
    from lfdc.sim.camera import project

    out = frame.copy()
    for i, rid in enumerate(robot_ids):
        x, y, th = (float(v) for v in sensed.robot_poses[i])
        tip = (x + HEADING_M * math.cos(th), y + HEADING_M * math.sin(th))
        c, t = project(table_to_px, np.array([(x, y), tip]))
        colour = SEEN_BGR if sensed.robot_seen[i] else UNSEEN_BGR
        centre = (round(c[0]), round(c[1]))
        cv2.circle(out, centre, 12, colour, 1, cv2.LINE_AA)
        cv2.line(out, centre, (round(t[0]), round(t[1])), colour, 1, cv2.LINE_AA)
        cv2.putText(out, str(rid), (centre[0] + 13, centre[1] - 8), cv2.FONT_HERSHEY_SIMPLEX,
                    0.35, colour, 1, cv2.LINE_AA)  # fmt: skip
    for oid, pose in sensed.object_poses.items():
        (p,) = project(table_to_px, np.asarray(pose[:2]).reshape(1, 2))
        colour = OBJECT_BGR if sensed.object_seen.get(oid, False) else UNSEEN_BGR
        at = (round(p[0]), round(p[1]))
        cv2.drawMarker(out, at, colour, cv2.MARKER_CROSS, 14, 1, cv2.LINE_AA)
        cv2.putText(out, oid, (at[0] + 9, at[1] + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.35, colour, 1,
                    cv2.LINE_AA)  # fmt: skip
    return out


def make_sensor(kind: SensingKind, scene: Scene, control_dt_s: float) -> Sensor:
    """The sensor of ``kind`` for ``scene``."""
    if kind == "state":
        return StateSensor()
    return CameraSensor(scene, control_dt_s)


__all__ = [
    "SENSING_KINDS",
    "CameraSensor",
    "Sensed",
    "SensingKind",
    "Sensor",
    "StateSensor",
    "VisionSetupError",
    "draw_sensed",
    "make_sensor",
]
