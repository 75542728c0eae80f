"""The simulated table top: a pymunk world in metres, seen from above.

Ground friction follows pymunk's top-down examples: each body is tied to a static (objects)
or kinematic "control" body (robots) by a pivot and a gear joint with no position bias and a
capped force, so a resting box holds still until pushed harder than mu*m*g, and a robot's
wheels pull it along at its commanded velocity up to their traction. The drive maths
(acceleration limit, wheel speeds to body velocity) runs only while a command is being
reached and then only the world-frame velocity of each control body is rewritten per step:
that per-robot Python loop, not the physics, is what bounds the step rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymunk

from lfdc.angles import wrap_angle
from lfdc.robot import RobotModel
from lfdc.sim.scene import LeaderPath, ObjectSpec, Scene, ZoneSpec

GRAVITY_MPS2 = 9.81
PHYSICS_DT_S = 1.0 / 60.0
LEADER_MAX_TURN_RADPS = 2.0


@dataclass(frozen=True)
class WorldState:
    """A snapshot of the world: what the camera draws and the ground truth records."""

    time_s: float
    robot_ids: tuple[int, ...]
    robot_poses: np.ndarray  # (N, 3) x, y, theta
    robot_sizes_m: tuple[float, ...]
    marker_sides_m: tuple[float, ...]
    objects: tuple[ObjectSpec, ...]
    object_poses: np.ndarray  # (M, 3)
    object_visible: tuple[bool, ...]
    zones: tuple[ZoneSpec, ...]
    marker_hidden: tuple[bool, ...] = ()  # per robot: its marker covered (a fault)


class _PathFollower:
    """Arc-length parametrised polyline: where a leader should be at time ``t``."""

    def __init__(self, path: LeaderPath) -> None:
        self.path = path
        pts = np.asarray(path.points(), dtype=float)
        if path.loop:
            pts = np.vstack([pts, pts[:1]])
        self.points = pts
        seg = np.diff(pts, axis=0)
        self.lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.total = float(self.cum[-1])

    def at(self, t: float) -> tuple[float, float, float]:
        s = max(0.0, (t - self.path.start_s) * self.path.speed_mps)
        s = s % self.total if self.path.loop and self.total > 0 else min(s, self.total)
        i = int(np.searchsorted(self.cum, s, side="right") - 1)
        i = min(max(i, 0), len(self.lengths) - 1)
        seg_len = self.lengths[i] or 1.0
        f = (s - self.cum[i]) / seg_len
        p0, p1 = self.points[i], self.points[i + 1]
        x, y = p0 + f * (p1 - p0)
        return float(x), float(y), math.atan2(p1[1] - p0[1], p1[0] - p0[0])


def _object_shape(body: pymunk.Body, spec: ObjectSpec) -> pymunk.Shape:
    if spec.shape == "box":
        return pymunk.Poly.create_box(body, (spec.size_m, spec.size_m))
    if spec.shape == "cylinder":
        return pymunk.Circle(body, spec.size_m / 2)
    r = spec.size_m / math.sqrt(3)
    return pymunk.Poly(
        body,
        [(r * math.cos(a), r * math.sin(a)) for a in (0.0, 2.094395102393195, 4.18879020478639)],
    )


def _object_moment(spec: ObjectSpec) -> float:
    if spec.shape == "cylinder":
        return pymunk.moment_for_circle(spec.mass_kg, 0, spec.size_m / 2)
    if spec.shape == "box":
        return pymunk.moment_for_box(spec.mass_kg, (spec.size_m, spec.size_m))
    r = spec.size_m / math.sqrt(3)
    verts = [(r * math.cos(a), r * math.sin(a)) for a in (0.0, 2.094395102393195, 4.18879020478639)]
    return pymunk.moment_for_poly(spec.mass_kg, verts)


class World:
    """A pymunk table top built from a :class:`Scene`, stepped at a fixed 1/60 s."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.dt = PHYSICS_DT_S
        self._steps = 0
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.collision_slop = 0.0005
        space.iterations = 12
        self.space = space
        self._names: dict[pymunk.Shape, str] = {}
        self._touch: dict[frozenset[str], int] = {}
        space.on_collision(begin=self._begin, separate=self._separate)
        self._build_walls()

        self.robot_ids = [r.id for r in scene.robots]
        params = [scene.robot_params(r) for r in scene.robots]
        self._params: list[RobotModel] = params
        self._bodies: list[pymunk.Body] = []
        self._controls: list[pymunk.Body] = []
        for spec, p in zip(scene.robots, params, strict=True):
            body = pymunk.Body(p.mass_kg, pymunk.moment_for_box(p.mass_kg, (p.size_m, p.size_m)))
            body.position = (spec.x, spec.y)
            body.angle = spec.theta
            shape = pymunk.Poly.create_box(body, (p.size_m, p.size_m))
            shape.friction = 0.3  # smooth plastic shell
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            control.position = body.position
            control.angle = spec.theta
            pivot = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
            pivot.max_bias = 0
            pivot.max_force = p.drive_force_n
            gear = pymunk.GearJoint(control, body, 0.0, 1.0)
            gear.max_bias = 0
            gear.max_force = p.drive_torque_nm
            space.add(body, shape, control, pivot, gear)
            self._names[shape] = f"robot:{spec.id}"
            self._bodies.append(body)
            self._controls.append(control)
        n = len(self.robot_ids)
        # Drive state as plain floats: at N <= 10 numpy's ~1 us per call costs more than the
        # maths (measured: 0.7 us per step for this loop vs 7-18 us vectorised, N = 2).
        self._max_wheel = np.array([p.max_wheel_speed_mps for p in params])[:, None]
        self._max_dv = [p.max_wheel_accel_mps2 * self.dt for p in params]
        self._inv_wheel_base = [1.0 / p.wheel_base_m for p in params]
        self._range = np.array([p.proximity_range_m for p in params])
        self._cmd: list[list[float]] = [[0.0, 0.0] for _ in range(n)]
        self._wheels: list[list[float]] = [[0.0, 0.0] for _ in range(n)]
        self._idle = True
        self._accelerating = False
        self._v: list[float] = [0.0] * n
        self._faults = scene.faults
        self._has_faults = any(
            f is not None for f in (scene.faults.stuck, scene.faults.slip, scene.faults.marker)
        )
        self._traction: list[float] = [1.0] * n

        self.object_ids = [o.id for o in scene.objects]
        self._obj_specs = list(scene.objects)
        self._obj_bodies: list[pymunk.Body] = []
        self._pending: list[tuple[float, list[Any]]] = []  # (appear time, things to add)
        self._visible = [True] * len(self._obj_specs)
        self._leaders: list[tuple[pymunk.Body, _PathFollower]] = []
        for k, ospec in enumerate(self._obj_specs):
            things = self._build_object(ospec)
            if ospec.kind == "intruder" and ospec.appear_s > 0:
                self._pending.append((ospec.appear_s, things))
                self._visible[k] = False
            else:
                space.add(*things)

    # --- construction --------------------------------------------------------------------

    def _build_walls(self) -> None:
        t = self.scene.table
        r = t.wall_thickness_m / 2
        w, h = t.width_m, t.height_m
        sb = self.space.static_body
        segs = [
            ((-2 * r, -r), (w + 2 * r, -r)),
            ((w + r, -2 * r), (w + r, h + 2 * r)),
            ((w + 2 * r, h + r), (-2 * r, h + r)),
            ((-r, h + 2 * r), (-r, -2 * r)),
        ]
        for a, b in segs:
            seg = pymunk.Segment(sb, a, b, r)
            seg.friction = 0.5
            self.space.add(seg)
            self._names[seg] = "wall"

    def _build_object(self, spec: ObjectSpec) -> list[Any]:
        if spec.path is not None:  # a leader, or an intruder that moves: driven, not pushed
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            self._leaders.append((body, _PathFollower(spec.path)))
        else:
            body = pymunk.Body(spec.mass_kg, _object_moment(spec))
        body.position = (spec.x, spec.y)
        body.angle = spec.theta
        shape = _object_shape(body, spec)
        shape.friction = spec.friction
        self._names[shape] = spec.id
        self._obj_bodies.append(body)
        things: list[Any] = [body, shape]
        if spec.path is None:
            sb = self.space.static_body
            force = spec.friction * spec.mass_kg * GRAVITY_MPS2
            pivot = pymunk.PivotJoint(sb, body, (0, 0), (0, 0))
            pivot.max_bias = 0
            pivot.max_force = force
            gear = pymunk.GearJoint(sb, body, 0.0, 1.0)
            gear.max_bias = 0
            # Torque of uniform Coulomb friction over the footprint ~ mu m g * (size / 3).
            gear.max_force = force * spec.size_m / 3
            things += [pivot, gear]
        return things

    # --- contacts ------------------------------------------------------------------------

    def _pair(self, arbiter: pymunk.Arbiter) -> frozenset[str] | None:
        a, b = arbiter.shapes
        na, nb = self._names.get(a), self._names.get(b)
        if na is None or nb is None or na == nb:
            return None
        return frozenset((na, nb))

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        pair = self._pair(arbiter)
        if pair is not None:
            self._touch[pair] = self._touch.get(pair, 0) + 1

    def _separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        pair = self._pair(arbiter)
        if pair is not None and self._touch.get(pair, 0) > 0:
            self._touch[pair] -= 1
            if self._touch[pair] == 0:
                del self._touch[pair]

    def contacts(self) -> set[frozenset[str]]:
        """Touching pairs, named ``robot:<id>``, object ids and ``wall``."""
        return set(self._touch)

    # --- control and stepping -------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Simulated time since the start (exact multiple of ``dt``)."""
        return self._steps * self.dt

    @property
    def step_count(self) -> int:
        """Physics steps taken so far."""
        return self._steps

    def set_wheel_speeds(self, cmd: np.ndarray) -> None:
        """Command (left, right) wheel speeds in m/s per robot; clipped to the speed limits."""
        arr = np.asarray(cmd, dtype=float).reshape(len(self.robot_ids), 2)
        self._cmd = np.clip(arr, -self._max_wheel, self._max_wheel).tolist()
        self._accelerating = True
        self._idle = False

    def _update_wheels(self) -> None:
        """Acceleration-limited wheel speeds -> body (v, omega) of every robot."""
        reached = True
        moving = False
        v_out = self._v
        for i, ((cl, cr), wheel, mx, inv_wb, control) in enumerate(
            zip(
                self._cmd,
                self._wheels,
                self._max_dv,
                self._inv_wheel_base,
                self._controls,
                strict=True,
            )
        ):
            wl, wr = wheel
            dl, dr = cl - wl, cr - wr
            if dl > mx or dl < -mx or dr > mx or dr < -mx:
                reached = False
                dl = mx if dl > mx else (-mx if dl < -mx else dl)
                dr = mx if dr > mx else (-mx if dr < -mx else dr)
                wl, wr = wl + dl, wr + dr
            else:
                wl, wr = cl, cr
            wheel[0], wheel[1] = wl, wr
            v_out[i] = 0.5 * (wl + wr) * self._traction[i]
            control.angular_velocity = (wr - wl) * inv_wb * self._traction[i]
            moving = moving or wl != 0.0 or wr != 0.0
        if reached:
            self._accelerating = False
            if not moving:
                self._idle = True  # at rest: nothing to rewrite until the next command
                for c in self._controls:
                    c.velocity = (0.0, 0.0)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` fixed physics steps, moving robots, leaders and intruders."""
        bodies, controls = self._bodies, self._controls
        cos, sin = math.cos, math.sin
        for _ in range(n):
            if self._has_faults:
                self._apply_faults()
            if not self._idle:
                if self._accelerating:
                    self._update_wheels()
                if not self._idle:
                    for c, b, v in zip(controls, bodies, self._v, strict=True):
                        a = b.angle
                        c.velocity = (v * cos(a), v * sin(a))
            if self._leaders:
                self._drive_leaders()
            if self._pending:
                self._appear()
            self.space.step(self.dt)
            self._steps += 1

    def _apply_faults(self) -> None:
        """Stalled or slipping wheels: a change of traction re-derives every body velocity."""
        t = self.time_s
        traction = [self._faults.traction(rid, t) for rid in self.robot_ids]
        if traction != self._traction:
            self._traction = traction
            self._accelerating = True
            self._idle = False

    def _drive_leaders(self) -> None:
        t_next = (self._steps + 1) * self.dt
        for body, follower in self._leaders:
            x, y, th = follower.at(t_next)
            px, py = body.position
            body.velocity = ((x - px) / self.dt, (y - py) / self.dt)
            turn = wrap_angle(th - body.angle) / self.dt
            body.angular_velocity = max(-LEADER_MAX_TURN_RADPS, min(LEADER_MAX_TURN_RADPS, turn))

    def _appear(self) -> None:
        still = []
        for t, things in self._pending:
            if self.time_s >= t:
                self.space.add(*things)
                body = things[0]
                k = self._obj_bodies.index(body)  # type: ignore[arg-type]
                self._visible[k] = True
            else:
                still.append((t, things))
        self._pending = still

    # --- observation ---------------------------------------------------------------------

    def robot_poses(self) -> np.ndarray:
        """(N, 3) x, y, theta (wrapped) in ``robot_ids`` order."""
        out = np.array([(*b.position, b.angle) for b in self._bodies], dtype=float).reshape(-1, 3)
        out[:, 2] = wrap_angle(out[:, 2])
        return out

    def robot_velocities(self) -> np.ndarray:
        """(N, 2) forward speed (m/s) and yaw rate (rad/s) of each robot body."""
        out = np.empty((len(self._bodies), 2))
        for i, b in enumerate(self._bodies):
            vx, vy = b.velocity
            out[i] = (vx * math.cos(b.angle) + vy * math.sin(b.angle), b.angular_velocity)
        return out

    def wheel_speeds(self) -> np.ndarray:
        """(N, 2) the wheel speeds actually applied after the acceleration limit."""
        return np.array(self._wheels, dtype=float).reshape(-1, 2)

    def object_poses(self) -> dict[str, np.ndarray]:
        """Object id -> (x, y, theta); an intruder not yet appeared reports its spawn pose."""
        out = {}
        for oid, b in zip(self.object_ids, self._obj_bodies, strict=True):
            x, y = b.position
            out[oid] = np.array([x, y, wrap_angle(b.angle)])
        return out

    def object_velocities(self) -> dict[str, np.ndarray]:
        """Object id -> (vx, vy, omega)."""
        return {
            oid: np.array([b.velocity[0], b.velocity[1], b.angular_velocity])
            for oid, b in zip(self.object_ids, self._obj_bodies, strict=True)
        }

    def object_visible(self) -> dict[str, bool]:
        """Whether each object is on the table yet (intruders appear later)."""
        return dict(zip(self.object_ids, self._visible, strict=True))

    def proximity(self) -> np.ndarray:
        """(N,) forward IR range (m) from each robot's front face, clipped at its max range."""
        out = self._range.copy()
        filt = pymunk.ShapeFilter()
        for i, (b, p) in enumerate(zip(self._bodies, self._params, strict=True)):
            c, s = math.cos(b.angle), math.sin(b.angle)
            x, y = b.position
            d0 = p.size_m / 2 + 1e-4
            start = (x + c * d0, y + s * d0)
            end = (x + c * (d0 + p.proximity_range_m), y + s * (d0 + p.proximity_range_m))
            hit = self.space.segment_query_first(start, end, 0.0, filt)
            if hit is not None:
                out[i] = hit.alpha * p.proximity_range_m
        return out

    def state(self) -> WorldState:
        """A frozen snapshot for the camera and the ground-truth recorder."""
        poses = self.object_poses()
        obj = np.array([poses[i] for i in self.object_ids]).reshape(-1, 3)
        return WorldState(
            time_s=self.time_s,
            robot_ids=tuple(self.robot_ids),
            robot_poses=self.robot_poses(),
            robot_sizes_m=tuple(p.size_m for p in self._params),
            marker_sides_m=tuple(p.marker_side_m for p in self._params),
            objects=tuple(self._obj_specs),
            object_poses=obj,
            object_visible=tuple(self._visible),
            zones=tuple(self.scene.zones),
            marker_hidden=tuple(self._faults.marker_hidden(r, self.time_s) for r in self.robot_ids),
        )
