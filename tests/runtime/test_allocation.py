"""Allocation is an exact assignment: checked against brute force over permutations."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lfdc.errors import PlanError
from lfdc.runtime.allocation import allocate_slots, assign, team_size, travel_cost_matrix


def brute_force(cost: np.ndarray) -> float:
    n_robots, n_slots = cost.shape
    return min(
        sum(cost[r, s] for s, r in enumerate(robots))
        for robots in itertools.permutations(range(n_robots), n_slots)
    )


@pytest.mark.parametrize("shape", [(3, 3), (5, 5), (6, 4), (7, 3)], ids=str)
@pytest.mark.parametrize("seed", range(4))
def test_assignment_is_optimal_by_brute_force(shape, seed):
    cost = np.random.default_rng(seed).uniform(0, 1, shape)
    result = assign(cost)
    assert result.total_cost == pytest.approx(brute_force(cost))
    filled = result.slot_of_robot[result.slot_of_robot >= 0]
    assert sorted(filled.tolist()) == list(range(shape[1]))
    assert (result.slot_of_robot >= 0).sum() == shape[1]
    for slot, robot in enumerate(result.robot_of_slot):
        assert result.slot_of_robot[robot] == slot


def test_forbidden_pairs_are_avoided_or_reported():
    cost = np.array([[1.0, np.inf], [np.inf, 5.0]])
    assert assign(cost).slot_of_robot.tolist() == [0, 1]
    with pytest.raises(PlanError, match="segment 'push': no allowed assignment"):
        assign(np.array([[np.inf, 1.0], [np.inf, 2.0]]), segment_id="push")


def test_fewer_robots_than_slots():
    cost = np.ones((2, 3))
    with pytest.raises(PlanError, match="segment 'ring': 3 slots need 3 robots but only 2"):
        assign(cost, segment_id="ring")
    partial = assign(cost, require_all_slots=False)
    assert (partial.robot_of_slot == -1).sum() == 1


def test_allocate_slots_maps_ids_by_travel():
    robots = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])
    slots = np.array([[0.9, 1.0], [0.1, 0.0]])
    assert allocate_slots([7, 3, 9], robots, slots) == {7: 1, 3: 0}
    np.testing.assert_allclose(travel_cost_matrix(robots, slots)[0, 1], 0.1)


def test_team_size_scales_where_the_goal_allows():
    assert team_size(5, n_demo=3) == 5  # a ring of 5 from a demo with 3
    assert team_size(5, n_demo=3, max_robots=4) == 4
    assert team_size(5, n_demo=2, scalable=False) == 2
    with pytest.raises(PlanError, match="segment 'p': needs 2 robots as demonstrated"):
        team_size(1, n_demo=2, scalable=False, segment_id="p")
    with pytest.raises(PlanError, match="at least 3"):
        team_size(2, n_demo=3, min_robots=3)
