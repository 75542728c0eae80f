"""Waiting robots keep out of the way of robots working on an object.

Robots that take turns (colour sorting: each pushes its own objects, one turn after
another) spend most of a trial waiting where their last turn left them, and that is often
right beside the next object's contact spot or across its lane to the zone. Path planning
goes round a waiting robot, but it cannot reach a spot the waiting robot stands on, and the
right of way only stops robots. So every control tick a waiting robot closer than
``KEEP_CLEAR_M`` to a working robot, its target, its planned path or the pushed object's
lane drives away from them (the nearest weighing most; backwards if that is quicker),
sliding along the table's edge rather than into it; the demonstrator's partner does the
same.
"""

from __future__ import annotations

import math

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.skills_lib.drive import DriveLimits, wheel_speeds

KEEP_CLEAR_M = 0.10  # centre distance: a robot turning on the spot sweeps 2.8 cm, plus room
STEP_SPEED_MPS = 0.06
TURN_GAIN = 4.0  # rad/s per radian of heading error
EDGE_MARGIN_M = 0.035  # a robot's centre stays this far inside the table
LANE_STEP_M = 0.02  # the lane and the paths are sampled this finely


def lane_points(a: np.ndarray, b: np.ndarray, step_m: float = LANE_STEP_M) -> np.ndarray:
    """Points from ``a`` to ``b`` (both included), at most ``step_m`` apart."""
    a, b = np.asarray(a, dtype=float)[:2], np.asarray(b, dtype=float)[:2]
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step_m))
    return a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)


def keep_clear(
    poses: np.ndarray,
    waiting: np.ndarray,
    busy_points: np.ndarray,
    table_size_m: tuple[float, float],
    limits: DriveLimits,
) -> np.ndarray:
    """(N, 2) wheel speeds: away from ``busy_points`` (M, 2) for the ``waiting`` robots that
    are too close to one, zero for every other robot."""
    poses = np.asarray(poses, dtype=float)
    wheels = np.zeros((len(poses), 2))
    points = np.asarray(busy_points, dtype=float).reshape(-1, 2)
    if not len(points):
        return wheels
    w, h = table_size_m
    lo, hi = np.array([EDGE_MARGIN_M, EDGE_MARGIN_M]), np.array([w, h]) - EDGE_MARGIN_M
    for i in np.flatnonzero(waiting):
        rel = poses[i, :2] - points
        dist = np.linalg.norm(rel, axis=1)
        near = dist < KEEP_CLEAR_M
        if not near.any():
            continue
        # Away from all of them at once, the nearest weighing most: away from the nearest
        # alone dithers between a path on one side and a target on the other.
        push = (rel[near] / np.maximum(dist[near], 1e-6)[:, None] ** 2).sum(axis=0)
        size = float(np.linalg.norm(push))
        away = push / size if size > 1e-9 else np.array([1.0, 0.0])
        # Slide along an edge the robot is pressed against instead of driving into it.
        at_edge = ((poses[i, :2] <= lo) & (away < 0)) | ((poses[i, :2] >= hi) & (away > 0))
        away = np.where(at_edge, 0.0, away)
        if float(np.linalg.norm(away)) < 1e-6:
            continue
        err = wrap_angle(math.atan2(away[1], away[0]) - float(poses[i, 2]))
        sign = 1.0
        if abs(err) > math.pi / 2:  # its back is nearer the way out: reverse
            err, sign = wrap_angle(err + math.pi), -1.0
        v = sign * STEP_SPEED_MPS * math.cos(err) ** 2
        wheels[i] = wheel_speeds(np.array(v), np.array(TURN_GAIN * err), limits)
    return wheels


__all__ = ["KEEP_CLEAR_M", "keep_clear", "lane_points"]
