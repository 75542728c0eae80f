"""The demonstrations' transitions for the replay buffer (RLPD / SERL style).

Each demo video is read through the compiler (:func:`lfdc.compiler.compile.compile_video`:
pixels only, never the ``.truth.json`` beside it). The compiled segment of the skill gives
the frames from contact to the goal; the tracked poses, sampled at the env's action period,
give the observations; the actions are recovered from the tracked motion through the
differential-drive model (forward speed and turn rate -> wheel speeds), as residuals over
the prior when the prior is on; the rewards are the env's, computed from the tracked poses.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.errors import LfdcError
from lfdc.geometry import convex_polygon_gap
from lfdc.robot import DEFAULT_ROBOT, RobotModel
from lfdc.sim.scene import object_outline
from lfdc.skills_lib.learned.compiled import compile_demo, demo_video_files
from lfdc.skills_lib.learned.demo_scores import demo_probabilities, load_classifier
from lfdc.skills_lib.learned.env import CONTROL_DT_S
from lfdc.skills_lib.learned.observation import (
    ContactGoal,
    contact_observation,
    goal_error,
    goal_met,
)
from lfdc.skills_lib.learned.prior import PushPrior
from lfdc.skills_lib.learned.reward import StepEvents, step_reward
from lfdc.skills_lib.learned.spec import ContactSpec, RewardMode
from lfdc.skills_lib.manifest import sha256_file

TOUCH_GAP_M = 0.004  # a tracked robot this close to the box's outline is touching it
DEMO_CACHE_FORMAT = 4  # bump when what is cached changes


@dataclass(frozen=True)
class DemoTransitions:
    """(T, ...) arrays of one or more demos' transitions, ready for a replay buffer."""

    observations: np.ndarray
    next_observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray

    def __len__(self) -> int:
        return len(self.rewards)

    @staticmethod
    def concat(parts: list[DemoTransitions]) -> DemoTransitions:
        return DemoTransitions(
            *(np.concatenate([getattr(p, f) for p in parts]) for f in DemoTransitions.fields())
        )

    @staticmethod
    def fields() -> tuple[str, ...]:
        return ("observations", "next_observations", "actions", "rewards", "dones")


@dataclass(frozen=True)
class DemoSource:
    """A demo video and its sha256 (for the skill's manifest)."""

    path: Path
    sha256: str
    transitions: int


def recovered_wheels(
    before: np.ndarray, after: np.ndarray, dt_s: float, robot: RobotModel
) -> np.ndarray:
    """(N, 2) wheel speeds (m/s) that move each robot from ``before`` to ``after`` in ``dt_s``.

    The differential-drive model: forward speed along the mean heading, turn rate from the
    heading change; clipped to the wheels' top speed.
    """
    mid = before[:, 2] + 0.5 * wrap_angle(after[:, 2] - before[:, 2])
    d = after[:, :2] - before[:, :2]
    v = (d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)) / dt_s
    w = wrap_angle(after[:, 2] - before[:, 2]) / dt_s
    half = robot.wheel_base_m / 2.0
    wheels = np.column_stack([v - w * half, v + w * half])
    return np.clip(wheels, -robot.max_wheel_speed_mps, robot.max_wheel_speed_mps)


def _touching(robots: np.ndarray, obj: np.ndarray, size_m: float, robot: RobotModel) -> int:
    box = np.array(object_outline("box", size_m, *map(float, obj)))
    count = 0
    for p in robots:
        square = np.array(object_outline("box", robot.size_m, *map(float, p)))
        count += float(convex_polygon_gap(square, box)) < TOUCH_GAP_M
    return count


def _learnable_segments(result: object, spec: ContactSpec, video: Path) -> list[Any]:
    """The compiled demo's segments of the skill's mode done by as many robots as it drives
    (colour sorting: each robot's pushes of its own objects)."""
    task = result.task  # type: ignore[attr-defined]
    found = [
        seg
        for seg in task.segments
        if seg.label == spec.mode
        and (seg.provenance is None or len(seg.provenance.robots) == spec.robots)
    ]
    if not found:
        labels = ", ".join(s.label for s in task.segments)
        raise LfdcError(
            f"{video}: the compiled demo has no '{spec.mode}' segment of {spec.robots} "
            f"robot(s) (segments: {labels})"
        )
    return found


