"""Polygons drawn with exact pixel coverage, as a camera's pixels integrate light.

The simulator's overhead camera (recorded demos and scripted test footage alike) fills
shapes through here. OpenCV's ``LINE_AA`` fill widens a polygon by ~0.65 px a side,
so every object would film about 1.7 mm larger than it is and the compiler's sizes and
contact gaps would be judged against footage that does not match its ground truth.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

SUPERSAMPLE = 8  # sub-pixels per pixel side: coverage to 1/64 of a pixel
_SHIFT = 4  # fractional bits of cv2.fillPoly's fixed-point vertices


def fill_polygon(img: np.ndarray, pts_px: np.ndarray, colour: tuple[float, ...]) -> None:
    """Blend ``colour`` into ``img`` by the fraction of each pixel the polygon covers.

    ``pts_px`` are (K, 2) vertices in OpenCV's pixel-centre coordinates (pixel ``i`` spans
    ``i - 0.5 .. i + 0.5``). Coverage is an 8x supersampled mask averaged down.
    """
    pts = np.asarray(pts_px, dtype=np.float64).reshape(-1, 2)
    h, w = img.shape[:2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    x0, y0 = max(math.floor(lo[0]) - 1, 0), max(math.floor(lo[1]) - 1, 0)
    x1, y1 = min(math.ceil(hi[0]) + 2, w), min(math.ceil(hi[1]) + 2, h)
    if x1 <= x0 or y1 <= y0:
        return
    k = SUPERSAMPLE
    # Sub-pixel j of pixel i has its centre at i - 0.5 + (j + 0.5) / k. cv2.fillPoly also
    # fills sub-pixels the edge only grazes: half a sub-pixel, taken back by an inset.
    sub = _inset((pts - (x0, y0) + 0.5) * k - 0.5, 0.5)
    mask = np.zeros(((y1 - y0) * k, (x1 - x0) * k), np.uint8)
    cv2.fillPoly(mask, [np.round(sub * (1 << _SHIFT)).astype(np.int32)], 255, shift=_SHIFT)
    cover = cv2.resize(mask, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    alpha = cover.astype(np.float32) * (1.0 / 255.0)
    if img.ndim == 3:
        alpha = alpha[..., None]
    region = img[y0:y1, x0:x1]
    blend = region * (1.0 - alpha) + np.asarray(colour, np.float32) * alpha
    region[:] = blend + 0.5 if np.issubdtype(img.dtype, np.integer) else blend  # rounded


def _inset(pts: np.ndarray, d: float) -> np.ndarray:
    """A convex polygon with every edge moved ``d`` inwards (either winding)."""
    k = len(pts)
    nxt = np.arange(1, k + 1) % k  # np.roll by -1 and +1, without its per-call overhead
    prv = np.arange(-1, k - 1) % k
    edges = pts[nxt] - pts
    lengths = np.maximum(np.hypot(edges[:, 0], edges[:, 1]), 1e-12)
    twice_area = float(np.sum(pts[:, 0] * pts[nxt, 1] - pts[nxt, 0] * pts[:, 1]))
    outward = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / lengths[:, None]
    if twice_area < 0:
        outward = -outward
    before = outward[prv]  # the edge ending at each vertex
    dots = np.sum(before * outward, axis=1, keepdims=True)
    return pts - d * (before + outward) / np.maximum(1.0 + dots, 1e-6)
