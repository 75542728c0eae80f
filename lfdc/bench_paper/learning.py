"""The contact rows of Tables I and II: learn the row's skill once per reward, then run it.

A transport or rotate row is compiled from its demo like every row. The extra demos the
learner reads (50, as in the paper) are recorded once per family; then the skill the task
file's ``learn:`` names is learned once per reward at one budget (``full`` is the method,
``naive`` the naive-SAC baseline with a hand-made dense reward and no prior, demos or
classifier, ``ik`` and ``classifier`` Table II's ablations), each through its own copy of the
task file into the run's skill store (so each gets its own version), and each copy is
evaluated on the row's scenes as ``lfdc eval`` would: approach, contact, the learned skill,
detach. A learning failure becomes that part's "cannot run" reason, not a crash of the run.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lfdc.skills_lib.registry import SkillRegistry

# Which reward each part of the tables learns with.
REWARD_OF_PART: dict[str, str] = {
    "method": "full",
    "baseline": "naive",
    "ik_only": "ik",
    "classifier_only": "classifier",
}
# The extra demos are recorded on seeds EXTRA_DEMO_SEED + i, never the compiled demo's.
EXTRA_DEMO_SEED = 10_000


@dataclass(frozen=True)
class LearnBudget:
    """What each contact skill gets: wall clock, trainer settings, extra demos."""

    budget_s: float
    demos: int
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"budget_s": self.budget_s, "demos": self.demos, "overrides": dict(self.overrides)}


# The paper's budget per task: 30 minutes of learning, 50 extra demos, and the settings
# bench/bench_learn.py measured (training scenes screened with the prior, the critic warmed
# up first, selection every 90 s); `lfdc learn`'s defaults leave screening off.
FULL_LEARN = LearnBudget(
    30 * 60.0, 50, {"hard_scenes": 150, "actor_warmup_steps": 1000, "select_every_s": 90.0}
)
# --quick: a step cap (the same steps on any machine, so the same skill and the same
# trials), one env, no policy selection: it exercises every part, it does not learn.
QUICK_LEARN = LearnBudget(
    600.0,
    3,
    {
        "max_steps": 300,
        "n_envs": 1,
        "vec": "dummy",
        "learning_starts": 100,
        "select_scenes": 0,
        "eval_scenes": 2,
    },
)


def record_extra_demos(family: str, count: int, folder: Path) -> Path:
    """``count`` successful demos of ``family`` in ``folder``, as ``lfdc demo record
    --count`` makes them (those already there are kept)."""
    from lfdc.sim.demonstrators.record import record_successful_demos

    folder.mkdir(parents=True, exist_ok=True)
    record_successful_demos(family, count, EXTRA_DEMO_SEED, None, folder, reuse=True)
    return folder


def registry_for(skills_dir: Path) -> SkillRegistry:
    """The apriori skills plus those learned into ``skills_dir``."""
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    return registry_with_store(SkillStore(skills_dir))


def learn_part(
    task_file: Path,
    reward: str,
    demos: Path,
    skills_dir: Path,
    budget: LearnBudget,
    seed: int,
    evaluate_task: Callable[[Path, SkillRegistry], dict[str, Any]],
) -> dict[str, Any]:
    """Learn ``task_file``'s skills with ``reward`` (into a copy of the file beside it, whose
    reference is updated), then evaluate that copy; a ``cannot run`` part on a user error."""
    from lfdc.bench_paper.parts import CANNOT_RUN
    from lfdc.errors import LfdcError
    from lfdc.skills_lib.learned.learn import CURVE_FILE, LearningInterrupted
    from lfdc.skills_lib.learned.learn_task import learn_task
    from lfdc.skills_lib.store import SkillStore

    copy = task_file.with_name(f"{task_file.stem}_{reward}_seed{seed}.yaml")
    shutil.copyfile(task_file, copy)
    t0 = time.perf_counter()
    try:
        records = learn_task(
            copy,
            demos,
            SkillStore(skills_dir),
            budget_s=budget.budget_s,
            reward=reward,
            seed=seed,
            overrides=budget.overrides,
        )
    except LearningInterrupted as exc:  # Ctrl-C stops the run, not just this part
        raise LearningInterrupted(
            f"{exc}; lfdc bench paper --resume keeps the parts already finished"
        ) from None
    except LfdcError as exc:
        return {"status": CANNOT_RUN, "reason": f"lfdc learn: {exc}", "success_rate": None}
    learned = [{"skill": r.ref, "reward": reward, **r.result.metrics()} for r in records]
    wall_s = round(time.perf_counter() - t0, 1)
    curves = skills_dir.parent / "curves"
    curves.mkdir(parents=True, exist_ok=True)
    for r, entry in zip(records, learned, strict=True):
        if (r.folder / CURVE_FILE).exists():
            curve = curves / f"{copy.stem}_{r.ref.replace('@', '_')}.csv"
            shutil.copyfile(r.folder / CURVE_FILE, curve)
            entry["curve_csv"] = str(curve.relative_to(skills_dir.parent))
    return {
        **evaluate_task(copy, registry_for(skills_dir)),
        "task_file": copy.name,
        "learned": learned,
        "learn_wall_s": wall_s,
    }


__all__ = [
    "FULL_LEARN",
    "QUICK_LEARN",
    "REWARD_OF_PART",
    "LearnBudget",
    "learn_part",
    "record_extra_demos",
    "registry_for",
]
