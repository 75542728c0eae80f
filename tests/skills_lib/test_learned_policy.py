"""The multi-robot SAC policy: one actor head per robot, one critic over everything."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th

from lfdc.skills_lib.learned.policy import MultiRobotSACPolicy, PerRobotLinear


def make_policy(layer_norm: bool = False) -> MultiRobotSACPolicy:
    obs = gym.spaces.Box(-20.0, 20.0, (13,), np.float32)
    act = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    return MultiRobotSACPolicy(obs, act, lambda _: 3e-4, critic_layer_norm=layer_norm)


def test_each_robots_actions_come_from_its_own_head_only() -> None:
    th.manual_seed(0)
    policy = make_policy()
    obs = th.randn(8, 13)
    before = policy.actor(obs, deterministic=True).detach()
    with th.no_grad():
        for module in policy.actor.modules():
            if isinstance(module, PerRobotLinear):
                module.weight[1].add_(1.0)  # change robot 1's head, everywhere
    after = policy.actor(obs, deterministic=True).detach()
    np.testing.assert_allclose(after[:, :2], before[:, :2])  # robot 0: untouched
    assert not np.allclose(after[:, 2:], before[:, 2:])


def test_the_critic_sees_the_joint_observation_and_action() -> None:
    policy = make_policy(layer_norm=True)
    first = policy.critic.q_networks[0][0]
    assert isinstance(first, th.nn.Linear) and first.in_features == 13 + 4
    assert any(isinstance(m, th.nn.LayerNorm) for m in policy.critic.q_networks[0])
    q1, q2 = policy.critic(th.zeros(3, 13), th.zeros(3, 4))
    assert q1.shape == q2.shape == (3, 1)


def test_a_fresh_policy_starts_close_to_zero_residual() -> None:
    th.manual_seed(0)
    actions = make_policy().actor(th.randn(64, 13), deterministic=True).detach().numpy()
    assert np.abs(actions).max() < 0.1
