"""Ring formations: N robots evenly spaced on a circle around a target (intruder attack).

The ring is rigid (evenly spaced by construction, so slot separation is the chord
``2 r sin(pi/N)``); what is chosen is its rotation ``phase`` (and, within a tolerance, its
radius) and which robot takes which slot, to minimise total travel while every slot stays
inside the table and clear of obstacles. Three steps:

1. :func:`feasible_ring_phases` samples rotations over one period (exact geometry) and
   raises :class:`PlanError` with the reason if none is feasible, before Ipopt runs;
2. for each feasible sample the Hungarian assignment gives the best robot-slot matching;
3. Ipopt refines the phase and radius of the best sample with that matching fixed
   (``casadi.Opti`` built once per planner, data passed as parameters), after which the
   matching is re-solved at the refined phase. If Ipopt fails, or its answer breaks an
   exact constraint (obstacles enter Ipopt as bounding discs), the best sample stands.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from lfdc.errors import PlanError
from lfdc.runtime.allocation import assign, travel_cost_matrix
from lfdc.runtime.planner.feasibility import feasible_ring_phases, ring_slots, where
from lfdc.runtime.planner.geometry import (
    DEFAULT_TABLE_SIZE_M,
    ROBOT_RADIUS_M,
    Obstacle,
    obstacle_distance,
    points_in_table,
)

IPOPT_SILENT: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}


@dataclass(frozen=True)
class RingPlan:
    """A solved ring.

    ``slots[k]`` sits at angle ``phase + 2 pi k / n`` around the target; ``headings[k]``
    faces the target. ``assignment[i]`` is the slot of robot row ``i`` (-1: idle, when the
    scene has more robots than the ring).
    """

    slots: np.ndarray
    headings: np.ndarray
    assignment: np.ndarray
    phase: float
    radius_m: float
    total_travel_m: float
    solve_time_s: float
    refined: bool

    def robot_goals(self) -> np.ndarray:
        """Goal (M,2) per robot row, NaN for idle robots."""
        goals = np.full((len(self.assignment), 2), np.nan)
        busy = self.assignment >= 0
        goals[busy] = self.slots[self.assignment[busy]]
        return goals


class RingPlanner:
    """Plans rings of ``n_robots`` slots; build once, call :meth:`solve` per goal.

    The Ipopt problem is built on the first call (~15 ms) and reused with new parameters
    afterwards (a few ms). Clearances default to the robot radius (0.022 m): slots stay a
    robot radius inside the table and a radius plus 5 mm from obstacles, and neighbouring
    slots at least a robot diameter plus 6 mm apart.
    """

    def __init__(
        self,
        n_robots: int,
        *,
        max_obstacles: int = 8,
        robot_radius_m: float = ROBOT_RADIUS_M,
        min_separation_m: float | None = None,
        table_margin_m: float | None = None,
        obstacle_clearance_m: float | None = None,
        radius_tolerance_m: float = 0.0,
        n_phase_samples: int = 72,
    ) -> None:
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots}")
        self.n_robots = n_robots
        self.max_obstacles = max_obstacles
        self.min_separation_m = (
            2.0 * robot_radius_m + 0.006 if min_separation_m is None else min_separation_m
        )
        self.table_margin_m = robot_radius_m if table_margin_m is None else table_margin_m
        self.obstacle_clearance_m = (
            robot_radius_m + 0.005 if obstacle_clearance_m is None else obstacle_clearance_m
        )
        self.radius_tolerance_m = radius_tolerance_m
        self.n_phase_samples = n_phase_samples
        self._opti: ca.Opti | None = None

    # -- Ipopt problem, built once ---------------------------------------------------------
    def _build(self) -> None:
        n, k_obs = self.n_robots, self.max_obstacles
        opti = ca.Opti()
        phase = opti.variable()
        radius = opti.variable()
        robots = opti.parameter(2, n)  # robot positions in slot order
        target = opti.parameter(2)
        r_nominal, r_lo, r_hi = opti.parameter(), opti.parameter(), opti.parameter()
        phase_lo, phase_hi = opti.parameter(), opti.parameter()
        table = opti.parameter(2)
        margin = opti.parameter()
        obstacles = opti.parameter(3, max(k_obs, 1))  # cx, cy, minimum centre distance
        angles = phase + 2.0 * math.pi * np.arange(n) / n
        sx = target[0] + radius * ca.cos(angles.T)
        sy = target[1] + radius * ca.sin(angles.T)
        dx, dy = sx - robots[0, :], sy - robots[1, :]
        travel = ca.sum2(ca.sqrt(dx**2 + dy**2 + 1e-8))
        opti.minimize(travel + 10.0 * (radius - r_nominal) ** 2)
        opti.subject_to(opti.bounded(phase_lo, phase, phase_hi))
        opti.subject_to(opti.bounded(r_lo, radius, r_hi))
        opti.subject_to(opti.bounded(margin, sx, table[0] - margin))
        opti.subject_to(opti.bounded(margin, sy, table[1] - margin))
        for j in range(k_obs):
            ox, oy, omin = obstacles[0, j], obstacles[1, j], obstacles[2, j]
            opti.subject_to((sx - ox) ** 2 + (sy - oy) ** 2 >= omin**2)
        opti.solver("ipopt", IPOPT_SILENT, {"max_iter": 60, "tol": 1e-6})
        self._opti = opti
        self._vars = (phase, radius)
        self._params = (robots, target, r_nominal, r_lo, r_hi, phase_lo, phase_hi)
        self._table_params = (table, margin, obstacles)

    def _refine(
        self,
        robots_in_slot_order: np.ndarray,
        target_xy: np.ndarray,
        radius_m: float,
        phase0: float,
        phase_step: float,
        table_size: tuple[float, float],
        obstacles: Sequence[Obstacle],
    ) -> tuple[float, float] | None:
        if self._opti is None:
            self._build()
        opti = self._opti
        assert opti is not None
        phase, radius = self._vars
        robots, target, r_nominal, r_lo, r_hi, phase_lo, phase_hi = self._params
        table, margin, obs_param = self._table_params
        opti.set_value(robots, robots_in_slot_order.T)
        opti.set_value(target, target_xy)
        opti.set_value(r_nominal, radius_m)
        opti.set_value(r_lo, radius_m - self.radius_tolerance_m)
        opti.set_value(r_hi, radius_m + self.radius_tolerance_m)
        opti.set_value(phase_lo, phase0 - phase_step)
        opti.set_value(phase_hi, phase0 + phase_step)
        opti.set_value(table, np.asarray(table_size, dtype=float))
        opti.set_value(margin, self.table_margin_m)
        # Obstacles as bounding discs, nearest to the target first; unused columns are
        # dummies far away with zero clearance.
        data = np.zeros((3, max(self.max_obstacles, 1)))
        data[0, :] = -10.0
        nearest = sorted(obstacles, key=lambda o: float(np.linalg.norm(o.center - target_xy)))
        for j, obstacle in enumerate(nearest[: self.max_obstacles]):
            data[:2, j] = obstacle.center
            data[2, j] = obstacle.footprint.bounding_radius_m + self.obstacle_clearance_m
        opti.set_value(obs_param, data)
        opti.set_initial(phase, phase0)
        opti.set_initial(radius, radius_m)
        try:
            solution = opti.solve()
        except RuntimeError:
            return None
        return float(solution.value(phase)), float(solution.value(radius))

    # -- public ------------------------------------------------------------------------------
    def prepare(self) -> None:
        """Build the Ipopt problem now (~15-30 ms), so the first :meth:`solve` is fast too."""
        if self._opti is None:
            self._build()

    def solve(
        self,
        target_xy: np.ndarray,
        radius_m: float,
        robot_xy: np.ndarray,
        table_size: tuple[float, float] = DEFAULT_TABLE_SIZE_M,
        obstacles: Sequence[Obstacle] = (),
        segment_id: str = "",
    ) -> RingPlan:
        """Plan a ring of ``n_robots`` around ``target_xy`` for robots at ``robot_xy`` (M,2).

        ``M >= n_robots``; spare robots stay idle (assignment -1). ``obstacles`` should not
        include the target object itself unless the ring must clear it (it usually should:
        pass the intruder so a too-small ring is reported). Raises :class:`PlanError`
        naming ``segment_id`` when no ring fits.
        """
        t0 = time.perf_counter()
        n = self.n_robots
        target = np.asarray(target_xy, dtype=float).reshape(2)
        robots = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
        if len(robots) < n:
            raise PlanError(
                f"{where(segment_id)}a ring of {n} needs {n} robots, the scene has {len(robots)}"
            )
        phases, slot_sets = feasible_ring_phases(
            target,
            radius_m,
            n,
            table_size=table_size,
            obstacles=obstacles,
            min_separation_m=self.min_separation_m,
            table_margin_m=self.table_margin_m,
            obstacle_clearance_m=self.obstacle_clearance_m,
            segment_id=segment_id,
            n_phase_samples=self.n_phase_samples,
        )
        best_cost, best_k, best_assignment = math.inf, 0, None
        for k in range(len(phases)):
            result = assign(travel_cost_matrix(robots, slot_sets[k]), segment_id=segment_id)
            if result.total_cost < best_cost:
                best_cost, best_k, best_assignment = result.total_cost, k, result
        assert best_assignment is not None
        phase, radius = float(phases[best_k]), float(radius_m)
        assignment = best_assignment.slot_of_robot
        refined = False
        step = 2.0 * math.pi / n / self.n_phase_samples
        answer = self._refine(
            robots[best_assignment.robot_of_slot],
            target,
            radius_m,
            phase,
            step,
            table_size,
            obstacles,
        )
        if answer is not None:
            new_phase, new_radius = answer
            slots = ring_slots(target, new_radius, np.array([new_phase]), n)[0]
            if self._slots_ok(slots, table_size, obstacles):
                result = assign(travel_cost_matrix(robots, slots), segment_id=segment_id)
                if result.total_cost <= best_cost + 1e-9:
                    phase, radius, assignment = new_phase, new_radius, result.slot_of_robot
                    best_cost, refined = result.total_cost, True
        # Report the phase within one period; slot j at the old phase is slot j + shift now.
        period = 2.0 * math.pi / n
        wrapped = float(np.mod(phase, period))
        shift = round((phase - wrapped) / period)
        assignment = np.where(assignment >= 0, np.mod(assignment + shift, n), -1)
        phase = wrapped
        slots = ring_slots(target, radius, np.array([phase]), n)[0]
        headings = np.arctan2(target[1] - slots[:, 1], target[0] - slots[:, 0])
        return RingPlan(
            slots=slots,
            headings=headings,
            assignment=np.asarray(assignment, dtype=int),
            phase=phase,
            radius_m=radius,
            total_travel_m=float(best_cost),
            solve_time_s=time.perf_counter() - t0,
            refined=refined,
        )

    def _slots_ok(
        self, slots: np.ndarray, table_size: tuple[float, float], obstacles: Sequence[Obstacle]
    ) -> bool:
        if not points_in_table(slots, table_size, self.table_margin_m - 1e-9).all():
            return False
        return all(
            (obstacle_distance(slots, o) >= self.obstacle_clearance_m - 1e-9).all()
            for o in obstacles
        )


_PLANNERS: dict[int, RingPlanner] = {}


def plan_ring(
    target_xy: np.ndarray,
    radius_m: float,
    robot_xy: np.ndarray,
    table_size: tuple[float, float] = DEFAULT_TABLE_SIZE_M,
    obstacles: Sequence[Obstacle] = (),
    segment_id: str = "",
    n_slots: int | None = None,
) -> RingPlan:
    """A ring of ``n_slots`` (default: every robot in ``robot_xy``) via a cached planner."""
    n = len(np.asarray(robot_xy).reshape(-1, 2)) if n_slots is None else n_slots
    planner = _PLANNERS.get(n)
    if planner is None:
        planner = _PLANNERS[n] = RingPlanner(n)
    return planner.solve(target_xy, radius_m, robot_xy, table_size, obstacles, segment_id)
