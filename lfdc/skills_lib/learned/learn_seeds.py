"""``lfdc learn --seeds``: one training run per seed, each a job of the execution backend.

A job gets the task file's text and the demo videos as bytes (through Ray's object store on
a cluster), learns in a temporary store of the machine it runs on (:func:`learn_task`, with
that seed) and sends back each learned skill as an exported archive. Here every archive is
imported into the user's store under its own version, and the task file is pointed at the
seed whose skill did best on its held-out scenes (the first listed seed on a tie).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.backend import Backend, run_jobs
from lfdc.skills_lib.learned.learn_task import _update_references, learn_task
from lfdc.skills_lib.learned.spec import learn_entries
from lfdc.skills_lib.store import SkillStore

# Demo folders hold each video's ground truth beside it; the learner never reads it.
TRUTH_SUFFIX = ".truth.json"


@dataclass(frozen=True)
class SeedRecord:
    """One seed's learned skill, as stored here."""

    seed: int
    asked: str  # the learn: entry's reference (transport@1)
    ref: str  # where it was stored (transport@3)
    folder: Path
    metrics: dict[str, Any]

    @property
    def success_rate(self) -> float:
        return float(self.metrics.get("eval", {}).get("success_rate", 0.0))


def seed_job(
    task_name: str,
    task_text: str,
    demo_files: Mapping[str, bytes],
    skill: str | None,
    budget_s: float,
    reward: str,
    overrides: Mapping[str, Any],
    seed: int,
) -> list[tuple[str, bytes, dict[str, Any]]]:
    """Learn the task's skills with ``seed`` on this machine: ``(asked ref, archive bytes,
    metrics)`` per skill."""
    with tempfile.TemporaryDirectory(prefix="lfdc_learn_seed_") as tmp:
        root = Path(tmp)
        task_path = root / task_name
        task_path.write_text(task_text)
        asked = [e.skill for e in learn_entries(load_task(task_path).task, skill)]
        demos = root / "demos"
        demos.mkdir()
        for name, data in demo_files.items():
            (demos / name).write_bytes(data)
        store = SkillStore(root / "store", shipped=False)
        records = learn_task(
            task_path, demos, store, skill=skill, budget_s=budget_s, reward=reward, seed=seed,
            overrides=overrides,
        )  # fmt: skip
        out = []
        for entry, rec in zip(asked, records, strict=True):
            tar = store.export(rec.ref, root / f"{rec.ref}.tar.gz")
            out.append((entry, tar.read_bytes(), rec.result.metrics()))
        return out


def learn_seeds(
    task_path: Path,
    demos: Path,
    store: SkillStore,
    *,
    seeds: Sequence[int],
    backend: Backend,
    skill: str | None = None,
    budget_s: float = 1800.0,
    reward: str = "full",
    overrides: Mapping[str, Any] | None = None,
    on_seed: Callable[[int], None] | None = None,
) -> tuple[list[SeedRecord], int]:
    """Every seed's skills, stored; the task file points at the best seed's. Also returns
    how many runs were rerun after a lost worker."""
    demo_files = {
        p.name: p.read_bytes()
        for p in sorted(demos.iterdir())
        if p.is_file() and not p.name.endswith(TRUTH_SUFFIX)
    }
    shared = (task_path.name, task_path.read_text(), demo_files, skill, budget_s, reward,
              dict(overrides or {}))  # fmt: skip
    outcome = run_jobs(
        seed_job,
        [(seed,) for seed in seeds],
        shared=shared,
        backend=backend,
        on_result=None if on_seed is None else lambda i, _r: on_seed(seeds[i]),
    )
    records = []
    with tempfile.TemporaryDirectory(prefix="lfdc_learn_import_") as tmp:
        for seed, runs in zip(seeds, outcome.results, strict=True):
            for k, (asked, data, metrics) in enumerate(runs):
                tar = Path(tmp) / f"{seed}_{k}.tar.gz"
                tar.write_bytes(data)
                stored = store.import_(tar, new_version=True)
                records.append(SeedRecord(seed, asked, stored.ref, stored.path, metrics))
    doc = load_task(task_path)
    for asked in dict.fromkeys(r.asked for r in records):
        best = max((r for r in records if r.asked == asked), key=lambda r: r.success_rate)
        if best.ref != asked:
            _update_references(doc, asked, best.ref)
    return records, outcome.retried


__all__ = ["SeedRecord", "learn_seeds", "seed_job"]