def _track_of(result: object, entity_id: str | None, kinds: str) -> Any:
    """The track a demo entity (object or zone) was compiled from, else None."""
    task, tracks = result.task, result.tracks  # type: ignore[attr-defined]
    ents = task.entities.objects if kinds == "object" else task.entities.zones
    track_id = next((e.demo_track for e in ents if e.id == entity_id), None)
    return next((o for o in tracks.objects if o.track_id == track_id), None)


def _demo_goal(
    result: object, spec: ContactSpec, seg: Any, start: int
) -> tuple[ContactGoal, np.ndarray]:
    """The segment's goal (its zone's tracked centre - the zone of the object's colour for a
    sorting push - or a half turn from the start) and the object's tracked poses."""
    tracks = result.tracks  # type: ignore[attr-defined]
    goal_spec = seg.goal
    box = _track_of(result, getattr(goal_spec, "object", None), "object") or next(
        o for o in tracks.objects if o.kind == "object"
    )
    theta = np.nan_to_num(box.theta, nan=0.0)  # a cylinder has no heading
    poses = np.column_stack([box.x, box.y, theta])
    size = float(box.size_m[0])
    table = tuple(tracks.table_size_m)
    shape = box.shape if box.shape == "cylinder" else "box"
    if spec.mode == "transport":
        zones = [o for o in tracks.objects if o.kind == "zone"]
        if goal_spec.type == "zone_by_attribute":
            zone = next((z for z in zones if z.colour == box.colour), zones[0])
        else:
            zone = _track_of(result, getattr(goal_spec, "reference", None), "zone") or zones[0]
        goal = ContactGoal(
            (float(np.median(zone.x)), float(np.median(zone.y))),
            None,
            size,
            table,
            spec.position_tolerance_m,
            object_shape=shape,
        )
    else:
        x0, y0, th0 = poses[start]
        goal = ContactGoal(
            (float(x0), float(y0)),
            float(th0) + spec.rotation_rad,
            size,
            table,
            spec.position_tolerance_m,
            spec.rotation_tolerance_rad,
            object_shape=shape,
        )
    return goal, poses


def demo_transitions(
    video: Path,
    spec: ContactSpec,
    *,
    reward: RewardMode,
    prior: bool,
    residual_scale: float,
    action_repeat: int,
    compile_cache: Path | None = None,
    classifier: Any = None,
) -> DemoTransitions:
    """One demo video -> its transitions from contact to goal (see the module docstring),
    every segment of the skill's mode and robot count; with ``classifier``, C(I) of each
    next frame enters the reward as in the env."""
    result = compile_demo(video, compile_cache)
    tracks = result.tracks
    by_id = {r.robot_id: r for r in tracks.robots}
    frames_of = {k.id: k.frame for k in result.task.keypoints}
    parts = []
    for seg in _learnable_segments(result, spec, video):
        ids = list(seg.provenance.robots) if seg.provenance is not None else sorted(by_id)
        if len(ids) != spec.robots or not set(ids) <= set(by_id):
            raise LfdcError(f"{video}: {len(ids)} robots tracked, the skill takes {spec.robots}")
        robots = np.stack(
            [np.column_stack([by_id[r].x, by_id[r].y, by_id[r].theta]) for r in ids], axis=1
        )  # (T, N, 3)
        start, end = frames_of[seg.start], frames_of[seg.end]
        goal, box = _demo_goal(result, spec, seg, start)
        settings = {
            "reward": reward,
            "prior": prior,
            "residual_scale": residual_scale,
            "action_repeat": action_repeat,
            "classifier": classifier,
        }
        parts.append(_transitions(video, tracks, robots, box, goal, start, end, spec, **settings))
    return DemoTransitions.concat(parts)


