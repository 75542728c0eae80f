"""Approach paths around random obstacles never cut through a grown outline."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdc.errors import PlanError
from lfdc.runtime.planner import ROBOT_RADIUS_M, Obstacle, footprint_for, plan_approach_path
from lfdc.runtime.planner.geometry import obstacle_distance, point_polygon_distance

TABLE = (0.80, 0.60)
CLEARANCE = 0.005

obstacle = st.builds(
    lambda shape, size, x, y, theta: Obstacle((x, y, theta), footprint_for(shape, size)),
    st.sampled_from(["box", "cylinder", "triangle"]),
    st.floats(0.03, 0.1),
    st.floats(0.15, 0.65),
    st.floats(0.15, 0.45),
    st.floats(-3.1, 3.1),
)
point = st.tuples(st.floats(0.03, 0.77), st.floats(0.03, 0.57)).map(np.array)


@settings(max_examples=60, deadline=None)
@given(obstacles=st.lists(obstacle, min_size=1, max_size=4), start=point, goal=point)
def test_path_keeps_clear_of_every_obstacle_and_on_the_table(obstacles, start, goal):
    inflate = ROBOT_RADIUS_M + CLEARANCE
    if any(point_polygon_distance(start, o.world_vertices(inflate))[0] < 0 for o in obstacles):
        return  # starts inside a clearance zone are covered in test_planner_contact
    try:
        path = plan_approach_path(start, goal, obstacles, TABLE, clearance_m=CLEARANCE)
    except PlanError as err:
        assert "within" in str(err) or "no collision-free path" in str(err)
        return
    np.testing.assert_allclose(path[-1], goal)
    pts = np.vstack([start, path])
    samples = np.concatenate(
        [a + np.linspace(0, 1, 200)[:, None] * (b - a) for a, b in itertools.pairwise(pts)]
    )
    for o in obstacles:
        assert obstacle_distance(samples, o).min() >= inflate - 1e-6
    assert (
        (path >= ROBOT_RADIUS_M - 1e-9) & (path <= np.array(TABLE) - ROBOT_RADIUS_M + 1e-9)
    ).all()
