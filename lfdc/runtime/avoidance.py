"""Right of way between robots: a last safety layer over the skills' wheel commands.

Approach paths are planned around objects and the other robots' goal slots, not around
robots still on their way, and the Hungarian matching only makes straight-line paths
non-crossing; paths bent around the intruder can still cross. So every control tick, a robot
that would drive into another within ``radius_m`` (the other within ``cone`` of its
direction of travel) stops its forward motion and only turns, letting the other pass. When
two robots block each other head-on, the one of lower priority (later in the list) waits
and the other passes it on its right, at reduced speed; a robot standing still (waiting
for its turn) is passed on the right too, never waited for. Vectorised over N robots.
"""

from __future__ import annotations

import numpy as np

YIELD_RADIUS_M = 0.065  # centre distance: 4 cm squares touch between 0.040 and 0.057 m
YIELD_COS = 0.5  # the other robot within +-60 degrees of the direction of travel
PASS_SPEED_FRACTION = 0.4
PASS_TURN_RAD_S = -1.5  # negative: veer right


def give_way(
    poses: np.ndarray,
    wheels: np.ndarray,
    wheel_base_m: float,
    *,
    radius_m: float = YIELD_RADIUS_M,
    cos_limit: float = YIELD_COS,
) -> np.ndarray:
    """Wheel commands (N,2) with right of way applied; row order is priority order."""
    poses = np.asarray(poses, dtype=float)
    out = np.array(wheels, dtype=float, copy=True)
    n = len(poses)
    if n < 2:
        return out
    v = 0.5 * (out[:, 0] + out[:, 1])
    omega = (out[:, 1] - out[:, 0]) / wheel_base_m
    heading = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    travel = heading * np.sign(v)[:, None]  # zero for robots not driving
    rel = poses[None, :, :2] - poses[:, None, :2]  # rel[i, j] = p_j - p_i
    dist = np.linalg.norm(rel, axis=2)
    np.fill_diagonal(dist, np.inf)
    cos = np.einsum("ik,ijk->ij", travel, rel) / np.maximum(dist, 1e-9)
    blocked = (dist < radius_m) & (cos > cos_limit)  # blocked[i, j]: j is in i's way
    mutual = blocked & blocked.T
    parked = (v == 0.0)[None, :] & blocked  # parked[i, j]: j stands still in i's way
    lower = np.tri(n, k=-1, dtype=bool)  # lower[i, j]: j has priority over i (j < i)
    wait = (blocked & ~mutual & ~parked).any(axis=1) | (mutual & lower).any(axis=1)
    passing = ((mutual & ~lower) | parked).any(axis=1) & ~wait
    v = np.where(wait, 0.0, v)
    v = np.where(passing, PASS_SPEED_FRACTION * v, v)
    omega = np.where(passing, omega + PASS_TURN_RAD_S * np.sign(v + 1e-12), omega)
    half = 0.5 * wheel_base_m * omega
    changed = wait | passing
    out[changed] = np.stack([v - half, v + half], axis=1)[changed]
    return out


__all__ = ["give_way"]
