"""Physical sanity of a task graph: numbers a schema accepts but no table top can mean.

A ring of radius 100 m around an intruder on a 0.8 m table, a role of a billion robots, a
demo robot listed twice or with id -1, a homography that maps the image to a line: each
validates as a type and fails (or hangs) later. These checks say so at the field, as the
other semantic checks do (:mod:`lfdc.dsl.checks` runs them). The table and robot limits are
the simulator's (``lfdc.sim.table``, ``lfdc.robot``), imported lazily so ``lfdc validate`` stays light.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from lfdc.dsl.graph import TaskGraph

if TYPE_CHECKING:
    from lfdc.dsl.diagnostics import Problem

# A tracked point (a robot against a wall, seen in the camera's margin) may lie a little
# off the table top; a feature vector longer than this many table diagonals is no point on it.
FEATURE_SLACK = 1.5
# Longest a segment may run before it counts as failed: 10 minutes simulated, 10x the
# longest demonstration's segment; a longer one would let `lfdc eval` run for hours.
MAX_SEGMENT_TIMEOUT_S = 600.0
# A pixel -> metre homography scales by ~1e-3 (cond ~1e3); past 1e8 it is near singular.
MAX_HOMOGRAPHY_CONDITION = 1e8
# |w| of the homography at an image corner below this: the corner maps to infinity.
MIN_HOMOGRAPHY_W = 1e-9


def sanity_problems(task: TaskGraph) -> Iterator[Problem]:
    """Every physical-sanity problem of ``task`` (in no particular order)."""
    for check in (_lengths, _timeouts, _robot_counts, _demo_robots, _empty_segments, _source):
        yield from check(task)
    yield from _family_goals(task)


def _problem(loc: tuple[int | str, ...], message: str) -> Problem:
    from lfdc.dsl.diagnostics import Problem

    return Problem(loc, message)


def _table() -> tuple[float, float]:
    """Width and height (m) of the table every scene family is generated on."""
    from lfdc.sim.table import TABLE_HEIGHT_M, TABLE_WIDTH_M

    return TABLE_WIDTH_M, TABLE_HEIGHT_M


def _length_fields(model: Any) -> Iterator[tuple[str, float]]:
    """(field name, length in m) of every ``*_m`` field of a model (a vector: its norm)."""
    for name in type(model).model_fields:
        value = getattr(model, name)
        if not name.endswith("_m") or value is None or isinstance(value, bool):
            continue
        if isinstance(value, tuple | list):
            yield name, math.hypot(*value)
        elif isinstance(value, int | float):
            yield name, abs(float(value))


def _lengths(task: TaskGraph) -> Iterator[Problem]:
    w, h = _table()
    diagonal = math.hypot(w, h)
    table = f"the {w:g} x {h:g} m table"
    for i, seg in enumerate(task.segments):
        goal = seg.goal
        for name, length in _length_fields(goal):
            limit = diagonal / 2 if name == "radius_m" else diagonal
            if length > limit:
                what = "a ring this wide does not fit on" if name == "radius_m" else "longer than"
                yield _problem(
                    ("segments", i, "goal", name),
                    f"{length:g} m: {what} {table} (at most {limit:g} m)",
                )
    for i, kp in enumerate(task.keypoints):
        for j, feat in enumerate(kp.features):
            for name, length in _length_fields(feat):
                if length > FEATURE_SLACK * diagonal:
                    yield _problem(
                        ("keypoints", i, "features", j, name),
                        f"{length:g} m: no point on {table} is this far",
                    )
    if task.compiled_with is not None:
        for name, length in _length_fields(task.compiled_with):
            if length > diagonal:
                yield _problem(("compiled_with", name), f"{length:g} m: longer than {table}")


def _timeouts(task: TaskGraph) -> Iterator[Problem]:
    for i, seg in enumerate(task.segments):
        if seg.timeout_s > MAX_SEGMENT_TIMEOUT_S:
            yield _problem(
                ("segments", i, "timeout_s"),
                f"{seg.timeout_s:g} s: longer than the {MAX_SEGMENT_TIMEOUT_S:g} s a segment may run",
            )


def _robot_counts(task: TaskGraph) -> Iterator[Problem]:
    from lfdc.robot import MAX_ROBOTS
    from lfdc.sim.families import FAMILIES

    most, where = MAX_ROBOTS, "the simulator"
    if task.family is not None and task.family in FAMILIES:
        family = FAMILIES.get(task.family)
        if family.max_robots < most:
            most, where = family.max_robots, f"a {family.name} scene"
    for i, role in enumerate(task.entities.roles):
        for bound in ("min", "max"):
            value = getattr(role.robots, bound)
            if value is not None and value > most:
                yield _problem(
                    ("entities", "roles", i, "robots", bound),
                    f"{value} robots: {where} holds at most {most}",
                )
    total = sum(r.robots.min for r in task.entities.roles)
    if total > most and all(r.robots.min <= most for r in task.entities.roles):
        yield _problem(
            ("entities", "roles"),
            f"the roles need {total} robots together; {where} holds at most {most}",
        )


def _demo_robots(task: TaskGraph) -> Iterator[Problem]:
    owner: dict[int, str] = {}
    for i, role in enumerate(task.entities.roles):
        for j, robot in enumerate(role.demo_robots):
            if robot in owner:
                also = "this role" if owner[robot] == role.id else f"role '{owner[robot]}'"
                yield _problem(
                    ("entities", "roles", i, "demo_robots", j),
                    f"demo robot {robot} is listed twice (also in {also})",
                )
            else:
                owner[robot] = role.id
    for i, kp in enumerate(task.keypoints):
        seen: set[int] = set()
        for j, feat in enumerate(kp.features):
            loc = ("keypoints", i, "features", j, "robot")
            if feat.robot in seen:
                yield _problem(loc, f"robot {feat.robot} has two feature records here")
            seen.add(feat.robot)
            if feat.robot not in owner:
                known = ", ".join(map(str, sorted(owner))) or "none"
                yield _problem(
                    loc,
                    f"robot {feat.robot} is no demo robot of any role (demo robots: {known})",
                )


def _empty_segments(task: TaskGraph) -> Iterator[Problem]:
    # A segment spans the demo from one keypoint to a later one; ending where it starts (the
    # same keypoint, or another at the same frame) it spans nothing. (An end before the start
    # is the time-order check's.)
    frame_of = {k.id: k.frame for k in task.keypoints}
    for i, seg in enumerate(task.segments):
        if seg.start not in frame_of or frame_of.get(seg.end) != frame_of[seg.start]:
            continue
        where = (
            f"starts and ends at keypoint '{seg.start}'"
            if seg.start == seg.end
            else f"starts at keypoint '{seg.start}' and ends at '{seg.end}', both"
        )
        yield _problem(
            ("segments", i, "end"),
            f"segment '{seg.id}' {where} at frame {frame_of[seg.start]}: it spans nothing; "
            "end it at a later keypoint",
        )


def _source(task: TaskGraph) -> Iterator[Problem]:
    source = task.source
    if source is None:
        return
    width, height = source.image_size
    if width < 1 or height < 1:
        yield _problem(("source", "image_size"), f"image size {width} x {height} px is empty")
        return
    import numpy as np

    hom = np.array(source.homography, dtype=float)
    corners = np.array([[0, 0, 1], [width, 0, 1], [width, height, 1], [0, height, 1]], float)
    w = corners @ hom[2]
    cond = float(np.linalg.cond(hom))
    if not math.isfinite(cond) or cond > MAX_HOMOGRAPHY_CONDITION:
        yield _problem(
            ("source", "homography"),
            f"not invertible or badly conditioned (condition number {cond:.3g}, "
            f"at most {MAX_HOMOGRAPHY_CONDITION:g}): no pixel -> table mapping",
        )
    elif np.any(np.abs(w) < MIN_HOMOGRAPHY_W) or len({bool(v > 0) for v in w}) > 1:
        yield _problem(
            ("source", "homography"),
            "maps part of the image to infinity (the table would lie behind the camera)",
        )
    for i, kp in enumerate(task.keypoints):
        if kp.frame > source.frame_count:
            yield _problem(
                ("keypoints", i, "frame"),
                f"frame {kp.frame} is past the demo's {source.frame_count} frames",
            )


def _family_goals(task: TaskGraph) -> Iterator[Problem]:
    """A family whose success check reads a goal's numbers needs a segment with that goal;
    a family whose scenes are about an intruder or a leader needs such an entity."""
    from lfdc.sim.families import FAMILIES

    if task.family is None or task.family not in FAMILIES:
        return  # no family, or an unknown one (reported by the family check)
    family = FAMILIES.get(task.family)
    if family.check_params:
        usable = [
            seg
            for seg in task.segments
            if seg.goal.type in family.check_params
            and all(
                getattr(seg.goal, f, None) is not None
                for f in family.check_params[seg.goal.type].values()
            )
        ]
        if not usable:
            wanted = " or ".join(
                f"{goal} (with {', '.join(fields.values())})"
                for goal, fields in family.check_params.items()
            )
            yield _problem(
                ("family",),
                f"a {family.name} task is judged on a {wanted} goal; no segment has one",
            )
    kind = family.reference_kind
    if kind is not None and not any(o.kind == kind for o in task.entities.objects):
        yield _problem(
            ("family",),
            f"{family.name} scenes are about an entity of kind '{kind}'; the task names none",
        )
