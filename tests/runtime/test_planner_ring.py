"""The ring planner on real Ipopt: feasible, evenly spaced, optimal over rotations."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfdc.errors import PlanError
from lfdc.runtime.planner import Disc, Obstacle, RingPlanner, box, max_ring_size
from lfdc.runtime.planner.feasibility import ring_slots

TABLE = (0.80, 0.60)
PLANNERS = {n: RingPlanner(n) for n in range(2, 9)}


def check_ring(plan, planner, target, radius, robots, obstacles=()):
    n = planner.n_robots
    slots = plan.slots
    assert slots.shape == (n, 2)
    # On the circle, evenly spaced.
    offsets = slots - target
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), plan.radius_m, atol=1e-9)
    assert abs(plan.radius_m - radius) <= planner.radius_tolerance_m + 1e-9
    angles = np.sort(np.mod(np.arctan2(offsets[:, 1], offsets[:, 0]), 2 * math.pi))
    gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * math.pi]]))
    np.testing.assert_allclose(gaps, 2 * math.pi / n, atol=1e-7)
    # Separated, on the table, clear of obstacles.
    if n > 1:
        d = np.linalg.norm(slots[:, None] - slots[None], axis=2) + np.eye(n)
        assert d.min() >= planner.min_separation_m - 1e-9
    m = planner.table_margin_m - 1e-7
    assert (slots >= m).all() and (slots[:, 0] <= TABLE[0] - m).all()
    assert (slots[:, 1] <= TABLE[1] - m).all()
    for o in obstacles:
        dist = np.linalg.norm(slots - o.center, axis=1) - o.footprint.bounding_radius_m
        if isinstance(o.footprint, Disc):
            assert dist.min() >= planner.obstacle_clearance_m - 1e-7
    # Assignment: every slot taken once, travel consistent.
    busy = plan.assignment[plan.assignment >= 0]
    assert sorted(busy.tolist()) == list(range(n))
    goals = plan.robot_goals()
    used = plan.assignment >= 0
    travel = np.linalg.norm(goals[used] - robots[used], axis=1).sum()
    assert travel == pytest.approx(plan.total_travel_m, abs=1e-9)
    # Headings face the target.
    facing = target - slots
    np.testing.assert_allclose(np.arctan2(facing[:, 1], facing[:, 0]), plan.headings, atol=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(2, 8),
    radius=st.floats(0.06, 0.2),
    tx=st.floats(0.15, 0.65),
    ty=st.floats(0.15, 0.45),
    seed=st.integers(0, 10_000),
)
def test_ring_plan_is_feasible_even_and_no_worse_than_any_sampled_rotation(n, radius, tx, ty, seed):
    rng = np.random.default_rng(seed)
    planner = PLANNERS[n]
    target = np.array([tx, ty])
    robots = rng.uniform([0.03, 0.03], [0.77, 0.57], size=(n, 2))
    intruder = Obstacle((tx, ty, 0.0), Disc(0.02), "intruder")
    try:
        plan = planner.solve(target, radius, robots, TABLE, [intruder], segment_id="ring")
    except PlanError as err:
        assert "segment 'ring'" in str(err)
        # The fast check only refuses what is really infeasible: a fine sweep finds nothing.
        slots = ring_slots(target, radius, np.linspace(0, 2 * math.pi / n, 720), n)
        m = planner.table_margin_m
        inside = ((slots >= m) & (slots <= np.array(TABLE) - m)).all(axis=(1, 2))
        chord = 2 * radius * math.sin(math.pi / n)
        assert chord < planner.min_separation_m or not inside.any()
        return
    check_ring(plan, planner, target, radius, robots, [intruder])
    # Brute force over a fine sweep of rotations and all matchings (small n only).
    if n <= 5:
        best = math.inf
        m = planner.table_margin_m
        for phase in np.linspace(0, 2 * math.pi / n, 90, endpoint=False):
            slots = ring_slots(target, radius, np.array([phase]), n)[0]
            if not ((slots >= m) & (slots <= np.array(TABLE) - m)).all():
                continue
            for perm in itertools.permutations(range(n)):
                best = min(best, np.linalg.norm(slots[list(perm)] - robots, axis=1).sum())
        assert plan.total_travel_m <= best + 5e-4


def test_ring_of_five_from_seven_robots_leaves_the_two_furthest_idle():
    planner = PLANNERS[5]
    target = np.array([0.4, 0.3])
    near = ring_slots(target, 0.12, np.array([0.3]), 5)[0] + 0.01
    far = np.array([[0.05, 0.05], [0.75, 0.55]])
    robots = np.vstack([far[:1], near, far[1:]])
    plan = planner.solve(target, 0.12, robots, TABLE, segment_id="s")
    assert plan.assignment[0] == -1 and plan.assignment[-1] == -1
    check_ring(plan, planner, target, 0.12, robots)
    assert np.isnan(plan.robot_goals()[0]).all()


def test_ring_avoids_an_obstacle_by_rotating():
    planner = PLANNERS[4]
    target = np.array([0.4, 0.3])
    # A box right where the phase-0 slot would be.
    rock = Obstacle((0.52, 0.3, 0.0), box(0.03, 0.03), "rock")
    robots = np.array([[0.6, 0.3], [0.4, 0.45], [0.2, 0.3], [0.4, 0.15]])
    plan = planner.solve(target, 0.12, robots, TABLE, [rock], segment_id="s")
    check_ring(plan, planner, target, 0.12, robots)
    from lfdc.runtime.planner.geometry import obstacle_distance

    assert obstacle_distance(plan.slots, rock).min() >= planner.obstacle_clearance_m - 1e-9


@pytest.mark.parametrize(
    ("n", "radius", "target", "needle"),
    [
        (20, 0.12, (0.4, 0.3), "at most"),
        (5, 0.35, (0.4, 0.3), "does not fit inside"),
        (6, 0.12, (0.05, 0.05), "does not fit inside"),
        (4, 0.12, (0.9, 0.3), "outside"),
    ],
    ids=["too-many-robots", "too-big", "in-a-corner", "target-off-table"],
)
def test_infeasible_ring_is_refused_before_ipopt_naming_the_segment(
    n, radius, target, needle, monkeypatch
):
    planner = RingPlanner(n)
    robots = np.random.default_rng(0).uniform(0.05, 0.5, (n, 2))

    def no_ipopt(*args, **kwargs):  # Ipopt takes ~80 ms to fail: the checks come first
        raise AssertionError("Ipopt was asked to solve an infeasible ring")

    monkeypatch.setattr(planner, "_refine", no_ipopt)
    with pytest.raises(PlanError, match="segment 'attack-2'") as err:
        planner.solve(np.array(target), radius, robots, TABLE, segment_id="attack-2")
    assert needle in str(err.value)


def test_ring_too_small_for_the_intruder_names_it():
    planner = PLANNERS[3]
    intruder = Obstacle((0.4, 0.3, 0.0), Disc(0.05), "intruder-1")
    with pytest.raises(PlanError, match="intruder-1"):
        planner.solve(np.array([0.4, 0.3]), 0.06, np.full((3, 2), 0.1), TABLE, [intruder], "s")


def test_too_few_robots_is_a_plan_error():
    with pytest.raises(PlanError, match="needs 5 robots"):
        PLANNERS[5].solve(np.array([0.4, 0.3]), 0.12, np.zeros((3, 2)), TABLE, segment_id="s")


def test_max_ring_size_matches_the_chord():
    s = RingPlanner(3).min_separation_m
    k = max_ring_size(0.12, s)
    assert 2 * 0.12 * math.sin(math.pi / k) >= s > 2 * 0.12 * math.sin(math.pi / (k + 1))


def test_ring_solve_reuses_the_solver():  # how fast it solves is bench_planner's to say
    planner = PLANNERS[5]
    rng = np.random.default_rng(3)
    planner.solve(np.array([0.4, 0.3]), 0.12, rng.uniform(0.05, 0.5, (5, 2)), TABLE)
    opti = planner._opti
    for _ in range(5):
        plan = planner.solve(np.array([0.4, 0.3]), 0.12, rng.uniform(0.05, 0.5, (5, 2)), TABLE)
        assert plan.refined and plan.solve_time_s > 0
    assert planner._opti is opti


def test_plan_ring_caches_one_planner_per_size():
    from lfdc.runtime.planner import plan_ring
    from lfdc.runtime.planner.ring import _PLANNERS

    robots = np.random.default_rng(1).uniform(0.05, 0.5, (6, 2))
    first = plan_ring(np.array([0.4, 0.3]), 0.12, robots, TABLE, segment_id="s")
    planner = _PLANNERS[6]
    second = plan_ring(np.array([0.4, 0.3]), 0.12, robots, TABLE, segment_id="s")
    assert _PLANNERS[6] is planner and len(first.slots) == 6
    np.testing.assert_allclose(first.slots, second.slots)


def test_ring_that_fits_only_in_a_narrow_window_of_rotations_is_found() -> None:
    # Near a corner, 5 slots at 0.195 m fit the table only within ~0.1 deg of rotation,
    # between two samples of the phase grid (a case the property test once drew).
    planner = PLANNERS[5]
    target = np.array([0.195, 0.403])
    robots = np.array([[0.1, 0.1], [0.3, 0.1], [0.5, 0.1], [0.7, 0.1], [0.7, 0.5]])
    plan = planner.solve(target, 0.195, robots, TABLE, [], segment_id="ring")
    m = planner.table_margin_m
    assert ((plan.slots >= m - 1e-9) & (plan.slots <= np.array(TABLE) - m + 1e-9)).all()
