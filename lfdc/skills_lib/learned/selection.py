"""The policy that did best on the selection scenes so far, kept on disk.

Residual RL's safeguard: SAC's updates may make the policy worse than the prior it started
as, so every ``select_every_s`` the deterministic policy plays the selection scenes (the
validation range, or screened training scenes: scenes.py; never evaluation or benchmark
scenes) and the best one is what gets stored. Ties keep the earlier policy.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.evaluate import evaluate, sb3_policy
from lfdc.skills_lib.learned.integrity import (
    hash_files,
    read_manifest,
    verify_files,
    write_manifest,
)

if TYPE_CHECKING:
    from stable_baselines3 import SAC

BEST_POLICY_FILE = "best_policy.pth"
BEST_MANIFEST = "best.json"


class BestPolicy:
    """See the module docstring; ``make_env`` builds the env the scenes are played in."""

    def __init__(
        self,
        env: Any,
        config: LearnConfig,
        run_dir: Path,
        seeds: list[int],
    ) -> None:
        self.config, self.run_dir, self.seeds = config, run_dir, seeds
        self.env = env if seeds else None
        self.score: tuple[int, float] | None = None
        self.env_steps: int | None = None
        manifest = run_dir / BEST_MANIFEST
        if manifest.exists():
            data = read_manifest(manifest)
            verify_files(run_dir, data["files"], manifest)
            self.score = (int(data["score"][0]), float(data["score"][1]))
            self.env_steps = int(data["env_steps"])

    def offer(self, model: SAC, steps: int) -> None:
        if self.env is None:
            return
        result = evaluate(self.env, sb3_policy(model), self.seeds, allow_training=True)
        score = (result.successes, result.mean_return)
        # Only more successes replace the kept policy: a higher return at equal successes
        # chose a policy worse than the prior on other scenes (dev: 52 vs 56 of 60).
        if self.score is None or score[0] > self.score[0]:
            self.score, self.env_steps = score, steps
            model.policy.save(self.run_dir / BEST_POLICY_FILE)
            write_manifest(
                self.run_dir / BEST_MANIFEST,
                {"score": list(score), "env_steps": steps, "trials": len(self.seeds),
                 "files": hash_files(self.run_dir, [BEST_POLICY_FILE])},
            )  # fmt: skip

    def restore(self, model: SAC) -> None:
        """Put the best weights into ``model`` (after the last checkpoint was written)."""
        import torch

        if self.score is not None:
            saved = torch.load(
                self.run_dir / BEST_POLICY_FILE, map_location="cpu", weights_only=False
            )
            model.policy.load_state_dict(saved["state_dict"])


__all__ = ["BEST_MANIFEST", "BEST_POLICY_FILE", "BestPolicy"]
