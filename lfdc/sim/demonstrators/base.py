"""The frame of every demonstrator: per-robot programs ticked at the control rate.

Each robot's behaviour is a Python generator that yields, once per control tick, its wheel
command and the skill it is executing; sub-behaviours (approach, push, detach, retreat) are
generators too and compose with ``yield from``. This reads like the plan a person follows
while teleoperating and makes the recorded skill labels exact by construction.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.geometry import convex_polygon_gap
from lfdc.robot import DEFAULT_ROBOT
from lfdc.sim.demonstrators.teleop import Teleop, detour, support, unit
from lfdc.sim.scene import ObjectSpec, Scene, object_outline

if TYPE_CHECKING:
    from lfdc.sim.world import World

CONTROL_EVERY = 3  # physics steps per control tick (20 Hz)
Tick = tuple[tuple[float, float], str | None, str | None]  # wheels, skill, target
Program = Iterator[Tick]
IDLE: tuple[float, float] = (0.0, 0.0)
STUCK_S = 2.0  # an approach that makes no progress for this long is given up
ROBOT_HALF_M = DEFAULT_ROBOT.size_m / 2  # half the side of the simulator's robots


class Demonstrator:
    """Base of the five task scripts: owns the world, the teleoperator and the programs."""

    max_time_s = 90.0

    def __init__(self, scene: Scene, world: World, rng: np.random.Generator) -> None:
        self.scene = scene
        self.world = world
        self.rng = rng
        self.n = len(world.robot_ids)
        self.tick_s = CONTROL_EVERY * world.dt
        self.teleop = Teleop(self.n, rng)
        self.specs: dict[str, ObjectSpec] = {o.id: o for o in scene.objects}
        self.ready: set[int] = set()  # robots in contact and waiting for their team
        self.setup()
        self.programs: list[Program] = [self.program(i) for i in range(self.n)]
        self.finished = [False] * self.n
        self.skills: list[tuple[str | None, str | None]] = [(None, None)] * self.n
        self._hold_s = 0.0

    # --- to override --------------------------------------------------------------------

    def setup(self) -> None:
        """Task-specific state, computed before the robot programs start."""

    def program(self, i: int) -> Program:
        """Robot ``i``'s behaviour."""
        yield from ()

    def success(self) -> bool:
        """Whether the demonstration reached the task's goal."""
        return True

    def all_done(self) -> bool:
        """The demonstration may stop (after a short hold)."""
        return all(self.finished)

    # --- ticking ------------------------------------------------------------------------

    def control(self) -> np.ndarray:
        """One control tick: every program advances once; returns (N, 2) wheel speeds."""
        self.teleop.tick()
        cmd = np.zeros((self.n, 2))
        for i, prog in enumerate(self.programs):
            if self.finished[i]:
                self.skills[i] = (None, None)
                continue
            try:
                wheels, skill, target = next(prog)
            except StopIteration:
                self.finished[i] = True
                self.skills[i] = (None, None)
                continue
            cmd[i] = wheels
            # Hands off the sticks is idle, whatever the plan: labels say what a viewer sees.
            self.skills[i] = (skill, target) if wheels != IDLE else (None, None)
        return cmd

    def over(self) -> bool:
        """Stop when every program is finished and the scene has settled for a moment."""
        if self.world.time_s >= self.max_time_s:
            return True
        if self.all_done():
            self._hold_s += self.tick_s
        return self._hold_s >= 1.0

    # --- observations -------------------------------------------------------------------

    def pose(self, i: int) -> np.ndarray:
        return self.world.robot_poses()[i]

    def obj(self, oid: str) -> np.ndarray:
        return self.world.object_poses()[oid]

    def touching(self, i: int, oid: str) -> bool:
        return frozenset((f"robot:{self.world.robot_ids[i]}", oid)) in self.world.contacts()

    def gap(self, i: int, oid: str) -> float:
        """Edge-to-edge distance (m) between robot ``i``'s square and ``oid``'s footprint."""
        p, c = self.pose(i), self.obj(oid)
        spec = self.specs[oid]
        side = self.scene.robot_params(self.scene.robots[i]).size_m
        robot = np.array(object_outline("box", side, *map(float, p)))
        obj = np.array(object_outline(spec.shape, spec.size_m, *map(float, c)))
        return float(convex_polygon_gap(robot, obj))

    # --- reusable behaviours ------------------------------------------------------------

    def wait(self, seconds: float, skill: str | None = None, target: str | None = None) -> Program:
        for _ in range(max(1, round(seconds / self.tick_s))):
            yield IDLE, skill, target

    def approach(
        self,
        i: int,
        goal: Callable[[], np.ndarray],
        avoid: str | None = None,
        speed: float = 0.12,
        tol: float = 0.008,
        target: str | None = None,
        face: Callable[[], float] | None = None,
        timeout_s: float = 25.0,
        overshoot: bool = False,
        avoid_robots: bool = False,
        give_up_stuck: bool = False,
    ) -> Program:
        """Drive to a (moving) point, going around ``avoid`` and every other object (and,
        with ``avoid_robots``, round the other robots). Blocked for :data:`STUCK_S`, it
        stops with ``give_up_stuck`` (as a person stops pushing against what is in the way)
        and otherwise presses on, labelled idle: the robot is seen standing."""
        yield from self.wait(self.teleop.reaction_delay_s(), None, None)
        # Half the time the operator stops a little late and comes back: a small overshoot.
        late = overshoot and self.rng.random() < 0.5
        overshoot_m = float(self.rng.uniform(0.004, 0.012)) if late else 0.0
        past: np.ndarray | None = None  # the overshoot direction, fixed when close
        recent: deque[np.ndarray] = deque(maxlen=round(STUCK_S / self.tick_s))
        for _ in range(round(timeout_s / self.tick_s)):
            p = self.pose(i)
            recent.append(p)
            stuck = len(recent) == recent.maxlen and _still(recent[0], p)
            if stuck and give_up_stuck:
                break
            g = goal()
            dist = float(np.hypot(*(g - p[:2])))
            if overshoot_m > 0 and past is None and dist < 0.04:
                past = unit(g - p[:2])
            if past is not None and overshoot_m > 0:
                beyond = g + past * overshoot_m
                if float(np.hypot(*(beyond - p[:2]))) < tol or float((p[:2] - g) @ past) > 0:
                    overshoot_m = 0.0  # went past: now come back to the goal
                else:
                    g = beyond
            elif dist < tol:
                break
            aim = self.around_obstacles(p, g, avoid, robot=i if avoid_robots else None)
            # Still pressing on, but what a viewer sees is a robot that has stopped.
            skill, about = (None, None) if stuck else ("approach", target)
            yield self.teleop.goto(i, p, aim, speed, tol_m=0.0), skill, about
        if face is not None:
            for _ in range(round(3.0 / self.tick_s)):
                p = self.pose(i)
                wheels = self.teleop.goto(i, p, p[:2], 0.0, face=face())
                if wheels == IDLE:
                    break
                yield wheels, "approach", target

    def around_obstacles(
        self, p: np.ndarray, goal: np.ndarray, target: str | None, robot: int | None = None
    ) -> np.ndarray:
        """The goal, or a detour waypoint round the nearest object (or robot) in the way.

        Another robot is an obstacle unless it stands next to the goal (a pushing partner).
        """
        visible = self.world.object_visible()
        poses = self.world.object_poses()
        ids = [o for o, spec in self.specs.items() if spec.kind != "leader" and visible[o]]
        if target is not None and target not in ids:
            ids.append(target)
        obstacles = [
            (poses[o][:2], self.specs[o].size_m * 0.71 + 0.035, self.may_nudge(o)) for o in ids
        ]
        if robot is not None:
            clear = 0.05  # two half-diagonals of a 4 cm robot, plus a margin
            for j, q in enumerate(self.world.robot_poses()[:, :2]):
                if j != robot and float(np.hypot(*(goal - q))) > clear:
                    obstacles.append((q, clear, False))
        obstacles.sort(key=lambda o: float(np.hypot(*(o[0] - p[:2]))))
        for centre, clear_m, far_ok in obstacles:
            aim = detour(p[:2], goal, centre, clear_m, far_ok)
            if aim is not goal:
                return aim
        return goal

    def may_nudge(self, oid: str) -> bool:
        """Whether a robot driving well past ``oid`` may brush it aside rather than go round
        (yes by default: a nudged object is pushed on later anyway)."""
        return True

    def detach_and_retreat(self, i: int, oid: str, back_m: float = 0.035) -> Program:
        """Back off the object (when still at it), then move away from it."""
        c, p = self.obj(oid), self.pose(i)[:2]
        reach = support(self.specs[oid].shape, self.specs[oid].size_m, c, unit(p - c[:2]))
        if float(np.hypot(*(p - c[:2]))) - reach < ROBOT_HALF_M + 0.01:  # touching, give or take
            for _ in range(max(1, round(back_m / 0.05 / self.tick_s))):
                yield self.teleop.straight(-0.05), "detach", oid
        c = self.obj(oid)[:2]
        p = self.pose(i)[:2]
        away = unit(p - c)
        tw, th = self.scene.table.width_m, self.scene.table.height_m
        dest = np.clip(
            p + away * float(self.rng.uniform(0.05, 0.08)), [0.05, 0.05], [tw - 0.05, th - 0.05]
        )
        yield from (
            (w, "retreat", oid)
            for w, _, _ in self.approach(
                i,
                lambda: dest,
                avoid=oid,
                speed=0.08,
                tol=0.01,
                timeout_s=6.0,
                give_up_stuck=True,
            )
        )

    def push(
        self,
        i: int,
        oid: str,
        goal: Callable[[], np.ndarray],
        lateral_m: float,
        done: Callable[[], bool],
        speed: float = 0.05,
        timeout_s: float = 60.0,
        team: tuple[int, ...] = (),
    ) -> Program:
        """Approach the far side of ``oid``, touch it and push it towards ``goal``.

        With a ``team``, nobody pushes until every member touches the object, and everyone
        pauses while a member that slipped off goes round again.
        """
        spec = self.specs[oid]

        def contact_point(extra: float) -> np.ndarray:
            c = self.obj(oid)
            d = unit(goal() - c[:2])
            n = np.array([-d[1], d[0]])
            reach = support(spec.shape, spec.size_m, c, -d)
            return c[:2] - d * (reach + ROBOT_HALF_M + extra) + n * lateral_m

        elapsed = 0.0
        while elapsed < timeout_s and not done():
            for w, s, _ in self.approach(
                i,
                lambda: contact_point(0.025),
                avoid=oid,
                tol=0.012,
                target=oid,
                avoid_robots=True,
                give_up_stuck=True,
            ):
                if done():  # the partners finished the job meanwhile
                    return
                elapsed += self.tick_s
                yield w, s, oid
            recent: deque[np.ndarray] = deque(maxlen=round(STUCK_S / self.tick_s))
            for _ in range(round(4.0 / self.tick_s)):  # move to contact
                recent.append(self.pose(i))
                blocked = len(recent) == recent.maxlen and _still(recent[0], recent[-1])
                if self.touching(i, oid) or done() or blocked:
                    break
                elapsed += self.tick_s
                yield (
                    self.teleop.goto(i, self.pose(i), contact_point(-0.01), 0.04, tol_m=0.0),
                    "move_to_contact",
                    oid,
                )
            self.ready.add(i)
            for tick in self.wait_for_team(team):
                elapsed += self.tick_s
                yield tick
            lost = 0
            while elapsed < timeout_s and not done():
                if not set(team) <= self.ready:  # a partner slipped off: hold still
                    elapsed += self.tick_s
                    yield IDLE, None, None
                    continue
                p = self.pose(i)
                c = self.obj(oid)
                d = unit(goal() - c[:2])
                n = np.array([-d[1], d[0]])
                off_lat = float((p[:2] - c[:2]) @ n) - lateral_m
                behind = float((c[:2] - p[:2]) @ d) - support(spec.shape, spec.size_m, c, -d)
                # Slipped off: too far sideways, or fallen back from the object.
                if abs(off_lat) > spec.size_m * 0.45 or behind > 0.05:
                    lost += 1
                    if lost > 3:
                        self.ready.discard(i)
                        break  # go round and try again, as a person would
                else:
                    lost = 0
                elapsed += self.tick_s
                aim = contact_point(-0.03)
                # Pushing is touching: a few millimetres off, the robot is closing in. (Not
                # how far it is behind the object: beside a turned box's back corner, that
                # says touching from centimetres away.)
                skill = "transport" if self.gap(i, oid) < 0.004 else "move_to_contact"
                yield (
                    self.teleop.goto(i, p, aim, speed, feedforward_mps=0.02, tol_m=0.0),
                    skill,
                    oid,
                )

    def wait_for_team(self, team: tuple[int, ...], timeout_s: float = 15.0) -> Program:
        """Hold still (idle) until every robot of ``team`` is ready."""
        for _ in range(round(timeout_s / self.tick_s)):
            if set(team) <= self.ready:
                return
            yield IDLE, None, None

    def turn_to(self, i: int, heading: float, skill: str | None, target: str | None) -> Program:
        for _ in range(round(3.0 / self.tick_s)):
            p = self.pose(i)
            if abs(wrap_angle(heading - float(p[2]))) < 0.05:
                return
            yield self.teleop.goto(i, p, p[:2], 0.0, face=heading), skill, target


def _still(before: np.ndarray, now: np.ndarray) -> bool:
    """Neither moved 5 mm nor turned 0.1 rad between two poses."""
    moved = float(np.hypot(*(now[:2] - before[:2])))
    return moved < 0.005 and abs(wrap_angle(float(now[2] - before[2]))) < 0.1


def angle_of(v: np.ndarray) -> float:
    return math.atan2(float(v[1]), float(v[0]))
