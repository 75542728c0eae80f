"""How a contact skill is learned: every choice the trainer makes, in one record.

The defaults are the choices kept after measuring (``bench/bench_learn.py``, commit
messages): a residual over the PD prior, the demos in every batch (RLPD), two envs on the
two cores. ``--reward naive`` is the paper's naive-SAC baseline: no prior, no demos.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any, Literal

from lfdc.skills_lib.learned.env import DEFAULT_RESIDUAL_SCALE
from lfdc.skills_lib.learned.spec import RewardMode

VecKind = Literal["subproc", "dummy"]


@dataclass(frozen=True)
class LearnConfig:
    """The trainer's settings (SB3's SAC defaults unless a line says why not)."""

    reward: RewardMode = "full"
    seed: int = 0
    budget_s: float = 1800.0  # wall clock, summed over resumed runs
    max_steps: int | None = None  # env transitions, a cap for tests and benchmarks
    prior: bool = True
    residual_scale: float = DEFAULT_RESIDUAL_SCALE
    action_repeat: int = 1
    n_envs: int = 2  # one per core
    vec: VecKind = "subproc"
    demos: bool = True
    demo_limit: int | None = None
    demo_fraction: float = 0.5  # RLPD: half of each batch from the demos
    train_freq: int = 1  # vectorised steps between updates (each = n_envs transitions)
    gradient_steps: int = 1  # updates per train_freq: the update-to-data ratio's knob
    batch_size: int = 256
    learning_rate: float = 3e-4
    gamma: float = 0.99
    buffer_size: int = 300_000
    learning_starts: int = 500  # online transitions before the first update
    actor_warmup_steps: int = 0  # gradient steps that train the critic alone (sac.py)
    # SB3 starts the entropy weight at 1, which outweighs these rewards (~0.01 a step)
    # for the whole of a short budget; start at 0.05, still tuned automatically.
    ent_coef: str = "auto_0.05"
    net_arch: tuple[int, ...] = (64, 64)  # the paper's two layers of 64
    critic_layer_norm: bool = False  # RLPD's LayerNorm in the critic
    checkpoint_every_s: float = 60.0
    eval_scenes: int = 20
    # Keep the policy that does best on this many validation scenes, tried this often
    # (0 scenes: keep the last one).
    select_scenes: int = 10
    select_every_s: float = 60.0
    # Screen this many training scenes with the prior alone first (0: none); then train on
    # the ones it failed hard_fraction of the time and select on others (scenes.py).
    hard_scenes: int = 0
    hard_fraction: float = 0.5

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["net_arch"] = list(self.net_arch)
        return d

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> LearnConfig:
        d = dict(data)
        d["net_arch"] = tuple(d["net_arch"])
        return cls(**d)

    def run_key(self, spec: Mapping[str, Any] | None = None) -> str:
        """What identifies a run for resuming: every setting except the budget's size, and
        what is learned (``spec``, a ContactSpec's JSON, but for the skill's name): a
        one-robot and a two-robot transport never share a run."""
        d = self.to_json()
        for k in ("budget_s", "max_steps", "checkpoint_every_s", "eval_scenes", "select_every_s"):
            d.pop(k)
        if spec is not None:
            d["spec"] = {k: v for k, v in spec.items() if k != "skill"}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]


def config_for_reward(reward: RewardMode, **overrides: Any) -> LearnConfig:
    """The kept settings for ``reward``; ``naive`` is plain SAC (no prior, no demos)."""
    base = LearnConfig(reward=reward)
    if reward == "naive":
        base = replace(base, prior=False, demos=False)
    return replace(base, **overrides)


__all__ = ["LearnConfig", "VecKind", "config_for_reward"]
