"""Where the prior fails: training scenes screened with the prior alone, for the residual.

The env is cheap (well under a millisecond a control tick) and a gradient step is not, and
a good prior succeeds on most scenes: uniform scenes spend almost every update where there
is nothing left to learn. The trainer therefore plays the prior alone on ``count`` training
scenes first, and the residual trains on a mix that over-samples the ones it failed
(prioritised level replay in spirit: Jiang et al., 2021); the policy kept is the one that
does best on other screened scenes, failed and passed alike, never on evaluation scenes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdc.sim.generate import TRAIN_SEED_BASE, TRAIN_SEED_SPAN
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.spec import ContactSpec

SELECT_EASY_RATIO = 2  # selection scenes: this many the prior passed per one it failed


@dataclass(frozen=True)
class ScreenedScenes:
    """Training scene seeds split by the prior's outcome, for training and for selection."""

    train_hard: tuple[int, ...]
    select_hard: tuple[int, ...]
    select_easy: tuple[int, ...]
    screened: int

    @property
    def select(self) -> list[int]:
        return [*self.select_hard, *self.select_easy]

    def to_json(self) -> dict[str, int]:
        return {
            "screened": self.screened,
            "prior_failed": len(self.train_hard) + len(self.select_hard),
            "train_hard": len(self.train_hard),
            "select_hard": len(self.select_hard),
            "select_easy": len(self.select_easy),
        }


def prior_succeeds(env: ContactEnv, scene_seed: int) -> bool:
    """One episode of the prior alone (zero residual) on ``scene_seed``."""
    env.reset(options={"scene_seed": scene_seed})
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    while True:
        _, _, term, trunc, info = env.step(zero)
        if term or trunc:
            return bool(info.get("is_success", False))


def screen_scenes(spec: ContactSpec, count: int, seed: int) -> ScreenedScenes:
    """Play the prior on ``count`` training scenes (drawn from ``seed``); half the failed
    ones train, the other half and twice as many passed ones select."""
    rng = np.random.default_rng([seed, 2718])
    seeds = TRAIN_SEED_BASE + rng.choice(TRAIN_SEED_SPAN, size=count, replace=False)
    env = ContactEnv(spec, reward="ik", prior=True)
    hard, easy = [], []
    for s in (int(v) for v in seeds):
        (easy if prior_succeeds(env, s) else hard).append(s)
    select_hard = hard[1::2]
    return ScreenedScenes(
        train_hard=tuple(hard[0::2]),
        select_hard=tuple(select_hard),
        select_easy=tuple(easy[: SELECT_EASY_RATIO * max(1, len(select_hard))]),
        screened=count,
    )


__all__ = ["ScreenedScenes", "prior_succeeds", "screen_scenes"]
