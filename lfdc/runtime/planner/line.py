"""Line formations: followers in single file behind a moving leader (leader follower).

Slot ``k`` (1-based) is the point ``k * spacing`` of arc length back along the leader's
recent path, so followers trace the leader's track round bends rather than cutting corners;
where the recorded path runs out the line continues straight back along its oldest
direction (or behind the leader's heading when there is no path yet). That costs
microseconds and is the answer whenever every slot is inside the table and the slots keep
their separation. Only when the ideal line hits a table edge or folds onto itself (a
tight turn) does Ipopt move the slots: nearest to the ideal line, inside the table, pairwise
separated. The Opti problem is built once per line size and warm-started from the previous
answer, because the executor re-solves on every leader move.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from lfdc.angles import wrap_angle
from lfdc.errors import PlanError
from lfdc.runtime.planner.feasibility import where
from lfdc.runtime.planner.geometry import (
    DEFAULT_TABLE_SIZE_M,
    ROBOT_RADIUS_M,
    points_in_table,
)
from lfdc.runtime.planner.ring import IPOPT_SILENT


@dataclass(frozen=True)
class LinePlan:
    """Follower slots (N,2) nearest the leader first, the heading to face at each, timing."""

    slots: np.ndarray
    headings: np.ndarray
    solve_time_s: float
    refined: bool


def ideal_line(
    leader_pose: np.ndarray, leader_path_xy: np.ndarray | None, n: int, spacing_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Slots (n,2) and headings (n,) at arc lengths ``spacing, 2 spacing, ...`` behind the leader.

    ``leader_path_xy`` (K,2) is the leader's recent track, oldest first; the leader's current
    position is appended if it is not already the last point.
    """
    pose = np.asarray(leader_pose, dtype=float).reshape(3)
    pts = np.empty((0, 2)) if leader_path_xy is None else np.asarray(leader_path_xy, float)
    pts = np.vstack([pts.reshape(-1, 2), pose[:2]])
    # Walk from the leader backwards: reverse, drop repeated points.
    back = pts[::-1]
    steps = np.linalg.norm(np.diff(back, axis=0), axis=1)
    keep = np.concatenate([[True], steps > 1e-9])
    back = back[keep]
    heading_vec = np.array([math.cos(pose[2]), math.sin(pose[2])])
    if len(back) < 2:
        dists = spacing_m * np.arange(1, n + 1)
        slots = pose[:2] - dists[:, None] * heading_vec
        return slots, np.full(n, wrap_angle(float(pose[2])))
    seg = np.diff(back, axis=0)  # pointing backwards in time
    seg_len = np.linalg.norm(seg, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    targets = spacing_m * np.arange(1, n + 1)
    idx = np.clip(np.searchsorted(cum, targets, side="right") - 1, 0, len(seg) - 1)
    # Past the oldest point, extrapolate along the oldest segment (t > 1).
    t = (targets - cum[idx]) / seg_len[idx]
    slots = back[idx] + t[:, None] * seg[idx]
    forward = -seg[idx]  # direction of travel at each slot
    headings = np.arctan2(forward[:, 1], forward[:, 0])
    return slots, headings


class LinePlanner:
    """Re-solvable line of ``n_robots`` followers; keep one per segment and call :meth:`solve`."""

    def __init__(
        self,
        n_robots: int,
        *,
        robot_radius_m: float = ROBOT_RADIUS_M,
        min_separation_m: float | None = None,
        table_margin_m: float | None = None,
    ) -> None:
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots}")
        self.n_robots = n_robots
        self.min_separation_m = (
            2.0 * robot_radius_m + 0.006 if min_separation_m is None else min_separation_m
        )
        self.table_margin_m = robot_radius_m if table_margin_m is None else table_margin_m
        self._opti: ca.Opti | None = None
        self._previous: np.ndarray | None = None

    def prepare(self) -> None:
        """Build the Ipopt problem now (~20 ms), before the leader reaches a table edge."""
        if self._opti is None:
            self._build()

    def _build(self) -> None:
        n = self.n_robots
        opti = ca.Opti()
        slots = opti.variable(2, n)
        ideal = opti.parameter(2, n)
        leader = opti.parameter(2)
        table = opti.parameter(2)
        margin, min_sep = opti.parameter(), opti.parameter()
        opti.minimize(ca.sumsqr(slots - ideal))
        opti.subject_to(opti.bounded(margin, slots[0, :], table[0] - margin))
        opti.subject_to(opti.bounded(margin, slots[1, :], table[1] - margin))
        points = ca.horzcat(leader, slots)
        for i in range(n + 1):
            for j in range(max(i + 1, 1), n + 1):
                d = points[:, i] - points[:, j]
                opti.subject_to(ca.sumsqr(d) >= min_sep**2)
        opti.solver("ipopt", IPOPT_SILENT, {"max_iter": 100, "tol": 1e-6})
        self._opti = opti
        self._handles = (slots, ideal, leader, table, margin, min_sep)

    def _separated(self, leader_xy: np.ndarray, slots: np.ndarray, tol: float = 1e-9) -> bool:
        points = np.vstack([leader_xy, slots])
        d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
        d[np.diag_indices(len(points))] = np.inf
        return bool(d.min() >= self.min_separation_m - tol)

    def solve(
        self,
        leader_pose: np.ndarray,
        leader_path_xy: np.ndarray | None,
        spacing_m: float,
        table_size: tuple[float, float] = DEFAULT_TABLE_SIZE_M,
        segment_id: str = "",
    ) -> LinePlan:
        """Slots behind the leader at ``leader_pose`` (x, y, theta) given its recent track.

        Raises :class:`PlanError` naming ``segment_id`` when the spacing is below the
        minimum separation, the leader is off the table, or the line cannot be placed.
        """
        t0 = time.perf_counter()
        n, prefix = self.n_robots, where(segment_id)
        if spacing_m < self.min_separation_m:
            raise PlanError(
                f"{prefix}line spacing {spacing_m:.3f} m is below the minimum separation "
                f"{self.min_separation_m:.3f} m between robots"
            )
        pose = np.asarray(leader_pose, dtype=float).reshape(3)
        w, h = table_size
        if not points_in_table(pose[:2], table_size, 0.0):
            raise PlanError(
                f"{prefix}leader at ({pose[0]:.3f}, {pose[1]:.3f}) is off the "
                f"{w:.2f} x {h:.2f} m table"
            )
        usable = (w - 2 * self.table_margin_m + self.min_separation_m) * (
            h - 2 * self.table_margin_m + self.min_separation_m
        )
        # Discs of diameter s packed in a rectangle: at most ~area / (s^2 sqrt(3)/2).
        capacity = usable / (self.min_separation_m**2 * math.sqrt(3.0) / 2.0)
        if n + 1 > capacity:
            raise PlanError(
                f"{prefix}{n} followers and a leader do not fit on the {w:.2f} x {h:.2f} m "
                f"table at {self.min_separation_m:.3f} m separation"
            )
        slots, headings = ideal_line(pose, leader_path_xy, n, spacing_m)
        if points_in_table(slots, table_size, self.table_margin_m).all() and self._separated(
            pose[:2], slots
        ):
            self._previous = slots
            return LinePlan(slots, headings, time.perf_counter() - t0, refined=False)
        if self._opti is None:
            self._build()
        opti = self._opti
        assert opti is not None
        var, ideal, leader, table, margin, min_sep = self._handles
        opti.set_value(ideal, slots.T)
        opti.set_value(leader, pose[:2])
        opti.set_value(table, np.asarray(table_size, dtype=float))
        opti.set_value(margin, self.table_margin_m)
        opti.set_value(min_sep, self.min_separation_m)
        lo = self.table_margin_m
        start = np.clip(slots, [lo, lo], [w - lo, h - lo])
        # Warm start from the last answer when the ideal line is close to it.
        previous = self._previous
        if (
            previous is not None
            and previous.shape == slots.shape
            and np.max(np.linalg.norm(previous - slots, axis=1)) < spacing_m
        ):
            start = previous
        # A tiny deterministic spread keeps coincident clipped points from having a zero
        # separation gradient.
        start = start + 1e-4 * np.stack([np.cos(np.arange(n)), np.sin(np.arange(n))], axis=1)
        opti.set_initial(var, start.T)
        try:
            solution = opti.solve()
            placed = np.asarray(solution.value(var), dtype=float).reshape(2, n).T
        except RuntimeError as exc:
            raise PlanError(
                f"{prefix}could not place a line of {n} followers at {spacing_m:.3f} m behind "
                f"the leader at ({pose[0]:.3f}, {pose[1]:.3f}) inside the table: {exc}"
            ) from exc
        tol = 1e-4
        if not (
            points_in_table(placed, table_size, self.table_margin_m - tol).all()
            and self._separated(pose[:2], placed, tol)
        ):
            raise PlanError(
                f"{prefix}could not place a line of {n} followers at {spacing_m:.3f} m behind "
                f"the leader at ({pose[0]:.3f}, {pose[1]:.3f}) inside the table"
            )
        self._previous = placed
        # Followers face along the line towards the robot ahead of them.
        ahead = np.vstack([pose[:2], placed[:-1]]) - placed
        moved_headings = np.arctan2(ahead[:, 1], ahead[:, 0])
        return LinePlan(placed, moved_headings, time.perf_counter() - t0, refined=True)


_PLANNERS: dict[int, LinePlanner] = {}


def plan_line(
    leader_pose: np.ndarray,
    leader_path_xy: np.ndarray | None,
    n: int,
    spacing_m: float,
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE_M,
    segment_id: str = "",
) -> np.ndarray:
    """Follower slots (n,2) behind the leader; reuses one cached :class:`LinePlanner` per n."""
    planner = _PLANNERS.get(n)
    if planner is None:
        planner = _PLANNERS[n] = LinePlanner(n)
    return planner.solve(leader_pose, leader_path_xy, spacing_m, table_size, segment_id).slots
