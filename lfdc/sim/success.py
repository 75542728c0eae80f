"""Success checks as the paper's evaluation judges a trial, written once.

Pure functions over numpy arrays (table frame, SI units), so the executor's trial runner
and the naive-SAC baseline judge a rollout by exactly the same rules. Each returns a
:class:`Verdict` whose ``reason`` says what failed (or what held) and whose ``metrics``
carry the numbers behind it, for tables and JSON results.

The paper (Sec. V) counts a trial as a success when the robots "fulfil the task's
requirements": an intruder encircled by an even ring, a line held behind the leader, an
object within 5 cm of its goal or turned within 2 degrees, every object in the zone of its
colour.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdc.angles import wrap_angle

# The checks' default tolerances, shared with whatever must agree with them (the
# demonstrators' own success, the baseline's rewards).
RING_RADIUS_TOL_M = 0.03  # a robot's distance from the ring
RING_GAP_TOL_RAD = 0.35  # an angular gap's difference from 2 pi / N
LINE_TOL_M = 0.04  # a follower's distance from its slot
LINE_HOLD_S = 3.0  # how long the line must hold at the end
RING_HOLD_S = 1.0  # the ring must hold this long at the end, not one frame
# While the leader moves: the followers' mean slot error, from this long after it starts
# (the line forms from wherever the robots stood) until it stops.
FOLLOW_MEAN_TOL_M = LINE_TOL_M
FOLLOW_GRACE_S = 5.0
LEADER_MOVING_MPS = 0.005  # slower than this, the leader counts as stopped
OBJECT_AT_TOL_M = 0.05  # the paper's "within 5 cm of its goal"
TURN_TOL_RAD = math.radians(2)  # the paper's "+/- 2 degrees"


@dataclass(frozen=True)
class Verdict:
    """Whether a check passed, why, and the numbers it looked at."""

    success: bool
    reason: str
    metrics: dict[str, float] = field(default_factory=dict)


def _inside_hull(points: np.ndarray, q: np.ndarray) -> bool:
    """Whether ``q`` lies strictly inside the convex hull of ``points`` (N >= 3)."""
    if len(points) < 3:
        return False
    c = points.mean(axis=0)
    order = np.argsort(np.arctan2(points[:, 1] - c[1], points[:, 0] - c[0]))
    ring = points[order]
    # Points sorted by angle around their centroid form the hull when they are in convex
    # position (a ring); q is inside when it is left of every CCW edge.
    edges = np.roll(ring, -1, axis=0) - ring
    rel = q - ring
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    return bool(np.all(cross > 0.0))


def encircled(
    robot_xy: np.ndarray,
    target_xy: np.ndarray,
    radius_m: float,
    *,
    radius_tol_m: float = RING_RADIUS_TOL_M,
    gap_tol_rad: float = RING_GAP_TOL_RAD,
) -> Verdict:
    """Intruder attack: every robot on the ring, angular gaps even, the target inside.

    ``radius_tol_m`` bounds each robot's distance from the ring; ``gap_tol_rad`` bounds how
    far each angular gap between neighbours may differ from ``2 pi / N``.
    """
    p = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    c = np.asarray(target_xy, dtype=float).reshape(2)
    n = len(p)
    if n < 2:
        return Verdict(False, f"a ring needs at least 2 robots, got {n}", {"robots": float(n)})
    d = p - c
    r = np.hypot(d[:, 0], d[:, 1])
    radial = np.abs(r - radius_m)
    ang = np.sort(np.arctan2(d[:, 1], d[:, 0]))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2.0 * math.pi]))
    gap_err = np.abs(gaps - 2.0 * math.pi / n)
    metrics = {
        "robots": float(n),
        "max_radius_error_m": float(radial.max()),
        "max_gap_error_rad": float(gap_err.max()),
        "mean_radius_m": float(r.mean()),
    }
    if radial.max() > radius_tol_m:
        worst = int(np.argmax(radial))
        return Verdict(
            False,
            f"robot row {worst} is {r[worst]:.3f} m from the target, ring radius "
            f"{radius_m:.3f} ± {radius_tol_m:.3f} m",
            metrics,
        )
    if gap_err.max() > gap_tol_rad:
        return Verdict(
            False,
            f"uneven ring: an angular gap is off by {gap_err.max():.2f} rad "
            f"(tolerance {gap_tol_rad:.2f})",
            metrics,
        )
    inside = _inside_hull(p, c) if n >= 3 else True  # two robots: the gap check suffices
    metrics["target_inside"] = float(inside)
    if not inside:
        return Verdict(False, "the target is not inside the robots' convex hull", metrics)
    return Verdict(True, f"{n} robots encircle the target", metrics)


def ring_held(
    robot_xy_hist: np.ndarray,
    target_xy_hist: np.ndarray,
    radius_m: float,
    *,
    hold_s: float = RING_HOLD_S,
    dt_s: float,
    radius_tol_m: float = RING_RADIUS_TOL_M,
    gap_tol_rad: float = RING_GAP_TOL_RAD,
) -> Verdict:
    """:func:`encircled` on every sample of the last ``hold_s`` (T,N,2 robots, T,2 target):
    a ring that forms on the last frame only is not a ring."""
    robots = np.asarray(robot_xy_hist, dtype=float)
    target = np.asarray(target_xy_hist, dtype=float)
    window = max(1, round(hold_s / dt_s))
    if len(robots) < window:
        return Verdict(False, f"only {len(robots) * dt_s:.2f} s recorded, the ring must hold "
                       f"for {hold_s:.2f} s", {"recorded_s": len(robots) * dt_s})  # fmt: skip
    last = Verdict(False, "nothing judged")
    for k in range(len(robots) - window, len(robots)):
        last = encircled(
            robots[k], target[k], radius_m, radius_tol_m=radius_tol_m, gap_tol_rad=gap_tol_rad
        )
        if not last.success:
            ago = (len(robots) - 1 - k) * dt_s
            return Verdict(False, f"{last.reason} ({ago:.2f} s before the end; the ring must "
                           f"hold for {hold_s:.1f} s)", last.metrics)  # fmt: skip
    metrics = {**last.metrics, "hold_s": hold_s}
    return Verdict(True, f"{last.reason} for the last {hold_s:.1f} s", metrics)


def path_slots(
    leader_path_xy: np.ndarray, leader_pose: np.ndarray, n: int, spacing_m: float
) -> np.ndarray:
    """Slots (n,2) at arc lengths ``k * spacing_m`` back along the leader's path.

    Where the path runs out the line continues straight back along its oldest direction,
    or behind the leader's heading when the leader has not moved.
    """
    pose = np.asarray(leader_pose, dtype=float).reshape(3)
    pts = np.vstack([np.asarray(leader_path_xy, dtype=float).reshape(-1, 2), pose[:2]])
    back = pts[::-1]
    step = np.linalg.norm(np.diff(back, axis=0), axis=1)
    back = back[np.concatenate([[True], step > 1e-6])]
    want = spacing_m * np.arange(1, n + 1)
    if len(back) < 2:
        heading = np.array([math.cos(pose[2]), math.sin(pose[2])])
        return pose[:2] - want[:, None] * heading
    seg = np.diff(back, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    idx = np.clip(np.searchsorted(cum, want, side="right") - 1, 0, len(seg) - 1)
    t = (want - cum[idx]) / seg_len[idx]
    return back[idx] + t[:, None] * seg[idx]


def line_held(
    robot_xy_hist: np.ndarray,
    leader_pose_hist: np.ndarray,
    spacing_m: float,
    *,
    tol_m: float = LINE_TOL_M,
    hold_s: float = LINE_HOLD_S,
    dt_s: float,
) -> Verdict:
    """Leader follower: each robot within ``tol_m`` of its slot for the last ``hold_s``.

    Slot ``k`` is ``k * spacing_m`` back along the leader's recorded path (or behind its
    heading); robots are matched to slots once, at the last sample, by least total distance,
    and must keep that slot over the whole window.
    """
    robots = np.asarray(robot_xy_hist, dtype=float)
    leader = np.asarray(leader_pose_hist, dtype=float)
    if robots.ndim != 3 or leader.ndim != 2 or len(robots) != len(leader):
        raise ValueError("robot_xy_hist must be (T,N,2) and leader_pose_hist (T,3), same T")
    t_count, n = robots.shape[:2]
    window = max(1, round(hold_s / dt_s))
    if t_count < window:
        return Verdict(
            False,
            f"only {t_count * dt_s:.2f} s recorded, the line must hold for {hold_s:.2f} s",
            {"recorded_s": t_count * dt_s},
        )
    slots_end = path_slots(leader[:-1, :2], leader[-1], n, spacing_m)
    cost = np.linalg.norm(robots[-1][:, None, :] - slots_end[None, :, :], axis=2)
    from scipy.optimize import linear_sum_assignment  # scipy's import is slow: only here

    rows, cols = linear_sum_assignment(cost)
    slot_of = np.empty(n, dtype=int)
    slot_of[rows] = cols
    worst = np.zeros(n)
    for k in range(t_count - window, t_count):
        slots = path_slots(leader[:k, :2], leader[k], n, spacing_m)
        err = np.linalg.norm(robots[k] - slots[slot_of], axis=1)
        worst = np.maximum(worst, err)
    metrics = {"robots": float(n), "max_slot_error_m": float(worst.max()), "hold_s": hold_s}
    follow = _follow_error(robots, leader, slot_of, spacing_m, dt_s)
    if follow is not None:
        metrics["follow_mean_slot_error_m"] = follow
    if worst.max() > tol_m:
        bad = int(np.argmax(worst))
        return Verdict(
            False,
            f"robot row {bad} strayed {worst[bad]:.3f} m from slot {slot_of[bad] + 1} "
            f"(tolerance {tol_m:.3f} m) in the last {hold_s:.1f} s",
            metrics,
        )
    if follow is not None and follow > FOLLOW_MEAN_TOL_M:
        return Verdict(
            False,
            f"while the leader moved the mean slot error was {follow:.3f} m "
            f"(tolerance {FOLLOW_MEAN_TOL_M:.3f} m)",
            metrics,
        )
    return Verdict(True, f"{n} robots held the line for {hold_s:.1f} s", metrics)


def _follow_error(
    robots: np.ndarray, leader: np.ndarray, slot_of: np.ndarray, spacing_m: float, dt_s: float
) -> float | None:
    """Mean slot error over the samples the leader moves, from ``FOLLOW_GRACE_S`` after it
    first moves; None when it never moves that long."""
    speed = np.zeros(len(leader))
    speed[1:] = np.linalg.norm(np.diff(leader[:, :2], axis=0), axis=1) / dt_s
    moving = np.flatnonzero(speed > LEADER_MOVING_MPS)
    if not len(moving):
        return None
    first = moving[0] + round(FOLLOW_GRACE_S / dt_s)
    ks = [k for k in moving if k >= first]
    if not ks:
        return None
    n = robots.shape[1]
    errs = [
        np.linalg.norm(
            robots[k] - path_slots(leader[:k, :2], leader[k], n, spacing_m)[slot_of], axis=1
        ).mean()
        for k in ks
    ]
    return float(np.mean(errs))


def object_at(
    object_xy: np.ndarray, goal_xy: np.ndarray, *, tol_m: float = OBJECT_AT_TOL_M
) -> Verdict:
    """Object transport: the object's centre within ``tol_m`` of the goal."""
    d = float(np.linalg.norm(np.asarray(object_xy, float)[:2] - np.asarray(goal_xy, float)[:2]))
    metrics = {"distance_m": d}
    if d > tol_m:
        return Verdict(
            False, f"object is {d:.3f} m from its goal (tolerance {tol_m:.3f} m)", metrics
        )
    return Verdict(True, f"object within {d:.3f} m of its goal", metrics)


