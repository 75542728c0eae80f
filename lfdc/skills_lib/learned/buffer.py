"""A replay buffer that mixes the demonstrations into every batch (RLPD's symmetric sampling).

The demos' transitions are kept apart from the online ones and each batch takes a fixed
fraction from them, so they keep their weight however full the online buffer gets (Ball et
al., 2023: half and half). Pickled whole with the checkpoint, demos included.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

from lfdc.skills_lib.learned.demos import DemoTransitions


class DemoMixReplayBuffer(ReplayBuffer):
    """SB3's :class:`ReplayBuffer` plus a demo set sampled at ``demo_fraction`` of a batch."""

    def __init__(self, *args: Any, demo_fraction: float = 0.5, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.demo_fraction = demo_fraction
        self.demo: DemoTransitions | None = None

    def set_demos(self, demo: DemoTransitions | None) -> None:
        """Use ``demo`` in every batch from now on (None: online data only)."""
        self.demo = demo if demo is not None and len(demo) > 0 else None

    def demo_count(self) -> int:
        return 0 if self.demo is None else len(self.demo)

    def sample(self, batch_size: int, env: Any = None) -> ReplayBufferSamples:
        online_size = self.buffer_size * self.n_envs if self.full else self.pos * self.n_envs
        n_demo = 0 if self.demo is None else round(batch_size * self.demo_fraction)
        n_demo = batch_size if online_size == 0 else n_demo
        online = super().sample(batch_size - n_demo, env) if n_demo < batch_size else None
        if n_demo == 0:
            assert online is not None
            return online
        assert self.demo is not None
        idx = np.random.randint(0, len(self.demo), size=n_demo)
        d = self.demo
        demo = ReplayBufferSamples(
            observations=self.to_torch(d.observations[idx]),
            actions=self.to_torch(d.actions[idx]),
            next_observations=self.to_torch(d.next_observations[idx]),
            dones=self.to_torch(d.dones[idx, None]),
            rewards=self.to_torch(d.rewards[idx, None]),
        )
        if online is None:
            return demo
        return ReplayBufferSamples(
            *(
                th.cat([getattr(online, f), getattr(demo, f)])
                for f in ("observations", "actions", "next_observations", "dones", "rewards")
            )
        )


__all__ = ["DemoMixReplayBuffer"]
