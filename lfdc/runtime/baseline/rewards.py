"""Hand-made rewards of the paper's naive-SAC baseline (Sec. V): the behaviour tasks and
colour sorting.

The paper's baseline is "a naive RL approach using the SAC algorithm" whose rewards are
"manually engineered according to each task's nature": for the intruder attack, the
"proximity of each robot to the intruder, aiming for a formation within 10 cm of the
target"; for the leader follower, "the distance to maintain a coherent line behind the
leader". These are deliberately plain dense shaping terms: no even-gap term for the ring, no
prior controller, no demonstrations. That plainness is what the baseline measures.

Pure functions over numpy arrays (table frame, metres), so tests can probe them directly.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from lfdc.sim.success import LINE_TOL_M, RING_RADIUS_TOL_M


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the three terms; the same for both tasks so the two stay comparable.

    ``distance`` scales the mean error in metres (x10: a 10 cm error costs 1 per control
    step, a scale SAC's automatic entropy tuning copes with); ``bonus`` is paid on control
    steps where every robot is within ``tol_m`` of its goal; ``collision`` is charged per
    control step times the fraction of robots touching anything (robot, wall, target).
    ``gap`` (ring only, off by default: not in the paper's baseline) charges the mean error
    of the angular gaps between neighbours from ``2 pi / N`` (rad), an even-ring term for
    measuring how much of the baseline's failure is the reward's blindness to spacing.
    ``reach`` (colour sorting only) scales, relative to ``distance``, the distance from the
    nearest robot to the nearest object not yet in its zone: an object moves only when a
    robot pushes it, so the object term alone tells a robot nothing until it touches one.
    """

    distance: float = 10.0
    bonus: float = 1.0
    collision: float = 0.2
    gap: float = 0.0
    reach: float = 0.5  # colour sorting only: the nearest robot's way to an object to sort

    def to_json(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class RewardTerms:
    """One control step's reward and what made it, for ``info`` and debugging."""

    reward: float
    mean_error_m: float
    max_error_m: float
    all_within: bool
    contact_fraction: float


def _combine(
    errors_m: np.ndarray, tol_m: float, contact_fraction: float, weights: RewardWeights
) -> RewardTerms:
    mean_err = float(errors_m.mean())
    max_err = float(errors_m.max())
    within = bool(max_err <= tol_m)
    reward = (
        -weights.distance * mean_err
        + (weights.bonus if within else 0.0)
        - weights.collision * contact_fraction
    )
    return RewardTerms(reward, mean_err, max_err, within, contact_fraction)


def ring_reward(
    robot_xy: np.ndarray,
    target_xy: np.ndarray,
    radius_m: float,
    *,
    tol_m: float = RING_RADIUS_TOL_M,
    contact_fraction: float = 0.0,
    weights: RewardWeights | None = None,
) -> RewardTerms:
    """Intruder attack: minus the mean | distance to the intruder - ring radius |.

    ``tol_m`` defaults to the success check's radial tolerance, so the bonus is paid exactly
    where :func:`lfdc.sim.success.encircled` would accept every robot's radius.
    """
    p = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    c = np.asarray(target_xy, dtype=float).reshape(2)
    w = weights or RewardWeights()
    errors = np.abs(np.hypot(*(p - c).T) - radius_m)
    terms = _combine(errors, tol_m, contact_fraction, w)
    if w.gap == 0.0 or len(p) < 2:
        return terms
    ang = np.sort(np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0]))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2.0 * np.pi]))
    gap_err = float(np.abs(gaps - 2.0 * np.pi / len(p)).mean())
    return replace(terms, reward=terms.reward - w.gap * gap_err)


def assign_slots(robot_xy: np.ndarray, slots_xy: np.ndarray) -> np.ndarray:
    """Slot index of each robot by least total distance (as ``line_held`` matches them)."""
    p = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    s = np.asarray(slots_xy, dtype=float).reshape(-1, 2)
    cost = np.linalg.norm(p[:, None, :] - s[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    slot_of = np.empty(len(p), dtype=int)
    slot_of[rows] = cols
    return slot_of


def line_reward(
    robot_xy: np.ndarray,
    slots_xy: np.ndarray,
    *,
    tol_m: float = LINE_TOL_M,
    contact_fraction: float = 0.0,
    weights: RewardWeights | None = None,
) -> RewardTerms:
    """Leader follower: minus the mean distance of each robot to its slot behind the leader.

    Robots are matched to slots afresh each step by least total distance, so the reward does
    not fix an order the scene's random start may make awkward; ``tol_m`` is the success
    check's slot tolerance.
    """
    p = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    s = np.asarray(slots_xy, dtype=float).reshape(-1, 2)
    errors = np.linalg.norm(p - s[assign_slots(p, s)], axis=1)
    return _combine(errors, tol_m, contact_fraction, weights or RewardWeights())


def sorting_reward(
    object_xy: np.ndarray,
    zone_xy: np.ndarray,
    robot_xy: np.ndarray,
    in_zone: np.ndarray,
    *,
    contact_fraction: float = 0.0,
    weights: RewardWeights | None = None,
) -> RewardTerms:
    """Colour sorting: minus the mean distance of each object to the centre of its zone and
    the nearest robot's distance to the nearest object still out of its zone; the bonus is
    paid for the fraction of objects in their zones (all of them: ``all_within``)."""
    obj = np.asarray(object_xy, dtype=float).reshape(-1, 2)
    goal = np.asarray(zone_xy, dtype=float).reshape(-1, 2)
    done = np.asarray(in_zone, dtype=bool).reshape(-1)
    w = weights or RewardWeights()
    errors = np.linalg.norm(obj - goal, axis=1)
    todo = obj[~done]
    robots = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    reach = (
        float(np.linalg.norm(robots[:, None, :] - todo[None, :, :], axis=2).min())
        if len(todo)
        else 0.0
    )
    reward = (
        -w.distance * (float(errors.mean()) + w.reach * reach)
        + w.bonus * float(done.mean())
        - w.collision * contact_fraction
    )
    return RewardTerms(
        reward, float(errors.mean()), float(errors.max()), bool(done.all()), contact_fraction
    )


__all__ = [
    "RewardTerms",
    "RewardWeights",
    "assign_slots",
    "line_reward",
    "ring_reward",
    "sorting_reward",
]