def object_turned(
    theta_start: float,
    theta_end: float,
    *,
    target_rad: float = math.pi,
    tol_rad: float = TURN_TOL_RAD,
) -> Verdict:
    """Object rotate: the object turned by ``target_rad`` (either way for a half turn)."""
    turned = float(wrap_angle(theta_end - theta_start))
    err = abs(float(wrap_angle(turned - target_rad)))
    if math.isclose(abs(float(wrap_angle(target_rad))), math.pi):
        err = min(err, abs(float(wrap_angle(turned + target_rad))))
    metrics = {"turned_rad": turned, "error_rad": err}
    if err > tol_rad:
        return Verdict(
            False,
            f"object turned {math.degrees(turned):.1f} deg, wanted {math.degrees(target_rad):.1f}"
            f" ± {math.degrees(tol_rad):.1f}",
            metrics,
        )
    return Verdict(True, f"object turned within {math.degrees(err):.1f} deg", metrics)


def all_sorted(
    object_xy: np.ndarray,
    object_colours: Sequence[str],
    zones: Sequence[tuple[str, Sequence[float], Sequence[float]]],
) -> Verdict:
    """Colour sorting: every object's centre inside a zone (centre, (w, h)) of its colour."""
    xy = np.asarray(object_xy, dtype=float).reshape(-1, 2)
    if len(xy) != len(object_colours):
        raise ValueError("object_xy and object_colours differ in length")
    wrong: list[str] = []
    for p, colour in zip(xy, object_colours, strict=True):
        ok = False
        for zc, centre, (w, h) in zones:
            if zc == colour and abs(p[0] - centre[0]) <= w / 2 and abs(p[1] - centre[1]) <= h / 2:
                ok = True
                break
        if not ok:
            wrong.append(colour)
    metrics = {"objects": float(len(xy)), "sorted": float(len(xy) - len(wrong))}
    if wrong:
        return Verdict(False, f"not in their zones: {', '.join(wrong)} object(s)", metrics)
    return Verdict(True, f"all {len(xy)} objects in the zone of their colour", metrics)


