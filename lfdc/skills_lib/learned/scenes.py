"""Where the prior fails: training scenes screened with the prior alone, for the residual.

The env is cheap (well under a millisecond a control tick) and a gradient step is not, and
a good prior succeeds on most scenes: uniform scenes spend almost every update where there
is nothing left to learn. The trainer therefore plays the prior alone on ``count`` training
scenes first, and the residual trains on a mix that over-samples the ones it failed
(prioritised level replay in spirit: Jiang et al., 2021); the policy kept is the one that
does best on other screened scenes, never on evaluation scenes. Those selection scenes are
a plain sample of the screened ones, failed and passed in their natural proportion: an
earlier split of one failed to two passed scenes picked a policy that traded the common
scenes for the rare hard ones (transport, 11 minutes: 24/30 against the prior's 27/30).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdc.sim.generate import TRAIN_SEED_BASE, TRAIN_SEED_SPAN
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.spec import ContactSpec

SELECT_SCENES = 40  # screened scenes (not trained on) that pick the policy to keep


@dataclass(frozen=True)
class ScreenedScenes:
    """Training scene seeds split by the prior's outcome, for training and for selection."""

    train_hard: tuple[int, ...]
    select_hard: tuple[int, ...]
    select_easy: tuple[int, ...]
    screened: int
    prior_failed: int

    @property
    def select(self) -> list[int]:
        return [*self.select_hard, *self.select_easy]

    def to_json(self) -> dict[str, int]:
        return {
            "screened": self.screened,
            "prior_failed": self.prior_failed,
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


def screen_scenes(
    spec: ContactSpec, count: int, seed: int, select: int = SELECT_SCENES
) -> ScreenedScenes:
    """Play the prior on ``count`` training scenes (drawn from ``seed``); every other failed
    one trains, and the first ``select`` of the rest, in the order drawn, select."""
    rng = np.random.default_rng([seed, 2718])
    seeds = [
        int(v) for v in TRAIN_SEED_BASE + rng.choice(TRAIN_SEED_SPAN, size=count, replace=False)
    ]
    env = ContactEnv(spec, reward="ik", prior=True)
    passed = {s: prior_succeeds(env, s) for s in seeds}
    train_hard = [s for s in seeds if not passed[s]][0::2]
    chosen = [s for s in seeds if s not in train_hard][:select]
    return ScreenedScenes(
        train_hard=tuple(train_hard),
        select_hard=tuple(s for s in chosen if not passed[s]),
        select_easy=tuple(s for s in chosen if passed[s]),
        screened=count,
        prior_failed=sum(not ok for ok in passed.values()),
    )


__all__ = ["ScreenedScenes", "prior_succeeds", "screen_scenes"]
