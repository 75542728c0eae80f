"""Debounce and hysteresis: jitter makes no interactions."""

from __future__ import annotations

import numpy as np

from lfdc.compiler.keypoints import _changes
from lfdc.compiler.signals import debounce, hysteresis, point_polygon_gap


def test_hysteresis_ignores_jitter_around_one_threshold() -> None:
    rng = np.random.default_rng(0)
    gap = np.concatenate(
        [np.linspace(0.05, 0.004, 50), np.full(50, 0.006), np.linspace(0.006, 0.05, 50)]
    )
    noisy = gap + rng.normal(0, 0.0015, gap.shape)
    contact = hysteresis(noisy, 0.006, 0.012)
    assert len(_changes(contact)) == 2  # one begin, one end


def test_debounce_removes_short_runs_only() -> None:
    mask = np.array([0] * 10 + [1] * 2 + [0] * 10 + [1] * 20 + [0] * 1 + [1] * 10, dtype=bool)
    out = debounce(mask, 4)
    assert not out[10:12].any()  # a 2-frame blip is gone
    assert out[22:52].all()  # a 1-frame dropout inside a long contact is bridged
    assert len(_changes(out)) == 1


def test_polygon_gap_is_zero_inside_and_euclidean_outside() -> None:
    square = np.array([[[1, 1], [-1, 1], [-1, -1], [1, -1]]], dtype=float).repeat(3, axis=0)
    px, py = np.array([0.0, 2.0, 2.0]), np.array([0.0, 0.0, 2.0])
    np.testing.assert_allclose(point_polygon_gap(px, py, square), [0.0, 1.0, np.sqrt(2)])
