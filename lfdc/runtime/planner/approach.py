"""Collision-free approach paths: a few waypoints around the objects a robot must not bump.

A robot going to the far side of a box it will push must not nudge the box on the way.
Every obstacle is grown by the robot radius plus a clearance into a convex polygon, and the
shortest path from start to goal runs through the visibility graph of those polygons'
corners (shortest paths among polygons bend only at their corners). For the handful of
objects on a table the graph has tens of nodes, and the segment tests are vectorised with
numpy, so a plan costs about a millisecond. The differential-drive robot follows the
polyline with the approach skill (turn in place at each corner, then drive).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.sparse.csgraph import dijkstra

from lfdc.errors import PlanError
from lfdc.runtime.planner.feasibility import where
from lfdc.runtime.planner.geometry import (
    DEFAULT_TABLE_SIZE_M,
    ROBOT_RADIUS_M,
    Obstacle,
    obstacle_distance,
    point_polygon_distance,
    points_in_table,
)

# Graph nodes sit this far outside the inflated polygons, so a path may run along an
# inflated edge without counting as a hit.
_NODE_OFFSET_M = 1e-3


def segments_hit_polygon(a: np.ndarray, b: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """For segments ``a[s]``-``b[s]`` (S,2), whether each enters a CCW convex polygon.

    Vectorised Cyrus-Beck clipping; touching the boundary is not a hit.
    """
    v = np.asarray(vertices, dtype=float)
    e = np.roll(v, -1, axis=0) - v  # (K,2)
    d = b - a  # (S,2)
    rel = a[:, None, :] - v[None, :, :]  # (S,K,2)
    num = e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]
    den = e[None, :, 0] * d[:, None, 1] - e[None, :, 1] * d[:, None, 0]
    parallel = np.abs(den) < 1e-15
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(parallel, 0.0, -num / np.where(parallel, 1.0, den))
    # Parallel edges bound nothing (a tiny signed den must not count as either side).
    t0 = np.max(np.where((den > 0) & ~parallel, t, -np.inf), axis=1, initial=0.0)
    t1 = np.min(np.where((den < 0) & ~parallel, t, np.inf), axis=1, initial=1.0)
    outside_parallel = np.any(parallel & (num <= 1e-12), axis=1)
    return (t1 - t0 > 1e-9) & ~outside_parallel


def plan_approach_path(
    start_pose: np.ndarray,
    goal_xy: np.ndarray,
    obstacles: Sequence[Obstacle],
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE_M,
    *,
    robot_radius_m: float = ROBOT_RADIUS_M,
    clearance_m: float = 0.005,
    segment_id: str = "",
) -> np.ndarray:
    """Waypoints (K,2) from the start to ``goal_xy`` (the last row), clear of ``obstacles``.

    ``start_pose`` is (x, y, theta) or (x, y). A start already inside an obstacle's grown
    outline (a robot that has just detached) may leave it; its first leg only has to keep
    half its current distance from that obstacle. Raises :class:`PlanError` naming ``segment_id`` when the goal is
    inside an obstacle's clearance or off the table, or no path exists.
    """
    prefix = where(segment_id)
    start = np.asarray(start_pose, dtype=float).reshape(-1)[:2]
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    inflate = robot_radius_m + clearance_m
    if not points_in_table(goal, table_size, robot_radius_m - 1e-9):
        raise PlanError(
            f"{prefix}approach goal ({goal[0]:.3f}, {goal[1]:.3f}) is not a robot radius "
            f"inside the {table_size[0]:.2f} x {table_size[1]:.2f} m table"
        )
    polygons = [o.world_vertices(inflate) for o in obstacles]
    for k, poly in enumerate(polygons):
        if point_polygon_distance(goal, poly)[0] < -1e-9:
            name = obstacles[k].name or f"obstacle {k}"
            raise PlanError(
                f"{prefix}approach goal ({goal[0]:.3f}, {goal[1]:.3f}) is within "
                f"{inflate:.3f} m of {name}: the robot would touch it there"
            )
    # A start inside an obstacle's grown outline (a robot that has just detached) may
    # leave it, but its first leg must not get closer to the object than the start is:
    # that leg is checked against the outline grown by half the start's distance instead.
    first_leg: list[np.ndarray | None] = list(polygons)
    for k, obstacle in enumerate(obstacles):
        if point_polygon_distance(start, polygons[k])[0] < 0.0:
            gap = float(obstacle_distance(start, obstacle)[0])
            near = obstacle.world_vertices(max(0.5 * gap, 0.0))
            first_leg[k] = near
            if gap <= 0.0 or point_polygon_distance(start, near)[0] < 0.0:
                first_leg[k] = None  # already touching it: nothing sensible to keep clear of

    def clear(a: np.ndarray, b: np.ndarray, from_start: np.ndarray) -> np.ndarray:
        ok = np.ones(len(a), dtype=bool)
        for poly, near in zip(polygons, first_leg, strict=True):
            hit = segments_hit_polygon(a, b, poly)
            if near is not poly:
                near_hit = (
                    np.zeros(len(a), dtype=bool)
                    if near is None
                    else segments_hit_polygon(a, b, near)
                )
                hit = np.where(from_start, near_hit, hit)
            ok &= ~hit
        return ok

    if clear(start[None], goal[None], np.array([True]))[0]:
        return goal[None].copy()
    corners = [o.world_vertices(inflate + _NODE_OFFSET_M) for o in obstacles]
    nodes = np.vstack([start, goal, *corners]) if corners else np.vstack([start, goal])
    usable = points_in_table(nodes, table_size, robot_radius_m)
    usable[:2] = True
    for poly in polygons:
        usable[2:] &= point_polygon_distance(nodes[2:], poly) >= 0.0
    nodes = nodes[usable]
    n = len(nodes)
    i, j = np.triu_indices(n, k=1)
    ok = clear(nodes[i], nodes[j], i == 0)
    weights = np.zeros((n, n))
    lengths = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    weights[i[ok], j[ok]] = np.maximum(lengths[ok], 1e-12)
    weights = weights + weights.T
    dist, pred = dijkstra(weights, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        raise PlanError(
            f"{prefix}no collision-free path from ({start[0]:.3f}, {start[1]:.3f}) to "
            f"({goal[0]:.3f}, {goal[1]:.3f}) with {inflate:.3f} m clearance from obstacles"
        )
    path = [1]
    while path[-1] != 0:
        path.append(int(pred[path[-1]]))
    return nodes[path[::-1][1:]]


def path_length_m(start_xy: np.ndarray, waypoints: np.ndarray) -> float:
    """Length of the polyline from ``start_xy`` through ``waypoints``."""
    pts = np.vstack([np.asarray(start_xy, dtype=float).reshape(-1)[:2], waypoints])
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
