"""``lfdc learn``'s work: learn every missing skill a task file's ``learn:`` list names.

Per entry: the contact spec from its segment, the goal classifier C(I) when the reward uses
it (trained from the demo videos, stored with the skill; one per segment, demos and seed, so
``--reward full`` and ``--reward classifier`` on the same demos share it), SAC in a run
folder under the skills root that a rerun resumes, the skill stored under the first free
version, and the task file's references to it updated in place (comments kept).
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfdc.dsl.taskfile import load_task
from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.config import config_for_reward
from lfdc.skills_lib.learned.learn import LearnResult, Progress, train
from lfdc.skills_lib.learned.skill_folder import store_skill
from lfdc.skills_lib.learned.spec import (
    RewardMode,
    check_reward_mode,
    contact_spec,
    default_rotation_ok,
    learn_entries,
)
from lfdc.skills_lib.store import SkillStore

RUNS_DIR = (
    ".runs"  # under the store's root (never listed): one resumable run per skill and settings
)
COMPILED_DIR = "compiled"  # under RUNS_DIR: compiled demos, shared by every run
BUDGET = re.compile(r"^\s*(?P<n>\d+(?:\.\d+)?)\s*(?P<unit>h|m|min|s)?\s*$")
UNIT_S = {"h": 3600.0, "m": 60.0, "min": 60.0, "s": 1.0, None: 1.0}


@dataclass(frozen=True)
class LearnedSkillRecord:
    """One skill learned by :func:`learn_task`: where it went and how well it did."""

    ref: str
    folder: Path
    result: LearnResult


def parse_budget(text: str) -> float:
    """``'30m'``, ``'90s'``, ``'1.5h'`` or plain seconds -> seconds (a user error otherwise)."""
    match = BUDGET.match(text)
    if not match or float(match["n"]) <= 0:
        raise LfdcError(f"--budget: cannot read '{text}' (e.g. 30m, 90s, 1h)")
    return float(match["n"]) * UNIT_S[match["unit"]]


def _classifier_dir(
    demos: Path, task_path: Path, segment_id: str, seed: int, runs: Path, compiled: Path
) -> Path:
    """C(I)'s folder under ``runs``, trained unless one from the same segment (its goal),
    demo videos (their bytes) and seed is there."""
    from lfdc.skills_lib.learned.classifier_reward import _classifier_modules

    _classifier_modules()  # a clear message when the module is not there
    from lfdc.skills_lib.learned.goal_demo import demo_videos
    from lfdc.skills_lib.learned.goal_training import train_goal_classifier
    from lfdc.skills_lib.manifest import sha256_file

    task = load_task(task_path).task
    segment = next(s for s in task.segments if s.id == segment_id)
    key = hashlib.sha256(
        json.dumps(
            {
                "task": task.task,
                "segment": segment_id,
                "goal": segment.goal.model_dump(mode="json"),
                "seed": seed,
                "demos": sorted(sha256_file(v) for v in demo_videos(demos)),
            },
            sort_keys=True,
        ).encode()
    ).hexdigest()[:12]
    folder = runs / f"classifier-{key}"
    if not (folder / "classifier.json").exists():
        train_goal_classifier(demos, task, segment_id, seed=seed, compile_cache=compiled).save(
            folder
        )
    return folder


def learn_task(
    task_path: Path,
    demos: Path,
    store: SkillStore,
    *,
    skill: str | None = None,
    budget_s: float = 1800.0,
    reward: str = "full",
    seed: int = 0,
    on_progress: Callable[[str], Progress] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> list[LearnedSkillRecord]:
    """Learn the task's skills (or ``skill``), store them and update the task file.

    ``overrides`` replace :class:`~lfdc.skills_lib.learned.config.LearnConfig` settings
    (tests and benchmarks: tiny budgets, one env).
    """
    mode: RewardMode = check_reward_mode(reward)
    doc = load_task(task_path)
    records = []
    for entry in learn_entries(doc.task, skill):
        spec = contact_spec(doc.task, entry)
        if not default_rotation_ok(spec):
            raise LfdcError(f"segments[{spec.segment_id}]: rotate skills learn a half turn only")
        config = config_for_reward(mode, seed=seed, budget_s=budget_s, **(overrides or {}))
        name, _, version = entry.skill.partition("@")
        run_dir = store.root / RUNS_DIR / f"{name}-{config.run_key(spec.to_json())}"
        compiled = store.root / RUNS_DIR / COMPILED_DIR
        scorer_dir = None
        goal_type = next(s.goal.type for s in doc.task.segments if s.id == spec.segment_id)
        if mode in ("full", "classifier") and goal_type != "object_pose":
            raise LfdcError(
                f"--reward {mode}: the goal classifier C(I) learns object_pose goals; segment "
                f"'{spec.segment_id}' has a {goal_type} goal: learn it with --reward ik"
            )
        if mode in ("full", "classifier"):
            scorer_dir = _classifier_dir(
                demos, task_path, spec.segment_id, seed, store.root / RUNS_DIR, compiled
            )
        progress = on_progress(entry.skill) if on_progress is not None else None
        result = train(
            spec,
            config,
            run_dir,
            demos_dir=demos,
            scorer_dir=scorer_dir,
            on_progress=progress,
            compile_cache=compiled,
        )
        extra = {}
        if scorer_dir is not None:
            extra = {p.name: p for p in sorted(scorer_dir.iterdir()) if p.is_file()}
        stored = store_skill(result, store, name, int(version or 1), extra)
        if stored.ref != entry.skill:
            _update_references(doc, entry.skill, stored.ref)
        records.append(LearnedSkillRecord(stored.ref, stored.path, result))
    return records


def _update_references(doc: object, old: str, new: str) -> None:
    """Point the task's segments and learn entry at ``new`` (comments kept)."""
    task = doc.task  # type: ignore[attr-defined]
    for i, seg in enumerate(task.segments):
        if seg.skill == old:
            doc.set(("segments", i, "skill"), new)  # type: ignore[attr-defined]
    for i, entry in enumerate(task.learn):
        if entry.skill == old:
            doc.set(("learn", i, "skill"), new)  # type: ignore[attr-defined]
    doc.save()  # type: ignore[attr-defined]


__all__ = ["LearnedSkillRecord", "learn_task", "parse_budget"]
