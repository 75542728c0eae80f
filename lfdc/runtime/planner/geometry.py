"""Plane geometry the planners share: footprints, obstacles, the table.

Everything is in the table frame (origin at the lower-left corner, x right, y up, metres,
headings CCW from +x). Objects are either discs or convex polygons given in their own body
frame; a pose ``(x, y, theta)`` places them on the table. Keeping this in one place lets the
ring, line, contact and path planners agree on what "clear of an obstacle" means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lfdc.geometry import convex_polygon_distance
from lfdc.robot import DEFAULT_ROBOT

# The robots' planning radius (lfdc.robot): what keeps their footprints apart.
ROBOT_RADIUS_M = DEFAULT_ROBOT.planning_radius_m
DEFAULT_TABLE_SIZE_M = (0.80, 0.60)


def rotation(theta: float) -> np.ndarray:
    """2x2 rotation matrix for ``theta`` radians CCW."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Disc:
    """A round footprint (a cylinder seen from above)."""

    radius_m: float

    @property
    def bounding_radius_m(self) -> float:
        return self.radius_m


@dataclass(frozen=True)
class Polygon:
    """A convex footprint, vertices counter-clockwise in the body frame (metres)."""

    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise ValueError("a polygon needs at least 3 (x, y) vertices")
        edges = np.roll(v, -1, axis=0) - v
        nxt = np.roll(edges, -1, axis=0)
        cross = edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0]
        if np.any(cross <= 0.0):
            raise ValueError("polygon vertices must be convex and counter-clockwise")

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.vertices, dtype=float)

    @property
    def bounding_radius_m(self) -> float:
        return float(np.max(np.linalg.norm(self.array, axis=1)))


Footprint = Disc | Polygon


def box(width_m: float, height_m: float) -> Polygon:
    """A rectangle centred on its body origin, ``width_m`` along body x."""
    w, h = width_m / 2.0, height_m / 2.0
    return Polygon(((-w, -h), (w, -h), (w, h), (-w, h)))


def triangle(side_m: float) -> Polygon:
    """An equilateral triangle centred on its centroid, one vertex along body +x."""
    r = side_m / math.sqrt(3.0)
    angles = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
    return Polygon(tuple((r * math.cos(a), r * math.sin(a)) for a in angles))


@dataclass(frozen=True)
class Obstacle:
    """Something on the table a robot must not touch: a footprint at a pose."""

    pose: tuple[float, float, float]
    footprint: Footprint
    name: str = ""

    @property
    def center(self) -> np.ndarray:
        return np.array(self.pose[:2], dtype=float)

    def world_vertices(self, inflate_m: float = 0.0) -> np.ndarray:
        """Convex polygon (K,2) covering the footprint grown by ``inflate_m``.

        Discs become a circumscribed 16-gon; polygon edges are pushed out by ``inflate_m``
        (square corners: a superset of the exact Minkowski sum, so it stays conservative).
        """
        if isinstance(self.footprint, Disc):
            k = 16
            r = (self.footprint.radius_m + inflate_m) / math.cos(math.pi / k)
            a = np.arange(k) * 2.0 * math.pi / k + math.pi / k
            local = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        else:
            local = inflate_polygon(self.footprint.array, inflate_m)
        return local @ rotation(self.pose[2]).T + self.center


def inflate_polygon(vertices: np.ndarray, offset_m: float) -> np.ndarray:
    """Offset a CCW convex polygon outwards by moving each edge ``offset_m`` along its normal."""
    if offset_m == 0.0:
        return np.array(vertices, dtype=float)
    v = np.asarray(vertices, dtype=float)
    edges = np.roll(v, -1, axis=0) - v
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    out = []
    for i in range(len(v)):
        # Vertex i joins edge i-1 and edge i: intersect the two shifted edge lines.
        n0, n1 = normals[i - 1], normals[i]
        bisector = n0 + n1
        scale = offset_m / max(float(np.dot(bisector, n1)), 1e-9)
        out.append(v[i] + bisector * scale)
    return np.array(out)


def points_in_table(
    points: np.ndarray, table_size: tuple[float, float], margin_m: float
) -> np.ndarray:
    """Boolean mask of ``points`` (..., 2) at least ``margin_m`` inside the table edges."""
    p = np.asarray(points, dtype=float)
    w, h = table_size
    return (
        (p[..., 0] >= margin_m)
        & (p[..., 0] <= w - margin_m)
        & (p[..., 1] >= margin_m)
        & (p[..., 1] <= h - margin_m)
    )


def point_polygon_distance(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Signed distance from ``points`` (M,2) to a convex polygon (K,2): negative inside."""
    return convex_polygon_distance(np.atleast_2d(points), vertices)


def obstacle_distance(points: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Signed distance from ``points`` (M,2) to the obstacle's true footprint."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if isinstance(obstacle.footprint, Disc):
        return np.linalg.norm(p - obstacle.center, axis=1) - obstacle.footprint.radius_m
    return point_polygon_distance(p, obstacle.world_vertices())


def footprint_for(shape: str, size_m: float) -> Footprint:
    """The footprint of a scene object: a ``size_m`` square box, a cylinder of diameter
    ``size_m``, or an equilateral triangle of side ``size_m`` (vertex along body +x), as the
    simulator builds them."""
    if shape == "box":
        return box(size_m, size_m)
    if shape == "cylinder":
        return Disc(size_m / 2.0)
    if shape == "triangle":
        return triangle(size_m)
    raise ValueError(f"unknown shape '{shape}' (expected box, cylinder or triangle)")