# --- glue for the trial runner ------------------------------------------------------------


@dataclass(frozen=True)
class Rollout:
    """What a trial recorded, sampled at the control rate (``dt_s``).

    ``robot_poses`` (T,N,3) for ``robot_ids``; ``object_poses`` (T,M,3) for ``object_ids``.
    ``zones`` are (colour, centre, (w, h)); ``object_colours`` follow ``object_ids``.
    """

    dt_s: float
    robot_ids: tuple[int, ...]
    robot_poses: np.ndarray
    object_ids: tuple[str, ...]
    object_poses: np.ndarray
    object_kinds: tuple[str, ...] = ()
    object_colours: tuple[str, ...] = ()
    zones: tuple[tuple[str, tuple[float, float], tuple[float, float]], ...] = ()


def object_index(rollout: Rollout, kind: str) -> int:
    """The column of the first object of ``kind`` in the rollout."""
    for j, k in enumerate(rollout.object_kinds):
        if k == kind:
            return j
    raise ValueError(f"the rollout has no object of kind '{kind}'")


def judged_robot_poses(rollout: Rollout, params: Mapping[str, Any]) -> np.ndarray:
    """(T, N, 3) poses of the robots a check covers: ``params["robot_rows"]``, else all."""
    rows = params.get("robot_rows")
    return rollout.robot_poses if rows is None else rollout.robot_poses[:, list(rows)]


__all__ = [
    "Rollout",
    "Verdict",
    "all_sorted",
    "encircled",
    "judged_robot_poses",
    "line_held",
    "object_at",
    "object_index",
    "object_turned",
    "path_slots",
]
