"""Planners that turn a goal and the current scene into robot targets.

Plain functions and classes over numpy arrays (table frame, SI units), independent of the
task-file models so the executor can call them with whatever it has:

* :class:`RingPlanner` / :func:`plan_ring` - evenly spaced ring around a target (intruder
  attack);
* :class:`LinePlanner` / :func:`plan_line` - single file behind a moving leader;
* :func:`plan_push_contacts` / :func:`plan_rotate_contacts` - where pushers touch an object;
* :func:`plan_approach_path` - waypoints around objects a robot must not bump.

Infeasible goals raise :class:`lfdc.errors.PlanError` naming the segment.
"""

from lfdc.runtime.planner.approach import path_length_m, plan_approach_path
from lfdc.runtime.planner.contact import ContactPlan, plan_push_contacts, plan_rotate_contacts
from lfdc.runtime.planner.feasibility import feasible_ring_phases, max_ring_size
from lfdc.runtime.planner.geometry import (
    DEFAULT_TABLE_SIZE_M,
    ROBOT_RADIUS_M,
    Disc,
    Footprint,
    Obstacle,
    Polygon,
    box,
    footprint_for,
    triangle,
)
from lfdc.runtime.planner.line import LinePlan, LinePlanner, ideal_line, plan_line
from lfdc.runtime.planner.ring import RingPlan, RingPlanner, plan_ring

__all__ = [
    "DEFAULT_TABLE_SIZE_M",
    "ROBOT_RADIUS_M",
    "ContactPlan",
    "Disc",
    "Footprint",
    "LinePlan",
    "LinePlanner",
    "Obstacle",
    "Polygon",
    "RingPlan",
    "RingPlanner",
    "box",
    "feasible_ring_phases",
    "footprint_for",
    "ideal_line",
    "max_ring_size",
    "path_length_m",
    "plan_approach_path",
    "plan_line",
    "plan_push_contacts",
    "plan_ring",
    "plan_rotate_contacts",
    "triangle",
]
