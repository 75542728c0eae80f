"""The executor: runs a task graph on a world, segment by segment, role by role.

The paper's Robot Execution Module: each segment's goal is resolved by the planners into
targets for the robots bound to its roles (:mod:`lfdc.runtime.goals`), and its skill drives
them there. Segments of different roles run concurrently; a segment starts when

* every ``order`` predecessor has ended (and, implicitly, every segment that ends at the
  keypoint it starts at),
* its ``sync`` partners can start in the same tick,
* its start keypoint, if a behaviour trigger, has happened in the world (the intruder
  ``appear``-s, the leader ``start_moving``-s).

It ends when its skill reports success and the goal condition holds; a segment ending at a
``boundary`` keypoint holds its goal (re-resolved every tick where the goal moves) until the
trial ends, i.e. until it has held for ``hold_s`` with its reference objects at rest. A
segment fails on its skill's failure (a stall), a timeout (``segment.timeout_s``) or a
sustained collision; it is then replanned from where the robots are, ``max_retries`` times,
and after that the run stops with :class:`SegmentFailed` naming the segment and why.

The control loop runs every ``control_every`` physics steps (15 Hz over 60 Hz physics).
What it acts on comes from a :class:`~lfdc.runtime.camera_sensing.Sensor` (the exact state,
or the overhead camera tracked); a robot the camera does not see is held still, and its
segment fails (and is retried) once it has stayed unseen for ``unseen_s``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np

from lfdc.dsl.checks import order_graph
from lfdc.dsl.goals import goal_references
from lfdc.dsl.graph import Keypoint, Segment, TaskGraph
from lfdc.errors import LfdcError
from lfdc.runtime.avoidance import give_way
from lfdc.runtime.binding import Binding, bind
from lfdc.runtime.camera_sensing import Sensed, Sensor, StateSensor
from lfdc.runtime.contact_goals import ObjectPoseResolver, zone_centres
from lfdc.runtime.goals import WorldView
from lfdc.runtime.keep_clear import keep_clear, lane_points
from lfdc.runtime.preflight import require_skills
from lfdc.runtime.resolvers import make_resolver
from lfdc.runtime.segments import (
    ExecutionResult,
    ExecutorConfig,
    SegmentFailed,
    SegmentReport,
    SegmentRun,
    SegmentState,
)
from lfdc.runtime.sensing import ObjectTracker
from lfdc.runtime.skill_runner import SkillRunner
from lfdc.sim.success import Rollout
from lfdc.sim.world import World
from lfdc.skills_lib.base import Observation, Status
from lfdc.skills_lib.drive import DriveLimits
from lfdc.skills_lib.registry import SkillRegistry, default_registry

# Goals that put an object somewhere: an object already there is left alone.
PLACING_GOAL_TYPES = frozenset({"object_pose", "zone_by_attribute"})
# Segments working on an object, whose way waiting robots clear.
OBJECT_WORK_GOAL_TYPES = PLACING_GOAL_TYPES | {"contact"}


class Executor:
    """Runs ``task`` on ``world``; build one per trial and call :meth:`run`."""

    def __init__(
        self,
        task: TaskGraph,
        world: World,
        *,
        binding: Binding | None = None,
        registry: SkillRegistry | None = None,
        config: ExecutorConfig | None = None,
        on_tick: Callable[[Executor], None] | None = None,
        on_step: Callable[[World], None] | None = None,
        sensor: Sensor | None = None,
    ) -> None:
        self.task = task
        self.world = world
        self.config = config or ExecutorConfig()
        self.binding = binding or bind(task, world.scene)
        self.registry = registry or default_registry()
        require_skills(task, self.registry)
        self.on_tick = on_tick
        self.on_step = on_step
        self.limits = DriveLimits.of(world.scene.robot_defaults)
        self.keypoints: dict[str, Keypoint] = {k.id: k for k in task.keypoints}
        self.runs = {
            s.id: SegmentRun(s, self.binding.robots_of(s.roles), holds_until_end=self._holds(s))
            for s in task.segments
        }
        graph = order_graph(task)
        for a in task.segments:  # a segment starting where another ends comes after it
            for b in task.segments:
                if a.id != b.id and a.end == b.start:
                    graph.add_edge(a.id, b.id)
        self.predecessors = {s.id: list(graph.predecessors(s.id)) for s in task.segments}
        self.sync: dict[str, set[str]] = {s.id: {s.id} for s in task.segments}
        for e in task.edges:
            if e.kind == "sync":
                group = self.sync[e.source] | self.sync[e.target]
                for sid in group:
                    self.sync[sid] = group
        self.objects = {o.id: o for o in world.scene.objects}
        self.zone_centres = zone_centres({z.id: z for z in world.scene.zones})
        self.zone_colours = {z.id: z.colour for z in world.scene.zones}
        self.table_size = (world.scene.table.width_m, world.scene.table.height_m)
        self.robot_index = {r: i for i, r in enumerate(world.robot_ids)}
        self.sensor: Sensor = sensor or StateSensor()
        self.tracker = ObjectTracker(
            {},
            moved_m=self.config.moved_m,
            trail_step_m=self.config.trail_step_m,
            motion_eps_m=self.sensor.motion_eps_m,
            # a pushed object turned in place has moved (rotate's end keypoint: it stops)
            lever_m={o.id: o.size_m / 2 for o in world.scene.objects if o.kind == "object"},
        )
        self.robot_hist: list[np.ndarray] = []  # robot poses as sensed (what the loop acts on)
        self.true_robot_hist: list[np.ndarray] = []  # the simulator's, for the success check
        self.object_hist: list[np.ndarray] = []
        self.seen_s = np.zeros(len(world.robot_ids))  # when each robot was last seen
        self.ticks = 0
        self._contact_since: dict[frozenset[str], float] = {}
        self._placed: dict[str, bool] = {}  # object entity -> already in place at its turn

    def _holds(self, segment: Segment) -> bool:
        end = self.keypoints.get(segment.end)
        return end is not None and end.type == "boundary"

    @property
    def dt_s(self) -> float:
        """Control period (s)."""
        return self.config.control_every * self.world.dt

    # -- sensing -------------------------------------------------------------------------------
    def _view(self) -> tuple[WorldView, Observation]:
        w = self.world
        now = w.time_s
        sensed: Sensed = self.sensor.sense(w)
        rp = sensed.robot_poses
        self.seen_s[sensed.robot_seen] = now
        op = w.object_poses()
        self.tracker.update(now, sensed.object_poses)
        robots = {r: rp[i] for i, r in enumerate(w.robot_ids)}
        objects = dict(sensed.object_poses)
        trails = self.tracker.trails()
        view = WorldView(
            now, robots, objects, self.objects, self.table_size, trails, self.zone_centres,
            self.zone_colours,
        )  # fmt: skip
        vel = w.robot_velocities()
        prox = w.proximity()
        obs = Observation(
            time_s=now,
            robot_poses=robots,
            object_poses=objects,
            robot_velocities={r: vel[i] for i, r in enumerate(w.robot_ids)},
            proximity_m={r: float(prox[i]) for i, r in enumerate(w.robot_ids)},
        )
        self.robot_hist.append(rp.copy())
        self.true_robot_hist.append(w.robot_poses())
        self.object_hist.append(np.array([op[o] for o in w.object_ids]).reshape(-1, 3))
        return view, obs

    # -- segment life --------------------------------------------------------------------------
    def _ready(self, run: SegmentRun, view: WorldView) -> bool:
        if run.state is not SegmentState.WAITING:
            return False
        if any(
            self.runs[p].state is not SegmentState.DONE for p in self.predecessors[run.segment.id]
        ):
            return False
        busy = {r for other in self.runs.values() if other.active for r in other.robots}
        if busy & set(run.robots):
            return False
        # A goal about an object not on the table yet waits for it, even when the task file
        # (a compiled one, say) has no 'appear' trigger at the segment's start.
        for _, ref in goal_references(run.segment.goal):
            oid = self.binding.objects.get(ref)
            if oid is not None and oid not in view.object_poses:
                return False
        return self.tracker.triggered(
            self.keypoints[run.segment.start], self.binding.objects, view.object_poses, view.time_s
        )

    def _begin_attempt(self, run: SegmentRun, view: WorldView) -> None:
        seg = run.segment
        run.attempts += 1
        run.attempt_started_s = view.time_s
        run.held_since_s = None
        run.reached_s = None
        run.resolver = make_resolver(seg, run.robots, self.binding, run.memory)
        targets = run.resolver.resolve(view)
        if run.runner is None:
            run.runner = SkillRunner(
                self.registry.make(self.registry.resolve(seg.skill), limits=self.limits), seg.id
            )
        run.runner.start(run.robots, targets)
        run.state = SegmentState.RUNNING

    def _pushing_rows(self) -> list[int]:
        """Rows of the robots now running a segment that moves an object (transport, turn)."""
        return [
            self.robot_index[r]
            for run in self.runs.values()
            if run.active and run.segment.goal.type in PLACING_GOAL_TYPES
            for r in run.robots
        ]

    def _keep_clear_wheels(self, view: WorldView) -> np.ndarray:
        """Wheel speeds moving robots that wait (in no running segment) out of the way of
        the robots working on an object: their poses, targets, paths and the object's lane
        to its goal (lfdc.runtime.keep_clear)."""
        waiting = np.ones(len(self.robot_index), dtype=bool)
        active = [run for run in self.runs.values() if run.active]
        for run in active:
            waiting[[self.robot_index[r] for r in run.robots]] = False
        if not waiting.any():  # the common case: every robot is in a segment
            return np.zeros((len(self.robot_index), 2))
        points: list[np.ndarray] = []
        for run in active:
            if run.segment.goal.type not in OBJECT_WORK_GOAL_TYPES or run.resolver is None:
                continue
            for r in run.robots:
                here = np.asarray(view.robot_poses[r][:2], dtype=float)
                target = run.resolver.targets.get(r)
                path = [here] if target is None else [here, *target.params.get("waypoints", ())]
                if target is not None:
                    path.append(np.asarray(target.position[:2], dtype=float))
                points += [lane_points(a, b) for a, b in itertools.pairwise(path)]
                points.append(here[None])
            if isinstance(run.resolver, ObjectPoseResolver):  # the pushed object's lane
                goal_xy = run.resolver.object_goal(view)[0]
                obj = run.resolver.object_pose(view, run.resolver.goal.object)
                points.append(lane_points(obj, goal_xy))
        if not points:
            return np.zeros((len(self.robot_index), 2))
        return keep_clear(
            self.robot_hist[-1], waiting, np.vstack(points), view.table_size, self.limits
        )

    def _left_alone(self, run: SegmentRun, view: WorldView) -> str | None:
        """Why ``run`` is skipped: an object it is about was already where the task puts it
        when the first segment about it came up (sorting leaves a sorted object alone)."""
        for _, ref in goal_references(run.segment.goal):
            if ref not in self.binding.objects:
                continue
            if ref not in self._placed:
                self._placed[ref] = self._placed_now(ref, view)
            if self._placed[ref]:
                return f"left alone: '{ref}' is already where the task puts it"
        return None

    def _placed_now(self, entity: str, view: WorldView) -> bool:
        """Whether ``entity``'s placing goal (object pose, zone by attribute) holds now,
        before any segment about it ran."""
        placing = [
            s
            for s in self.task.segments
            if s.goal.type in PLACING_GOAL_TYPES and getattr(s.goal, "object", None) == entity
        ]
        if not placing or any(self.runs[s.id].state is not SegmentState.WAITING for s in placing):
            return False
        seg = placing[0]
        try:
            return make_resolver(seg, self.runs[seg.id].robots, self.binding).holds(view)
        except LfdcError:
            return False

    def _fail(self, run: SegmentRun, reason: str, view: WorldView) -> None:
        if run.runner is not None:
            run.runner.stop(Status.FAILURE)
        if run.attempts <= self.config.max_retries:
            try:
                self._begin_attempt(run, view)  # replan from where the robots are now
                return
            except LfdcError as exc:
                reason = f"{reason}; replanning failed: {exc}"
        run.state = SegmentState.FAILED
        run.ended_s = view.time_s
        run.reason = f"{reason} (after {run.attempts} attempt(s))"

    def _collision(self, run: SegmentRun, view: WorldView) -> str | None:
        """Sustained contact of a robot still on its way (one at its target may touch)."""
        assert run.resolver is not None
        now = view.time_s
        errors = run.resolver.errors_m(view)
        tolerance = run.resolver.tolerance_m
        names = {f"robot:{r}" for r, e in zip(run.robots, errors, strict=True) if e > tolerance}
        # The object a segment acts on (pushes, turns, touches, backs off) is no collision.
        touched = {
            self.binding.objects[ref]
            for field, ref in goal_references(run.segment.goal)
            if ref in self.binding.objects
            and (field == "object" or run.segment.goal.type == "clearance")
        }
        if run.segment.goal.type in OBJECT_WORK_GOAL_TYPES:
            # Working on one object, a robot may nudge its neighbours (colour sorting's
            # objects stand a few centimetres apart); walls and robots still count.
            touched |= {oid for oid, spec in self.objects.items() if spec.kind == "object"}
        team = (
            {f"robot:{r}" for r in run.robots}
            if run.segment.goal.type in PLACING_GOAL_TYPES
            else set()
        )  # pushers of one object may touch each other
        for pair, since in self._contact_since.items():
            if pair & touched or pair <= team:
                continue
            held = now - max(since, run.attempt_started_s)  # within this attempt
            if names & pair and held >= self.config.collision_s:
                a, b = sorted(pair)
                return f"{a} and {b} have been in contact for {held:.1f} s (collision)"
        return None

    def _stalled(self, run: SegmentRun, view: WorldView) -> str | None:
        window = round(self.config.stall_s / self.dt_s)
        if run.resolver is None or len(self.robot_hist) <= window:
            return None
        if view.time_s - run.attempt_started_s < self.config.stall_s:
            return None
        errors = run.resolver.errors_m(view)
        old = self.robot_hist[-1 - window]
        stuck = []
        for k, r in enumerate(run.robots):
            i = self.robot_index[r]
            moved = float(np.linalg.norm(self.robot_hist[-1][i, :2] - old[i, :2]))
            if errors[k] > run.resolver.tolerance_m and moved < self.config.stall_m:
                stuck.append(r)
        if stuck:
            return f"robots {stuck} off target and moved under {self.config.stall_m * 1e3:.0f} mm in {self.config.stall_s:.1f} s (blocked?)"
        return None

    def _unseen(self, run: SegmentRun, now: float, least_s: float) -> str | None:
        """A robot of ``run`` the camera has not seen this attempt for ``least_s``."""
        since = max(run.attempt_started_s, 0.0)
        for r in run.robots:
            last = max(float(self.seen_s[self.robot_index[r]]), since)
            if now - last >= least_s:
                return f"robot {r} unseen by the camera for {now - last:.1f} s (its marker hidden?)"
        return None

    def _references_still(self, run: SegmentRun, now: float) -> bool:
        for _, ref in goal_references(run.segment.goal):
            oid = self.binding.objects.get(ref)
            if oid is not None and not self.tracker.still_for(oid, now, self.config.hold_s):
                return False
        return True

    def _tick_segment(
        self, run: SegmentRun, view: WorldView, obs: Observation
    ) -> dict[int, tuple[float, float]]:
        assert run.runner is not None and run.resolver is not None
        seg, now = run.segment, view.time_s
        try:
            if run.resolver.moving:  # retargeted only when the targets changed
                before = run.resolver.targets
                targets = run.resolver.resolve(view)
                if targets is not before:
                    run.runner.retarget(targets)
        except LfdcError as exc:
            self._fail(run, f"replanning the moving goal failed: {exc}", view)
            return {}
        status, commands = run.runner.tick(obs)
        holds = run.resolver.holds(view)
        if holds and run.reached_s is None:
            run.reached_s = now
        if run.holds_until_end:
            if holds:
                run.held_since_s = now if run.held_since_s is None else run.held_since_s
                run.state = SegmentState.HOLDING
            else:
                run.held_since_s = None
                run.state = SegmentState.RUNNING
        elif status is Status.SUCCESS and holds and self._end_happened(run, view):
            run.runner.stop(Status.SUCCESS)
            run.state, run.ended_s = SegmentState.DONE, now
            run.reason = "goal reached"
            return {}
        failure = None
        if status is Status.FAILURE:  # a skill cannot tell "no progress" from "not seen"
            failure = self._unseen(run, now, self.dt_s / 2) or run.runner.failure_reason()
        elif status is Status.SUCCESS and not holds and not run.holds_until_end:
            failure = "the skill reported success but the goal condition does not hold"
        elif now - run.attempt_started_s > seg.timeout_s and not self._within_time(run):
            err = run.resolver.errors_m(view)
            failure = f"timed out after {seg.timeout_s:.1f} s: robots still up to {err.max():.3f} m from their targets (tolerance {run.resolver.tolerance_m:.3f} m)"
        else:
            failure = (
                self._unseen(run, now, self.config.unseen_s)
                or self._collision(run, view)
                or self._stalled(run, view)
            )
        if failure is not None:
            self._fail(run, failure, view)
            return {}
        return commands

    def _end_happened(self, run: SegmentRun, view: WorldView) -> bool:
        """A segment ending at a behaviour trigger (the leader ``stop_moving``) waits for it."""
        end = self.keypoints[run.segment.end]
        return self.tracker.triggered(end, self.binding.objects, view.object_poses, view.time_s)

    def _within_time(self, run: SegmentRun) -> bool:
        """Timeouts bound reaching a goal; a holding segment that got there is on time."""
        return run.holds_until_end and run.reached_s is not None

    def _settled(self, run: SegmentRun, now: float) -> bool:
        return (
            run.holds_until_end
            and run.held_since_s is not None
            and now - run.held_since_s >= self.config.hold_s
            and self._references_still(run, now)
        )

    # -- the loop ------------------------------------------------------------------------------
    def status_line(self) -> str:
        """A one-line summary of every segment, for progress displays."""
        parts = [f"{sid}:{run.state.value}" for sid, run in self.runs.items()]
        return f"t={self.world.time_s:6.2f}s " + " ".join(parts)

    def run(
        self, max_time_s: float | None = None, *, raise_on_failure: bool = True
    ) -> ExecutionResult:
        """Run until every segment has ended (or holds, settled), one fails, or time is up."""
        limit = max_time_s
        if limit is None:
            limit = self.config.extra_time_s + sum(
                s.timeout_s * (1 + self.config.max_retries) for s in self.task.segments
            )
        wheels = np.zeros((len(self.world.robot_ids), 2))
        try:
            success, reason = self._loop(limit, wheels)
        finally:
            self._stop_runners()
        self.world.set_wheel_speeds(np.zeros_like(wheels))
        result = self._result(success, reason)
        if not success and raise_on_failure:
            bad = next((r for r in self.runs.values() if r.state is SegmentState.FAILED), None)
            sid = bad.segment.id if bad is not None else "?"
            raise SegmentFailed(sid, bad.reason if bad is not None else reason, result)
        return result

    def _stop_runners(self) -> None:
        """The trial is over: every skill still running or holding is terminated (a settled
        holding segment with SUCCESS, any other with INVALID)."""
        for run in self.runs.values():
            if run.runner is not None and run.runner.active:
                settled = run.state is SegmentState.HOLDING and self._settled(
                    run, self.world.time_s
                )
                run.runner.stop(Status.SUCCESS if settled else Status.INVALID)

    def _loop(self, limit: float, wheels: np.ndarray) -> tuple[bool, str]:
        """Tick until every segment has ended or settled, one fails, or ``limit`` passes."""
        success, reason = False, ""
        while True:
            view, obs = self._view()
            self._update_contacts(view.time_s)
            starting = [r for r in self.runs.values() if self._ready(r, view)]
            ready_ids = {r.segment.id for r in starting}
            for run in starting:
                if not self.sync[run.segment.id] <= ready_ids | {
                    s for s, rr in self.runs.items() if rr.state is not SegmentState.WAITING
                }:
                    continue
                run.started_s = view.time_s
                alone = self._left_alone(run, view)
                if alone is not None:
                    run.state, run.ended_s, run.reason = SegmentState.DONE, view.time_s, alone
                    continue
                try:
                    self._begin_attempt(run, view)
                except LfdcError as exc:
                    run.state, run.ended_s, run.reason = (
                        SegmentState.FAILED,
                        view.time_s,
                        f"planning failed: {exc}",
                    )
            wheels[:] = 0.0
            for run in self.runs.values():
                if run.active:
                    for r, (left, right) in self._tick_segment(run, view, obs).items():
                        wheels[self.robot_index[r]] = (left, right)
            if self.config.keep_clear:
                wheels += self._keep_clear_wheels(view)
            wheels[self.seen_s < self.world.time_s] = 0.0  # unseen robots wait to be seen
            if self.config.give_way:
                yielded = give_way(self.robot_hist[-1], wheels, self.limits.wheel_base_m)
                # Pushers of one object work side by side on purpose: they never yield.
                pushing = self._pushing_rows()
                yielded[pushing] = wheels[pushing]
                wheels = yielded
            failed = [r for r in self.runs.values() if r.state is SegmentState.FAILED]
            if failed:
                reason = f"segment '{failed[0].segment.id}' failed: {failed[0].reason}"
                break
            if all(
                r.state is SegmentState.DONE or self._settled(r, view.time_s)
                for r in self.runs.values()
            ):
                success, reason = True, "every segment reached its goal"
                break
            if view.time_s >= limit:
                waiting = [r for r in self.runs.values() if r.state is SegmentState.WAITING]
                if waiting:
                    kp = waiting[0].segment.start
                    reason = f"segment '{waiting[0].segment.id}' never started: keypoint '{kp}' did not happen within {limit:.1f} s"
                else:
                    reason = f"time limit {limit:.1f} s reached with segments still running"
                running = [r for r in self.runs.values() if r.state is SegmentState.RUNNING]
                if not waiting and not running:  # all done or holding: the trial is over
                    success, reason = True, f"every goal reached or held at the {limit:.1f} s limit"
                    break
                run_ = (waiting or running)[0]
                run_.state, run_.ended_s, run_.reason = SegmentState.FAILED, view.time_s, reason
                break
            if self.on_tick is not None:
                self.on_tick(self)
            self.world.set_wheel_speeds(wheels)
            self._step()
            self.ticks += 1
        return success, reason

    def _update_contacts(self, now: float) -> None:
        current = self.world.contacts()
        self._contact_since = {
            p: self._contact_since.get(p, now)
            for p in current
            if any(n.startswith("robot:") for n in p)
        }

    def _step(self) -> None:
        if self.on_step is None:
            self.world.step(self.config.control_every)
            return
        for _ in range(self.config.control_every):
            self.world.step(1)
            self.on_step(self.world)

    def _result(self, success: bool, reason: str) -> ExecutionResult:
        w = self.world
        rollout = Rollout(
            dt_s=self.dt_s,
            robot_ids=tuple(w.robot_ids),
            robot_poses=np.array(self.true_robot_hist).reshape(-1, len(w.robot_ids), 3),
            object_ids=tuple(w.object_ids),
            object_poses=np.array(self.object_hist).reshape(-1, len(w.object_ids), 3),
            object_kinds=tuple(self.objects[o].kind for o in w.object_ids),
            object_colours=tuple(self.objects[o].colour for o in w.object_ids),
            zones=tuple((z.colour, (z.x, z.y), (z.width_m, z.height_m)) for z in w.scene.zones),
        )
        reports = tuple(
            SegmentReport(
                sid, r.state.value, tuple(r.robots), r.attempts, r.started_s, r.ended_s, r.reason
            )
            for sid, r in self.runs.items()
        )
        return ExecutionResult(
            success, reason, w.time_s, reports, rollout, self.binding, self.ticks
        )


__all__ = [
    "ExecutionResult",
    "Executor",
    "ExecutorConfig",
    "SegmentFailed",
    "SegmentReport",
    "SegmentRun",
    "SegmentState",
]
