"""SB3's SAC with a critic warm-up: the actor and the entropy weight hold still at first.

A residual policy starts as the prior (its heads output about zero). Early actor updates
follow a critic that has seen a few hundred transitions and walk the policy away from the
prior before Q means anything; holding the actor (and the entropy weight) at learning rate 0
for the first ``actor_warmup_steps`` gradient steps lets the critic learn the prior's value
from the demos and the first episodes first (the warm-up of residual and offline-to-online
RL: Johannink et al. 2019, RLPD, SERL).
"""

from __future__ import annotations

from typing import Any

from stable_baselines3 import SAC


class WarmupSAC(SAC):
    """:class:`SAC` whose actor and entropy weight do not move for ``actor_warmup_steps``."""

    def __init__(self, *args: Any, actor_warmup_steps: int = 0, **kwargs: Any) -> None:
        self.actor_warmup_steps = actor_warmup_steps
        super().__init__(*args, **kwargs)

    def _update_learning_rate(self, optimizers: Any) -> None:
        super()._update_learning_rate(optimizers)
        if self._n_updates >= self.actor_warmup_steps:
            return
        held = [self.actor.optimizer]
        if self.ent_coef_optimizer is not None:
            held.append(self.ent_coef_optimizer)
        for optimizer in held:
            for group in optimizer.param_groups:
                group["lr"] = 0.0


__all__ = ["WarmupSAC"]
