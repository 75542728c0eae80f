"""Success rates on held-out scenes: a learned policy, and the prior alone on the same scenes.

Each trial is one episode of the contact env from contact, judged by the family's own
success check. Evaluation scenes are ``seed + i`` for small seeds, never a training scene
(those are drawn from :data:`~lfdc.skills_lib.learned.env.TRAIN_SEED_BASE` up).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.env import TRAIN_SEED_BASE, ContactEnv

Policy = Callable[[np.ndarray], np.ndarray]  # observation -> action (deterministic)
EVAL_SEED_BASE = 800_000  # the trainer's own check after learning (bench uses others)
VALIDATION_SEED_BASE = 850_000  # picking the best policy while learning


@dataclass(frozen=True)
class EvalResult:
    """Successes over the scenes, with each trial's seed, outcome and reason."""

    successes: int
    trials: int
    mean_return: float
    per_trial: list[dict[str, Any]] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "success_rate": round(self.success_rate, 4),
            "successes": self.successes,
            "trials": self.trials,
            "mean_return": round(self.mean_return, 4),
        }


def evaluate(
    env: ContactEnv, policy: Policy | None, seeds: list[int], *, allow_training: bool = False
) -> EvalResult:
    """Run one episode per scene seed; ``policy`` None plays zero actions (the prior alone
    when ``env`` has the prior on). Training scenes only with ``allow_training`` (choosing
    the policy to keep among screened training scenes, never for a reported score)."""
    if not allow_training and any(s >= TRAIN_SEED_BASE for s in seeds):
        raise LfdcError(f"evaluation seeds must be below the training range {TRAIN_SEED_BASE}")
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    wins, returns, rows = 0, [], []
    for seed in seeds:
        obs, _ = env.reset(options={"scene_seed": seed})
        done, total, info = False, 0.0, {}
        while not done:
            action = zero if policy is None else policy(obs)
            obs, reward, term, trunc, info = env.step(action)
            total += reward
            done = term or trunc
        success = bool(info.get("is_success", False))
        wins += success
        returns.append(total)
        rows.append({"scene_seed": seed, "success": success, "reason": info.get("verdict", "")})
    return EvalResult(wins, len(seeds), float(np.mean(returns)) if returns else 0.0, rows)


def sb3_policy(model: Any) -> Policy:
    """A deterministic observation -> action function of an SB3 model or policy."""

    def act(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(obs, deterministic=True)
        return np.asarray(action, dtype=np.float32)

    return act


__all__ = [
    "EVAL_SEED_BASE",
    "VALIDATION_SEED_BASE",
    "EvalResult",
    "Policy",
    "evaluate",
    "sb3_policy",
]
