"""``lfdc sweep``: one task file's parameters on a grid, every point evaluated the same way.

Each ``--set PATH=V1,V2`` names a value in the task file by its path (``segments.s_encircle.
goal.radius_m``: a list item by its ``id`` or its index); each point of the grid (the
product of every ``--set`` and ``--robots``) is the task file edited through its document
(comments and key order kept), re-validated, and evaluated on the same scenes: trial ``i``
of every point uses scene seed ``seed + i``, so the points differ only by their edits. All
points' trials go to one :func:`~lfdc.runtime.backend.run_jobs` run, so a cluster is kept
busy across the whole grid.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.taskfile import TaskDocument, load_task
from lfdc.errors import LfdcError, TaskFileError
from lfdc.runtime.backend import Backend, run_jobs
from lfdc.runtime.camera_sensing import SensingKind
from lfdc.runtime.evaluate import SEED_DERIVATION, trial_job
from lfdc.runtime.trial import TrialResult, task_family
from lfdc.sim.scene import FaultKind
from lfdc.skills_lib.portable import pack_registry
from lfdc.skills_lib.registry import SkillRegistry
from lfdc.suggest import did_you_mean

SWEEP_FORMAT = "lfdc-sweep/1"
Path_ = tuple[int | str, ...]


@dataclass(frozen=True)
class Axis:
    """One ``--set``: a dotted path in the task file and the values it takes."""

    path: str
    values: tuple[Any, ...]


def parse_set(text: str) -> Axis:
    """``'segments.s_x.goal.radius_m=0.10,0.14'`` -> an :class:`Axis` (values read as YAML
    scalars: numbers, booleans, strings)."""
    from ruamel.yaml import YAML

    path, sep, values = text.partition("=")
    if not sep or not path.strip() or not values.strip():
        raise LfdcError(f"--set {text}: write PATH=VALUE[,VALUE...]")
    reader = YAML(typ="safe", pure=True)
    parsed = []
    for raw in values.split(","):
        try:
            parsed.append(reader.load(raw.strip()))
        except Exception as exc:  # ruamel's errors have no common base worth naming
            raise LfdcError(f"--set {text}: cannot read value '{raw}': {exc}") from None
    return Axis(path.strip(), tuple(parsed))


def resolve(doc: TaskDocument, dotted: str) -> Path_:
    """The document location of ``dotted``: list items by ``id`` or index; the last part
    may be a key not written yet (an optional field)."""
    node: Any = doc.tree
    loc: list[int | str] = []
    parts = dotted.split(".")
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[:depth]) or "the top level"
        if isinstance(node, list):
            ids = [item.get("id") for item in node if hasattr(item, "get")]
            if part.isdigit() and int(part) < len(node):
                key: int | str = int(part)
            elif part in ids:
                key = ids.index(part)
            else:
                hint = did_you_mean(part, [str(i) for i in ids if i is not None])
                raise LfdcError(f"{doc.path}: --set {dotted}: no item '{part}' in {where}{hint}")
        elif hasattr(node, "keys"):
            if part not in node and not last:
                hint = did_you_mean(part, [str(k) for k in node])
                raise LfdcError(f"{doc.path}: --set {dotted}: no '{part}' in {where}{hint}")
            key = part
        else:
            raise LfdcError(f"{doc.path}: --set {dotted}: {where} is a value, not a mapping")
        loc.append(key)
        if not last:
            node = node[key]
    return tuple(loc)


@dataclass(frozen=True)
class GridPoint:
    """One edited, checked task file and the robot count it runs with."""

    values: dict[str, Any]
    robots: int | None
    doc: TaskDocument

    @property
    def task(self) -> TaskGraph:
        return self.doc.task


def build_grid(
    task_file: Path,
    axes: Sequence[Axis],
    robots: Sequence[int | None],
    registry: SkillRegistry | None = None,
) -> list[GridPoint]:
    """Every point of the grid, each edited and checked (a bad path or value: one located
    error naming the point, before any trial runs)."""
    points = []
    for combo in itertools.product(*(a.values for a in axes), robots or [None]):
        values = dict(zip((a.path for a in axes), combo[:-1], strict=True))
        doc = load_task(task_file)
        for path, value in values.items():
            try:
                doc.set(resolve(doc, path), value)
            except TaskFileError as exc:
                raise TaskFileError(
                    [f"{d} (--set {path}={value})" for d in exc.diagnostics]
                ) from None
        problems = doc.problems(registry)
        if problems:
            raise TaskFileError([f"{d} (with {_label(values)})" for d in problems])
        points.append(GridPoint(values, combo[-1], doc))
    return points


def _label(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items()) or "no edits"


def sweep_job(
    tasks: tuple[TaskGraph, ...],
    family: str,
    registry: SkillRegistry | None,
    sensing: SensingKind,
    faults: tuple[FaultKind, ...],
    variants: bool,
    point: int,
    robots: int | None,
    seed: int,
    index: int,
) -> TrialResult:
    """Trial ``index`` of grid point ``point`` (one job of :func:`run_jobs`)."""
    return trial_job(tasks[point], family, robots, registry, sensing, faults, variants, seed, index)


def run_sweep(
    points: Sequence[GridPoint],
    *,
    trials: int,
    seed: int,
    backend: Backend,
    registry: SkillRegistry | None = None,
    sensing: SensingKind = "camera",
    faults: tuple[FaultKind, ...] = (),
    variants: bool = False,
    on_result: Callable[[TrialResult], None] | None = None,
) -> dict[str, Any]:
    """Evaluate every point on the same ``trials`` scenes; the results document."""
    t0 = time.perf_counter()
    tasks = tuple(p.task for p in points)
    family = task_family(tasks[0]).name
    refs = {seg.skill for t in tasks for seg in t.segments}
    shipped = registry
    if backend.kind == "ray" and registry is not None:  # learned skills travel with the jobs
        shipped = pack_registry(registry, refs)
    jobs = [(k, p.robots, seed, i) for k, p in enumerate(points) for i in range(trials)]
    outcome = run_jobs(
        sweep_job,
        jobs,
        shared=(tasks, family, shipped, sensing, faults, variants),
        backend=backend,
        on_result=None if on_result is None else lambda _i, r: on_result(r),
    )
    rows = []
    for k, point in enumerate(points):
        mine = outcome.results[k * trials : (k + 1) * trials]
        successes = sum(t.outcome == "success" for t in mine)
        rows.append(
            {
                "values": point.values,
                "robots": point.robots,
                "successes": successes,
                "success_rate": round(successes / trials, 4),
                "mean_sim_time_s": round(sum(t.sim_time_s for t in mine) / trials, 3),
                "trials": [t.to_json() for t in mine],
            }
        )
    return {
        "format": SWEEP_FORMAT,
        "family": family,
        "seed": seed,
        "trials_per_point": trials,
        "seed_derivation": f"every point: {SEED_DERIVATION}",
        "sensing": sensing,
        "faults": list(faults),
        "variants": variants,
        **outcome.to_json(),
        "wall_s": round(time.perf_counter() - t0, 2),
        "points": rows,
    }


__all__ = ["Axis", "GridPoint", "build_grid", "parse_set", "resolve", "run_sweep", "sweep_job"]
