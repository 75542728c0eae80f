"""The object tracker's assignment equals scipy's Hungarian method, ties included."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from lfdc.compiler.vision.tracker import _BIG, assign


@pytest.mark.parametrize("shape", [(1, 1), (1, 2), (1, 5), (3, 1), (6, 1), (2, 2), (3, 5), (4, 2)])
def test_assign_is_linear_sum_assignment(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(shape[0] * 10 + shape[1])
    for _ in range(200):
        cost = rng.uniform(0.0, 0.3, shape)
        cost[rng.random(shape) < 0.4] = _BIG  # detections of another colour
        if rng.random() < 0.2:
            cost.flat[rng.integers(cost.size)] = cost.flat[0]  # an exact tie
        ours, theirs = assign(cost), linear_sum_assignment(cost)
        for a, b in zip(ours, theirs, strict=True):
            assert a.dtype == b.dtype and a.tolist() == b.tolist(), cost
