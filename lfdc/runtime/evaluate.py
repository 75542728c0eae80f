"""``lfdc eval``: many randomised trials of one task, in parallel, with a success rate.

Trial ``i`` of an evaluation with seed ``s`` runs on ``evaluation_scene(family, s + i,
robots)`` (with ``variants``, its family's harder variant: a moving intruder in half the
intruder scenes); the scene seed alone decides the trial (the simulator, the camera and
the planners are deterministic, faults are drawn from it), so any trial can be re-run
alone with ``lfdc run task.yaml --seed s+i`` and the same ``--sensing``, ``--faults`` and
``--variants``.
Trials run through :mod:`lfdc.runtime.backend`: worker processes, one per core by default,
or a Ray cluster; results are sorted by trial index, so the report does not depend on where
or on how many workers they ran.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfdc.dsl.graph import TaskGraph
from lfdc.files import atomic_write_text
from lfdc.runtime.backend import Backend, run_jobs
from lfdc.runtime.camera_sensing import SensingKind
from lfdc.runtime.trial import TrialResult, run_trial, task_family
from lfdc.sim.generate import evaluation_scene
from lfdc.sim.scene import FaultKind
from lfdc.skills_lib.portable import pack_registry, unpack_registry
from lfdc.skills_lib.registry import SkillRegistry

SEED_DERIVATION = (
    "trial i uses scene seed = seed + i; with variants, its family's evaluation variant"
    " (intruder attack: a moving intruder in half the scenes) is drawn from that scene seed"
)


def trial_seed(seed: int, index: int) -> int:
    """The scene seed of trial ``index`` (see :data:`SEED_DERIVATION`)."""
    return seed + index


@dataclass(frozen=True)
class EvalReport:
    """An evaluation's outcome: the success rate and one record per trial."""

    task: str
    family: str
    seed: int
    robots: int | None
    trials: list[TrialResult]
    wall_s: float
    workers: int
    task_file: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def successes(self) -> int:
        return sum(t.outcome == "success" for t in self.trials)

    @property
    def success_rate(self) -> float:
        """Fraction of trials (0 to 1) that succeeded."""
        return self.successes / len(self.trials) if self.trials else 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "task_file": self.task_file,
            "family": self.family,
            "seed": self.seed,
            "seed_derivation": SEED_DERIVATION,
            "robots": self.robots,
            "n_trials": len(self.trials),
            "successes": self.successes,
            "success_rate": round(self.success_rate, 4),
            "wall_s": round(self.wall_s, 2),
            "workers": self.workers,
            **self.extra,
            "trials": [t.to_json() for t in self.trials],
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the JSON atomically."""
        atomic_write_text(path, json.dumps(self.to_json(), indent=2) + "\n")
        return Path(path)


def trial_job(
    task: TaskGraph,
    family: str,
    robots: int | None,
    registry: SkillRegistry | None,
    sensing: SensingKind,
    faults: tuple[FaultKind, ...],
    variants: bool,
    seed: int,
    index: int,
) -> TrialResult:
    """Trial ``index`` of an evaluation with ``seed``: one job of :func:`run_jobs` (the
    arguments before ``seed`` are shared by every trial)."""
    scene_seed = trial_seed(seed, index)
    registry = unpack_registry(registry)
    try:
        scene = evaluation_scene(family, scene_seed, robots, variants=variants)
    except Exception as exc:  # a scene that cannot be generated is this trial's error
        return TrialResult(index, scene_seed, robots or 0, "error", f"scene: {exc}", 0.0, 0.0)
    return run_trial(task, scene, index=index, registry=registry, sensing=sensing, faults=faults)


def portable(task: TaskGraph, registry: SkillRegistry | None, backend: Backend) -> Any:
    """The registry as it travels: on a cluster, with the task's learned skills' files."""
    if registry is None or backend.kind == "pool":
        return registry
    return pack_registry(registry, [seg.skill for seg in task.segments])


def evaluate(
    task: TaskGraph,
    *,
    trials: int = 30,
    seed: int = 0,
    robots: int | None = None,
    workers: int | None = None,
    task_file: str = "",
    on_result: Callable[[TrialResult], None] | None = None,
    registry: SkillRegistry | None = None,
    sensing: SensingKind = "camera",
    faults: tuple[FaultKind, ...] = (),
    variants: bool = False,
    backend: Backend | None = None,
) -> EvalReport:
    """Run ``trials`` randomised trials of ``task`` on scenes of its family, acting on
    ``sensing`` and with ``faults`` drawn per trial from its scene seed; ``variants`` adds
    the family's harder evaluation scenes (a moving intruder in half the intruder scenes).
    ``backend`` says where they run (default: a pool of ``workers`` processes)."""
    backend = backend or Backend(workers=workers)
    family = task_family(task).name
    t0 = time.perf_counter()
    shared = (task, family, robots, portable(task, registry, backend), sensing, faults, variants)
    outcome = run_jobs(
        trial_job,
        [(seed, i) for i in range(trials)],
        shared=shared,
        backend=backend,
        on_result=None if on_result is None else lambda _i, r: on_result(r),
    )
    where = outcome.to_json()
    del where["workers"]
    return EvalReport(
        task=task.task,
        family=family,
        seed=seed,
        robots=robots,
        trials=outcome.results,
        wall_s=time.perf_counter() - t0,
        workers=outcome.workers,
        task_file=task_file,
        extra={"sensing": sensing, "faults": list(faults), "variants": variants, **where},
    )


__all__ = ["SEED_DERIVATION", "EvalReport", "evaluate", "trial_job", "trial_seed"]