def _transitions(
    video: Path,
    tracks: Any,
    robots: np.ndarray,
    box: np.ndarray,
    goal: ContactGoal,
    start: int,
    end: int,
    spec: ContactSpec,
    *,
    reward: RewardMode,
    prior: bool,
    residual_scale: float,
    action_repeat: int,
    classifier: Any,
) -> DemoTransitions:
    """One segment's transitions: robots (T, N, 3) and the object (T, 3) from ``start`` to
    ``end``, sampled at the env's action period."""
    step = max(1, round(tracks.fps * CONTROL_DT_S * action_repeat))
    dt = step / tracks.fps
    frames = list(range(start, end - step + 1, step))
    pusher = PushPrior(goal, DEFAULT_ROBOT)
    top = DEFAULT_ROBOT.max_wheel_speed_mps
    out: dict[str, list[np.ndarray | float | bool]] = {f: [] for f in DemoTransitions.fields()}
    probability: dict[int, float] = {}
    if classifier is not None and reward in ("full", "classifier"):
        ends = [t + step for t in frames]
        probability = demo_probabilities(video, tracks, classifier, goal, box[start], ends)
    reached = False
    for t in frames:
        a, b = robots[t], robots[t + step]
        wheels = recovered_wheels(a, b, dt, DEFAULT_ROBOT)
        if prior:
            action = (wheels - pusher.wheels(a, box[t])) / (residual_scale * top)
        else:
            action = wheels / top
        p = probability.get(t + step, 0.0)
        at_goal = p >= classifier.threshold if probability else goal_met(box[t + step], goal)
        events = StepEvents(
            goal_error(box[t], goal) - goal_error(box[t + step], goal),
            goal_error(box[t + step], goal),
            _touching(b, box[t + step], goal.object_size_m, DEFAULT_ROBOT),
            at_goal and not reached,
            None,
        )
        reached = reached or at_goal
        out["observations"].append(contact_observation(a, box[t], goal))
        out["next_observations"].append(contact_observation(b, box[t + step], goal))
        out["actions"].append(np.clip(action, -1.0, 1.0).ravel())
        out["rewards"].append(step_reward(reward, spec, events, p))
        out["dones"].append(False)
    if not frames:
        raise LfdcError(f"{video}: the '{spec.mode}' segment is too short to learn from")
    out["dones"][-1] = bool(goal_met(box[frames[-1] + step], goal))
    return DemoTransitions(
        *(np.asarray(out[f], dtype=np.float32) for f in DemoTransitions.fields())
    )


def load_demos(
    demos_dir: Path,
    spec: ContactSpec,
    *,
    reward: RewardMode,
    prior: bool,
    residual_scale: float,
    action_repeat: int,
    cache_dir: Path | None = None,
    limit: int | None = None,
    compile_cache: Path | None = None,
    scorer_dir: Path | None = None,
) -> tuple[DemoTransitions | None, list[DemoSource]]:
    """Every ``*.mp4`` in ``demos_dir`` (sorted, at most ``limit``) -> transitions.

    Compiled transitions are cached in ``cache_dir`` by the video's hash and the settings,
    so a resumed run does not compile its demos again. A demo that does not compile or has
    no such segment is skipped (the demonstrators fail on about one contact seed in six).
    """
    if not demos_dir.is_dir():
        raise LfdcError(f"--demos: {demos_dir} is not a folder of demo videos")
    videos = demo_video_files(demos_dir)[:limit]
    if not videos:
        raise LfdcError(f"--demos: no .mp4 demo videos in {demos_dir}")
    classifier, clf_id = load_classifier(scorer_dir if reward in ("full", "classifier") else None)
    key = f"{DEMO_CACHE_FORMAT}-{spec.mode}-{reward}-{prior}-{residual_scale}-{action_repeat}"
    key += f"-{clf_id}"
    parts, sources = [], []
    for video in videos:
        sha = sha256_file(video)
        cached = cache_dir / f"{sha[:16]}-{key}.npz" if cache_dir is not None else None
        if cached is not None and cached.exists():
            with np.load(cached) as data:
                part = DemoTransitions(*(data[f] for f in DemoTransitions.fields()))
        else:
            try:
                part = demo_transitions(
                    video,
                    spec,
                    reward=reward,
                    prior=prior,
                    residual_scale=residual_scale,
                    action_repeat=action_repeat,
                    compile_cache=compile_cache,
                    classifier=classifier,
                )
            except LfdcError:
                continue
            if cached is not None:
                cached.parent.mkdir(parents=True, exist_ok=True)
                tmp = cached.with_suffix(".tmp.npz")
                np.savez(tmp, **{f: getattr(part, f) for f in DemoTransitions.fields()})
                tmp.replace(cached)
        parts.append(part)
        sources.append(DemoSource(video, sha, len(part)))
    return (DemoTransitions.concat(parts) if parts else None), sources


__all__ = [
    "DemoSource",
    "DemoTransitions",
    "demo_transitions",
    "load_demos",
    "recovered_wheels",
]
