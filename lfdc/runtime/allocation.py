"""Which robot of the current scene takes which slot or role of a task.

The paper's Robot Execution Module allocates subtasks to robots; here that is a linear
assignment on planned costs (travel distance by default), solved exactly with the Hungarian
method (``scipy.optimize.linear_sum_assignment``). The scene may hold more robots than the
task has slots (the spare ones stay idle) and a goal may scale to the robots present
(a ring of 5 from a demo with 3): :func:`team_size` decides how many take part.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from lfdc.errors import PlanError

# Stand-in for forbidden (infinite) pairs: big enough that the solver only picks one when
# nothing else is possible, which we then report.
_FORBIDDEN_COST = 1e12


@dataclass(frozen=True)
class Assignment:
    """An optimal matching of robots (rows) to slots (columns).

    ``slot_of_robot[i]`` is robot row ``i``'s slot or -1 (idle); ``robot_of_slot[j]`` is slot
    ``j``'s robot row or -1 (unfilled, only when there are fewer robots than slots).
    """

    slot_of_robot: np.ndarray
    robot_of_slot: np.ndarray
    total_cost: float


def _where(segment_id: str) -> str:
    return f"segment '{segment_id}': " if segment_id else ""


def assign(
    cost_matrix: np.ndarray, *, segment_id: str = "", require_all_slots: bool = True
) -> Assignment:
    """Minimum-total-cost assignment of robots (rows) to slots (columns).

    Entries may be ``inf`` for pairs that are not allowed (a robot that cannot reach a
    slot). Raises :class:`PlanError` when slots cannot all be filled (fewer robots than
    slots while ``require_all_slots``) or only forbidden pairs remain.
    """
    cost = np.asarray(cost_matrix, dtype=float)
    if cost.ndim != 2:
        raise ValueError(f"cost matrix must be 2-D, got shape {cost.shape}")
    n_robots, n_slots = cost.shape
    if require_all_slots and n_robots < n_slots:
        raise PlanError(
            f"{_where(segment_id)}{n_slots} slots need {n_slots} robots but only "
            f"{n_robots} are available"
        )
    if np.isnan(cost).any():
        raise ValueError("cost matrix contains NaN")
    forbidden = ~np.isfinite(cost)
    safe = np.where(forbidden, _FORBIDDEN_COST, cost)
    rows, cols = linear_sum_assignment(safe)
    if forbidden[rows, cols].any():
        bad = [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if forbidden[r, c]]
        raise PlanError(
            f"{_where(segment_id)}no allowed assignment: every matching needs a forbidden "
            f"(robot row, slot) pair, e.g. {bad[0]}"
        )
    slot_of_robot = np.full(n_robots, -1, dtype=int)
    robot_of_slot = np.full(n_slots, -1, dtype=int)
    slot_of_robot[rows] = cols
    robot_of_slot[cols] = rows
    return Assignment(slot_of_robot, robot_of_slot, float(cost[rows, cols].sum()))


def travel_cost_matrix(robot_xy: np.ndarray, slot_xy: np.ndarray) -> np.ndarray:
    """Straight-line distance (m) from each robot (M,2) to each slot (S,2): shape (M,S)."""
    r = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    s = np.asarray(slot_xy, dtype=float).reshape(-1, 2)
    return np.linalg.norm(r[:, None, :] - s[None, :, :], axis=2)


def allocate_slots(
    robot_ids: Sequence[int],
    robot_xy: np.ndarray,
    slot_xy: np.ndarray,
    *,
    segment_id: str = "",
    require_all_slots: bool = True,
) -> dict[int, int]:
    """Map robot id -> slot index minimising total travel; idle robots are left out."""
    if len(robot_ids) != len(np.asarray(robot_xy).reshape(-1, 2)):
        raise ValueError("robot_ids and robot_xy differ in length")
    result = assign(
        travel_cost_matrix(robot_xy, slot_xy),
        segment_id=segment_id,
        require_all_slots=require_all_slots,
    )
    return {
        int(rid): int(slot)
        for rid, slot in zip(robot_ids, result.slot_of_robot, strict=True)
        if slot >= 0
    }


def team_size(
    n_available: int,
    *,
    n_demo: int,
    min_robots: int | None = None,
    max_robots: int | None = None,
    scalable: bool = True,
    segment_id: str = "",
) -> int:
    """How many robots take part in a goal.

    A scalable goal (a ring, a line) uses every available robot within ``[min_robots,
    max_robots]``; a fixed one (two pushers) uses exactly ``n_demo``. Raises
    :class:`PlanError` when the scene has too few robots.
    """
    if not scalable:
        if n_available < n_demo:
            raise PlanError(
                f"{_where(segment_id)}needs {n_demo} robots as demonstrated, the scene has "
                f"{n_available}"
            )
        return n_demo
    lo = 1 if min_robots is None else min_robots
    if n_available < lo:
        raise PlanError(
            f"{_where(segment_id)}needs at least {lo} robots, the scene has {n_available}"
        )
    return n_available if max_robots is None else min(max_robots, n_available)
