"""Fast geometric checks that run before Ipopt.

Ipopt takes ~80 ms to fail on an infeasible ring and says only "infeasible"; these checks
take well under a millisecond and say why, naming the segment, so the user can fix the task
(fewer robots, a smaller ring, a target further from the edge).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lfdc.errors import PlanError
from lfdc.runtime.planner.geometry import Obstacle, obstacle_distance, points_in_table


def where(segment_id: str) -> str:
    """Message prefix naming the segment a planning error belongs to."""
    return f"segment '{segment_id}': " if segment_id else ""


def ring_slots(target_xy: np.ndarray, radius_m: float, phases: np.ndarray, n: int) -> np.ndarray:
    """Slot positions (P, n, 2) of evenly spaced rings, one per phase in ``phases`` (P,)."""
    angles = np.asarray(phases, dtype=float)[:, None] + 2.0 * math.pi * np.arange(n) / n
    offsets = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * radius_m
    return np.asarray(target_xy, dtype=float) + offsets


def max_ring_size(radius_m: float, min_separation_m: float) -> int:
    """Most robots an evenly spaced ring of ``radius_m`` holds at ``min_separation_m``."""
    if min_separation_m <= 0.0:
        return 10**9
    ratio = min_separation_m / (2.0 * radius_m)
    if ratio > 1.0:
        return 1
    # chord 2 r sin(pi / n) >= s  <=>  n <= pi / asin(s / 2r)
    return max(1, math.floor(math.pi / math.asin(ratio) + 1e-9))


def feasible_ring_phases(
    target_xy: np.ndarray,
    radius_m: float,
    n: int,
    *,
    table_size: tuple[float, float],
    obstacles: Sequence[Obstacle],
    min_separation_m: float,
    table_margin_m: float,
    obstacle_clearance_m: float,
    segment_id: str,
    n_phase_samples: int = 36,
) -> tuple[np.ndarray, np.ndarray]:
    """Sample ring rotations over one period and keep those that satisfy every constraint.

    Returns ``(phases (P,), slots (P, n, 2))`` of the feasible samples; raises
    :class:`PlanError` with the reason when there is none.
    """
    prefix = where(segment_id)
    if n < 1:
        raise PlanError(f"{prefix}a ring needs at least one robot, got {n}")
    if radius_m <= 0.0:
        raise PlanError(f"{prefix}ring radius must be positive, got {radius_m:.3f} m")
    if n >= 2:
        chord = 2.0 * radius_m * math.sin(math.pi / n)
        if chord < min_separation_m - 1e-12:
            needed = min_separation_m / (2.0 * math.sin(math.pi / n))
            raise PlanError(
                f"{prefix}a ring of {n} robots at radius {radius_m:.3f} m spaces them "
                f"{chord:.3f} m apart, below the minimum separation {min_separation_m:.3f} m; "
                f"at most {max_ring_size(radius_m, min_separation_m)} robots fit at this "
                f"radius, or use a radius of at least {needed:.3f} m"
            )
    w, h = table_size
    tx, ty = float(target_xy[0]), float(target_xy[1])
    if not (0.0 <= tx <= w and 0.0 <= ty <= h):
        raise PlanError(
            f"{prefix}ring target ({tx:.3f}, {ty:.3f}) lies outside the {w:.2f} x {h:.2f} m table"
        )
    period = 2.0 * math.pi / n
    grid = np.arange(n_phase_samples) * period / n_phase_samples
    # A ring near a corner may fit only in a window narrower than the grid's step: one
    # rotation between each pair of angles where a slot meets a table edge finds it.
    phases = np.concatenate(
        [grid, _between_edge_contacts(target_xy, radius_m, n, table_size, table_margin_m)]
    )
    slots = ring_slots(target_xy, radius_m, phases, n)
    inside = points_in_table(slots, table_size, table_margin_m).all(axis=1)
    clear = np.ones(len(phases), dtype=bool)
    blockers: list[str] = []
    flat = slots.reshape(-1, 2)
    for k, obstacle in enumerate(obstacles):
        ok = (obstacle_distance(flat, obstacle) >= obstacle_clearance_m).reshape(slots.shape[:2])
        ok_all = ok.all(axis=1)
        if not ok_all.any():
            blockers.append(obstacle.name or f"obstacle {k}")
        clear &= ok_all
    good = inside & clear
    if good.any():
        return phases[good], slots[good]
    if not inside.any():
        raise PlanError(
            f"{prefix}a ring of {n} robots at radius {radius_m:.3f} m around ({tx:.3f}, "
            f"{ty:.3f}) does not fit inside the {w:.2f} x {h:.2f} m table at any rotation "
            f"(slots must stay {table_margin_m:.3f} m from the edges); move the target "
            f"inwards or shrink the ring"
        )
    if blockers:
        raise PlanError(
            f"{prefix}every rotation of the ring at radius {radius_m:.3f} m around "
            f"({tx:.3f}, {ty:.3f}) puts a robot within {obstacle_clearance_m:.3f} m of "
            f"{', '.join(blockers)}; use a larger radius"
        )
    raise PlanError(
        f"{prefix}no rotation of the ring at radius {radius_m:.3f} m around ({tx:.3f}, "
        f"{ty:.3f}) is both inside the table and clear of the obstacles"
    )


def _between_edge_contacts(
    target_xy: np.ndarray, radius_m: float, n: int, table_size: tuple[float, float], margin_m: float
) -> np.ndarray:
    """Ring rotations midway between consecutive rotations where some slot touches a
    table edge (less the margin). Whether every slot is on the table cannot change
    between two such rotations, so these decide it exactly."""
    period = 2.0 * math.pi / n
    tx, ty = float(target_xy[0]), float(target_xy[1])
    w, h = table_size
    angles = []
    for centre, lo, hi, shift in (
        (tx, margin_m, w - margin_m, 0.0),
        (ty, margin_m, h - margin_m, math.pi / 2),
    ):
        for bound in (lo, hi):
            c = (bound - centre) / radius_m  # cos of the slot's angle from this axis
            if abs(c) <= 1.0:
                a = math.acos(c)
                angles += [shift + a, shift - a]
    if not angles:
        return np.zeros(0)
    slot_offsets = 2.0 * math.pi * np.arange(n) / n
    edges = np.sort(np.mod(np.subtract.outer(np.array(angles), slot_offsets).ravel(), period))
    gaps = np.diff(np.concatenate([edges, [edges[0] + period]]))
    return np.mod(edges + gaps / 2, period)
