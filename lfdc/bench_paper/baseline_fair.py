"""The naive-SAC baseline given a fair chance, for ``lfdc bench paper``.

Fair means: the method's learning budget in wall-clock time (30 minutes per task, also on
the behaviour tasks where the method learns nothing), the rewards a careful engineer would
write (the ring's even spacing, the leader's path in the observation), and three training
seeds with their spread. ``--quick`` keeps the configuration and shrinks the budget only.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

# The method's learning budget per contact task (issue 21), given to the baseline on every row.
FAIR_WALL_BUDGET_S = 30 * 60.0
# A step cap far above what 30 minutes reach at ~120-370 env steps/s (FINDINGS.md), so
# the wall-clock budget is what stops training.
FAIR_MAX_STEPS = 2_000_000
TRAIN_SEEDS: tuple[int, ...] = (0, 1, 2)
# Even-gap weight of the ring reward (RewardWeights.gap, rad of mean gap error): of the
# order of the distance term's cost for a ring 2 cm off.
FAIR_GAP_WEIGHT = 1.0
# --quick: seconds and steps per training run, enough to exercise every part, not to learn.
QUICK_WALL_BUDGET_S = 15.0
QUICK_MAX_STEPS = 300
QUICK_LEARNING_STARTS = 100


@dataclass(frozen=True)
class FairBudget:
    """How long each baseline training run may take."""

    wall_budget_s: float
    max_steps: int
    learning_starts: int | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "wall_budget_s": self.wall_budget_s,
            "max_steps": self.max_steps,
            "learning_starts": self.learning_starts,
        }


FULL_BUDGET = FairBudget(FAIR_WALL_BUDGET_S, FAIR_MAX_STEPS)
QUICK_BUDGET = FairBudget(QUICK_WALL_BUDGET_S, QUICK_MAX_STEPS, QUICK_LEARNING_STARTS)


def train_and_eval(
    family: str,
    robots: int,
    train_seed: int,
    eval_seed: int,
    trials: int,
    budget: FairBudget,
    models_dir: str | None = None,
) -> dict[str, Any]:
    """Train one fair baseline (in a worker process or on a cluster node) and evaluate it on
    the row's scenes; the model goes to ``models_dir``, else a temporary folder of the
    machine it trains on (the results hold what it did)."""
    if models_dir is None:
        with tempfile.TemporaryDirectory(prefix="lfdc_baseline_") as tmp:
            return train_and_eval(family, robots, train_seed, eval_seed, trials, budget, tmp)
    from lfdc.runtime.baseline.rewards import RewardWeights
    from lfdc.runtime.baseline.train import TrainConfig, evaluate_baseline, train_baseline

    extra = {} if budget.learning_starts is None else {"learning_starts": budget.learning_starts}
    config = TrainConfig(
        family,
        robots,
        budget.max_steps,
        seed=train_seed,
        wall_budget_s=budget.wall_budget_s,
        path_observation=family == "leader_follower",
        **extra,
    )
    gap = FAIR_GAP_WEIGHT if family == "intruder_attack" else 0.0
    path = Path(models_dir) / f"baseline_{family}_{robots}_seed{train_seed}.zip"
    t0 = time.perf_counter()
    manifest = train_baseline(config, path, weights=RewardWeights(gap=gap))
    report = evaluate_baseline(path, trials=trials, seed=eval_seed)
    return {
        "train_seed": train_seed,
        "sb3_hyperparameters": manifest.config.to_json(),
        "reward_weights": manifest.weights.to_json(),
        "budget_used": manifest.to_json()["budget"],
        "train_success_rate": round(manifest.train_success_rate, 4),
        "success_rate": round(report.success_rate, 4),
        "successes": report.successes,
        "wall_s": round(time.perf_counter() - t0, 2),
        "trials": [t.to_json() for t in report.trials],
    }


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """A row's baseline: the mean success rate over training seeds and its spread."""
    rates = [r["success_rate"] for r in runs]
    return {
        "status": "ran",
        "success_rate": round(statistics.fmean(rates), 4),
        "spread": {
            "min": min(rates),
            "max": max(rates),
            "stdev": round(statistics.stdev(rates), 4) if len(rates) > 1 else 0.0,
            "per_seed": rates,
        },
        "seeds": runs,
    }
