"""Exact-coverage polygon fills: footage must show shapes at their true size."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.raster import fill_polygon


def _square(cx: float, cy: float, side: float, angle: float) -> np.ndarray:
    h = side / 2
    local = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    c, s = math.cos(angle), math.sin(angle)
    return local @ np.array([[c, s], [-s, c]]) + (cx, cy)


@pytest.mark.parametrize(("side", "angle"), [(20.0, 0.0), (20.0, 0.3), (7.7, 1.1), (41.3, 0.7)])
def test_coverage_sums_to_the_polygon_area(side: float, angle: float) -> None:
    img = np.zeros((80, 80), np.float32)
    fill_polygon(img, _square(40.3, 39.6, side, angle), (1.0,))
    # LINE_AA would give ~1.3 px too much.
    assert math.sqrt(img.sum()) == pytest.approx(side, abs=0.06)
    assert img.max() <= 1.0 and img.min() >= 0.0


def test_edge_pixels_blend_by_the_fraction_covered() -> None:
    img = np.full((10, 10, 3), 100, np.uint8)
    # Left edge at x = 2.0: pixel 2 (spanning 1.5..2.5) is half covered.
    fill_polygon(img, np.array([[2.0, -5.0], [20.0, -5.0], [20.0, 20.0], [2.0, 20.0]]), (200, 0, 0))
    assert img[5, 1].tolist() == [100, 100, 100]
    assert img[5, 2].tolist() == [150, 50, 50]
    assert img[5, 3].tolist() == [200, 0, 0]


def test_winding_does_not_matter() -> None:
    a, b = np.zeros((40, 40), np.float32), np.zeros((40, 40), np.float32)
    pts = _square(20.2, 19.7, 13.0, 0.4)
    fill_polygon(a, pts, (1.0,))
    fill_polygon(b, pts[::-1], (1.0,))
    assert np.array_equal(a, b)


def test_outside_the_image_draws_nothing() -> None:
    img = np.zeros((10, 10, 3), np.uint8)
    fill_polygon(img, _square(-20.0, -20.0, 5.0, 0.0), (255, 255, 255))
    assert not img.any()
