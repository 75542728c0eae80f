"""Rendered examples for the goal classifier: a demo's table re-drawn with the object moved.

A demo shows the goal reached only one way; the hard cases (the box 3 cm short of the zone,
pushed past it, turned 170 degrees) it barely shows at all. So the scene the compiler saw
(box size, colour and shape from its track, the zone, the robots' tracked poses) is rebuilt
and drawn by the simulator's own camera, effects on, with the object and the robots around
it moved together by one rigid transform, so the pushers stay where pushing puts them.
Labels come from the goal's own tolerance with a margin either side; poses in the margin
are never drawn. These are also the frames the SAC reward sees: the env renders the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from lfdc.angles import wrap_angle
from lfdc.robot import DEFAULT_ROBOT
from lfdc.sim.camera import OverheadCamera
from lfdc.sim.placement import COLOURS, default_camera
from lfdc.sim.scene import ObjectSpec, TableSpec, ZoneSpec
from lfdc.sim.world import WorldState
from lfdc.skills_lib.learned.goal_demo import GoalDemo
from lfdc.skills_lib.learned.goal_view import GoalView

# Rendered positives lie within this fraction of the goal's tolerances, negatives beyond
# NEGATIVE_FRACTION of them: the band between is where a frame's label is a matter of mm.
POSITIVE_FRACTION = 0.75
NEGATIVE_FRACTION = 1.3
# Hard negatives are drawn this far past the negative edge at most (m, rad): close misses.
HARD_REACH_M = 0.08
HARD_REACH_RAD = math.radians(25.0)
# Frames before the end keypoint within this time supply the pushers' poses of a push
# about to end (the rest come from after it).
NEAR_WINDOW_S = 3.0
# JPEG quality range standing in for the demo videos' mp4v compression; this fraction of the
# rendered frames is compressed, the rest stay raw like the frames the SAC reward reads.
JPEG_QUALITY = (55, 95)
JPEG_FRACTION = 0.5
# Rendered examples drawn with other palette colours for the object and zone: fifty demos
# show only fifty colour pairs, and the env's scenes draw new ones.
RECOLOUR_FRACTION = 0.5


@dataclass(frozen=True)
class RenderedSet:
    """Rendered crops of one demo with their labels and what kind of example each is."""

    crops: np.ndarray  # (N, S, S, 3) uint8
    labels: np.ndarray  # (N,) int64, 1 = goal reached
    kinds: list[str]


def _scene_parts(demo: GoalDemo) -> tuple[TableSpec, ObjectSpec, tuple[ZoneSpec, ...]]:
    """Table, object and zone as the compiler measured them."""
    o = demo.object_track
    table = TableSpec(width_m=demo.table_size_m[0], height_m=demo.table_size_m[1])
    obj = ObjectSpec(
        id="object",
        shape=o.shape if o.shape in ("box", "cylinder", "triangle") else "box",  # type: ignore[arg-type]
        colour=o.colour,  # type: ignore[arg-type]
        size_m=float(o.size_m[0]),
        x=0.0,
        y=0.0,
        marked=demo.marked,
    )
    zones: tuple[ZoneSpec, ...] = ()
    if demo.zone_track is not None:
        z = demo.zone_track
        zones = (
            ZoneSpec(
                id="zone",
                colour=z.colour,  # type: ignore[arg-type]
                x=float(z.x[0]),
                y=float(z.y[0]),
                width_m=float(z.size_m[0]),
                height_m=float(z.size_m[1]),
            ),
        )
    return table, obj, zones


def _recoloured(
    parts: tuple[TableSpec, ObjectSpec, tuple[ZoneSpec, ...]], rng: np.random.Generator
) -> tuple[TableSpec, ObjectSpec, tuple[ZoneSpec, ...]]:
    """The same scene with the object and zone in random palette colours."""
    table, obj, zones = parts
    obj = obj.model_copy(update={"colour": str(rng.choice(COLOURS))})
    zones = tuple(z.model_copy(update={"colour": str(rng.choice(COLOURS))}) for z in zones)
    return table, obj, zones


def _robots_at(demo: GoalDemo, frame: int) -> tuple[tuple[int, ...], np.ndarray]:
    """The robots tracked in ``frame``: their ids and (K, 3) poses."""
    ids, poses = [], []
    for r in demo.tracks.robots:
        p = np.array([r.x[frame], r.y[frame], r.theta[frame]])
        if np.all(np.isfinite(p)):
            ids.append(r.robot_id)
            poses.append(p)
    return tuple(ids), np.array(poses).reshape(-1, 3)


def _target_pose(demo: GoalDemo, kind: str, rng: np.random.Generator) -> np.ndarray:
    """Where ``kind`` puts the object: (x, y, theta) in table metres and radians."""
    gx, gy = demo.goal_xy
    tol = demo.position_tolerance_m
    end = demo.object_pose(min(demo.end_frame + 1, demo.frame_count - 1))
    heading = float(end[2]) if math.isfinite(end[2]) else 0.0
    if demo.goal_theta is not None:  # rotate: the place stays, the heading is the question
        rot_tol = demo.rotation_tolerance_rad
        x, y = gx + rng.normal(0, 0.002), gy + rng.normal(0, 0.002)
        if kind == "positive":
            return np.array(
                [x, y, demo.goal_theta + rng.uniform(-1, 1) * POSITIVE_FRACTION * rot_tol]
            )
        lo = NEGATIVE_FRACTION * rot_tol
        off = rng.uniform(lo, lo + HARD_REACH_RAD) if kind == "turned" else rng.uniform(lo, math.pi)
        return np.array([x, y, demo.goal_theta + rng.choice([-1.0, 1.0]) * off])
    start = demo.object_pose(demo.start_frame)
    push = np.array([gx - start[0], gy - start[1]])
    push = push / (np.linalg.norm(push) or 1.0)
    jitter = rng.uniform(-0.15, 0.15)  # some heading change, as a push gives
    if kind == "positive":
        r = POSITIVE_FRACTION * tol * math.sqrt(rng.uniform())
        a = rng.uniform(-math.pi, math.pi)
        return np.array([gx + r * math.cos(a), gy + r * math.sin(a), heading + jitter])
    d = rng.uniform(NEGATIVE_FRACTION * tol, NEGATIVE_FRACTION * tol + HARD_REACH_M)
    if kind == "short":
        direction = -push
    elif kind == "past":
        direction = push
    else:  # away: any direction
        a = rng.uniform(-math.pi, math.pi)
        direction = np.array([math.cos(a), math.sin(a)])
    lateral = np.array([-direction[1], direction[0]]) * rng.normal(0, 0.3 * tol)
    x, y = np.array([gx, gy]) + d * direction + lateral
    return np.array([x, y, heading + jitter])


def _label_of(demo: GoalDemo, pose: np.ndarray) -> int | None:
    """1 inside the positive band, 0 beyond the negative edge, None in the margin between."""
    if demo.meets_goal(pose, POSITIVE_FRACTION):
        return 1
    gx, gy = demo.goal_xy
    far = math.hypot(pose[0] - gx, pose[1] - gy) >= NEGATIVE_FRACTION * demo.position_tolerance_m
    if demo.goal_theta is not None:
        turn = abs(float(wrap_angle(float(pose[2]) - demo.goal_theta)))
        far = far or turn >= NEGATIVE_FRACTION * demo.rotation_tolerance_rad
    return 0 if far else None


def _state(
    demo: GoalDemo,
    parts: tuple[TableSpec, ObjectSpec, tuple[ZoneSpec, ...]],
    frame: int,
    target: np.ndarray,
) -> WorldState:
    """The tracked world of ``frame`` with the object at ``target``; the robots move along."""
    _, obj, zones = parts
    now = demo.object_pose(frame)
    if not np.all(np.isfinite(now)):
        now = demo.object_pose(demo.end_frame)
    dth = float(target[2] - now[2])
    co, si = math.cos(dth), math.sin(dth)
    ids, robots = _robots_at(demo, frame)
    if len(ids):
        rel = robots[:, :2] - now[:2]
        robots = np.column_stack(
            [
                target[0] + co * rel[:, 0] - si * rel[:, 1],
                target[1] + si * rel[:, 0] + co * rel[:, 1],
                robots[:, 2] + dth,
            ]
        )
    return WorldState(
        time_s=frame / demo.tracks.fps,
        robot_ids=ids,
        robot_poses=robots,
        robot_sizes_m=(DEFAULT_ROBOT.size_m,) * len(ids),
        marker_sides_m=(DEFAULT_ROBOT.marker_side_m,) * len(ids),
        objects=(obj,),
        object_poses=np.array([target]),
        object_visible=(True,),
        zones=zones,
    )


def _compressed(frame: np.ndarray, quality: int) -> np.ndarray:
    """The frame after a JPEG round trip at ``quality``."""
    ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        return frame
    out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return frame if out is None else out


def _source_frames(demo: GoalDemo) -> np.ndarray:
    """Frames whose robot poses the rendered examples borrow: a push ending, and after."""
    near = max(demo.start_frame, demo.end_frame - int(NEAR_WINDOW_S * demo.tracks.fps))
    return np.arange(near, demo.frame_count)


def render_examples(
    demo: GoalDemo, view_half_extent_m: float, size_px: int, count: int, seed: int
) -> RenderedSet:
    """``count`` rendered crops of ``demo``: half goal reached, half hard and easy misses."""
    rng = np.random.default_rng(seed)
    parts = _scene_parts(demo)
    cam = OverheadCamera(default_camera(int(rng.integers(1 << 31))).model_copy(), parts[0])
    view = GoalView(demo.view_centre_xy, demo.view_heading_rad, view_half_extent_m, size_px)
    h = cam.homography_table_to_pixel
    negatives = (
        ("turned", "turned", "away") if demo.goal_theta is not None else ("short", "past", "away")
    )
    frames = _source_frames(demo)
    crops: list[np.ndarray] = []
    labels: list[int] = []
    kinds: list[str] = []
    tries = 0
    while len(crops) < count and tries < 20 * count:
        tries += 1
        kind = "positive" if len(crops) % 2 == 0 else str(rng.choice(negatives))
        target = _target_pose(demo, kind, rng)
        label = _label_of(demo, target)
        if label is None or label != (kind == "positive"):
            continue
        drawn = parts
        if rng.uniform() < RECOLOUR_FRACTION:
            drawn = _recoloured(parts, rng)
        frame = cam.render(_state(demo, drawn, int(rng.choice(frames)), target))
        if rng.uniform() < JPEG_FRACTION:
            frame = _compressed(frame, int(rng.integers(*JPEG_QUALITY)))
        crops.append(view.crop(frame, h))
        labels.append(label)
        kinds.append(kind)
    shape = (0, size_px, size_px, 3)
    return RenderedSet(
        np.array(crops, dtype=np.uint8).reshape(-1, *shape[1:]), np.array(labels, np.int64), kinds
    )
