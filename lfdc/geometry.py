"""Plane geometry shared by the compiler (contact gaps) and the runtime (planning)."""

from __future__ import annotations

import numpy as np


def convex_polygon_distance(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Signed distance from points to convex polygons: negative inside, either winding.

    ``points`` (..., 2) and ``vertices`` (..., K, 2) broadcast against each other: M points
    and one polygon (K, 2), or one point and one polygon per frame ((T, 2) and (T, K, 2)).
    """
    p = np.asarray(points, dtype=float)[..., None, :]
    a = np.asarray(vertices, dtype=float)
    ab = np.roll(a, -1, axis=-2) - a
    ap = p - a
    t = np.clip(np.sum(ap * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-12), 0.0, 1.0)
    dist = np.min(np.linalg.norm(ap - t[..., None] * ab, axis=-1), axis=-1)
    cross = ab[..., 0] * ap[..., 1] - ab[..., 1] * ap[..., 0]
    inside = np.all(cross >= 0.0, axis=-1) | np.all(cross <= 0.0, axis=-1)
    return np.where(inside, -dist, dist)


def convex_polygon_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Edge-to-edge gap between convex polygons ``a`` (..., K, 2) and ``b`` (..., L, 2),
    0 where they overlap: the nearest vertex of either to the other."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a_to_b = convex_polygon_distance(a, b[..., None, :, :]).min(axis=-1)
    b_to_a = convex_polygon_distance(b, a[..., None, :, :]).min(axis=-1)
    return np.maximum(np.minimum(a_to_b, b_to_a), 0.0)
