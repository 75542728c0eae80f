"""The fair naive-SAC baseline: the leader's path in the observation, a wall-clock budget."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfdc.runtime.baseline.env import LINE_SPACING_M, BehaviourEnv, ScaledObservation
from lfdc.runtime.baseline.train import TrainConfig, evaluate_baseline, train_baseline
from lfdc.sim.success import path_slots


def test_the_leaders_path_is_in_the_observation_as_the_rewards_slots() -> None:
    from stable_baselines3.common.env_checker import check_env

    env = BehaviourEnv("leader_follower", 3, path_observation=True)
    check_env(ScaledObservation(BehaviourEnv("leader_follower", 3, path_observation=True)))
    obs, _ = env.reset(options={"scene_seed": 5})
    for _ in range(40):  # long enough for the leader to start and leave a path behind
        obs, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert obs.shape == (6 * 3 + 8 + 2 * 3,)
    hist = np.stack(env._target_hist)
    slots = path_slots(hist[:-1, :2], hist[-1], 3, LINE_SPACING_M)
    np.testing.assert_allclose(obs[-6:], slots.ravel(), atol=1e-6)
    # Without the flag, and for the intruder, nothing is added.
    assert BehaviourEnv("leader_follower", 3).observation_space.shape == (26,)
    assert BehaviourEnv("intruder_attack", 3, path_observation=True).path_features == 0


def test_training_stops_at_its_wall_clock_budget_and_the_model_reloads(tmp_path: Path) -> None:
    budget_s = 2.0
    cfg = TrainConfig(
        "leader_follower", 3, 1_000_000, seed=1, learning_starts=50,
        wall_budget_s=budget_s, path_observation=True,
    )  # fmt: skip
    manifest = train_baseline(cfg, tmp_path / "m.zip")
    assert 0 < manifest.env_steps < 1_000_000
    assert manifest.train_wall_s < budget_s + 1.0
    report = evaluate_baseline(tmp_path / "m.zip", trials=1, seed=3)
    assert report.extra["model"]["config"]["path_observation"] is True
    assert len(report.trials) == 1
