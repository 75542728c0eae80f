"""Where a long ``lfdc bench paper`` stands, without running anything: the parts kept in
``OUT/parts`` for the run's settings, those still to run with the training budget they may
take, and the learnings with a checkpoint (one stopped midway resumes from it).

A full run is several sessions of a 2-core machine; this is what says how far it is.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfdc.bench_paper.paper import PaperConfig, PlannedPart, planned_parts
from lfdc.bench_paper.parts import PARTS_DIR, PartStore


@dataclass(frozen=True)
class PartState:
    """A planned part and, once kept, where and when it was made."""

    planned: PlannedPart
    made: dict[str, Any] | None  # None: still to run

    @property
    def kept(self) -> bool:
        return self.made is not None


@dataclass(frozen=True)
class LearningCheckpoint:
    """A learning run's last checkpoint: how far it got and how much budget it spent."""

    folder: str
    env_steps: int
    wall_s: float


@dataclass(frozen=True)
class RunStatus:
    """Every planned part's state, the learnings' checkpoints, and the run's workers."""

    parts: list[PartState]
    checkpoints: list[LearningCheckpoint]
    workers: int

    @property
    def to_run(self) -> list[PlannedPart]:
        """The parts not kept yet, in the order the run takes them."""
        return [p.planned for p in self.parts if not p.kept]

    def training_left_s(self) -> float:
        """Wall clock the parts still to run may train for: one learning at a time, the
        baselines ``workers`` at a time (their trials, and the demos, come on top)."""
        alone = sum(p.training_s for p in self.to_run if not p.parallel)
        beside = [p.training_s for p in self.to_run if p.parallel]
        rounds = math.ceil(len(beside) / max(self.workers, 1))
        return alone + rounds * max(beside, default=0.0)


def run_status(cfg: PaperConfig) -> RunStatus:
    """The status of the run ``cfg`` describes (its folder, trials, budgets, seeds)."""
    store = PartStore(cfg.out / PARTS_DIR, cfg.settings(), made={}, resume=True)
    parts = []
    for planned in planned_parts(cfg):
        kept = store.get(planned.name)
        parts.append(PartState(planned, kept["resumed_from"] if kept is not None else None))
    return RunStatus(parts, _checkpoints(cfg.skills_dir), cfg.workers)


def _checkpoints(skills: Path) -> list[LearningCheckpoint]:
    from lfdc.skills_lib.learned.checkpoint import CHECKPOINT_DIR, CHECKPOINT_MANIFEST
    from lfdc.skills_lib.learned.learn_task import RUNS_DIR

    found = []
    for manifest in sorted((skills / RUNS_DIR).glob(f"*/{CHECKPOINT_DIR}/{CHECKPOINT_MANIFEST}")):
        try:
            doc = json.loads(manifest.read_text())
            found.append(
                LearningCheckpoint(
                    manifest.parents[1].name, int(doc["env_steps"]), float(doc["wall_s"])
                )
            )
        except (OSError, ValueError, KeyError, TypeError):
            continue  # a torn manifest: the learning itself refuses it, by name
    return found


__all__ = ["LearningCheckpoint", "PartState", "RunStatus", "run_status"]
