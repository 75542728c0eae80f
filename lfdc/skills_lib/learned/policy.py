"""SAC in the paper's multi-robot shape: one actor head per robot, one critic over all.

Each robot's head is its own MLP (64x64) from the joint observation to that robot's two
wheel actions (mean and log std); the heads run side by side as one batched module, so a
head costs about what a single wide MLP does. The critic is SB3's: twin Q networks
(64x64) over the joint observation and the joint action. The heads' last layers start
small, so a residual policy starts out as the prior plus a little noise.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.sac.policies import Actor, SACPolicy
from torch import nn

WHEELS_PER_ROBOT = 2
HEAD_INIT_GAIN = 0.01  # last-layer weights' scale: actions start near zero (the prior's own)
INITIAL_LOG_STD = -1.0  # exploration noise ~0.37 of the action range before tanh, at first


class PerRobotLinear(nn.Module):
    """``robots`` independent linear layers, head k on latent block k, batched in one call."""

    def __init__(self, robots: int, in_dim: int, out_dim: int) -> None:
        super().__init__()
        self.robots, self.in_dim = robots, in_dim
        self.weight = nn.Parameter(th.empty(robots, in_dim, out_dim))
        self.bias = nn.Parameter(th.zeros(robots, out_dim))
        for k in range(robots):
            nn.init.kaiming_uniform_(self.weight.data[k].T, a=5**0.5)

    def forward(self, x: th.Tensor) -> th.Tensor:
        # (B, robots * in) -> head k sees block k
        blocks = x.reshape(x.shape[0], self.robots, self.in_dim).transpose(0, 1)
        out = th.baddbmm(self.bias.unsqueeze(1), blocks, self.weight)  # (robots, B, out)
        return out.transpose(0, 1).reshape(x.shape[0], -1)


def per_robot_mlp(
    robots: int, in_dim: int, net_arch: list[int], activation: type[nn.Module]
) -> nn.Sequential:
    """``robots`` MLPs over the same input, their last hidden layers concatenated."""
    layers: list[nn.Module] = []
    dim, shared = in_dim, True
    for width in net_arch:
        # Heads over a shared input are one wide linear layer (the same maths, one matmul).
        layer = nn.Linear(dim, robots * width) if shared else PerRobotLinear(robots, dim, width)
        layers += [layer, activation()]
        dim, shared = width, False
    return nn.Sequential(*layers)


class MultiRobotActor(Actor):
    """SB3's SAC actor with one head per robot (see the module docstring)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.use_sde:
            raise ValueError("the multi-robot actor does not support gSDE")
        action_dim = int(self.action_space.shape[0])  # type: ignore[index]
        if action_dim % WHEELS_PER_ROBOT:
            raise ValueError(f"{action_dim} actions are not two wheels per robot")
        robots = action_dim // WHEELS_PER_ROBOT
        self.robots = robots
        arch = list(self.net_arch)
        self.latent_pi = per_robot_mlp(robots, self.features_dim, arch, self.activation_fn)
        self.mu = PerRobotLinear(robots, arch[-1], WHEELS_PER_ROBOT)
        self.log_std = PerRobotLinear(robots, arch[-1], WHEELS_PER_ROBOT)  # type: ignore[assignment]
        with th.no_grad():
            for head in (self.mu, self.log_std):
                head.weight.mul_(HEAD_INIT_GAIN)
            self.log_std.bias.fill_(INITIAL_LOG_STD)


def with_layer_norm(q_net: nn.Sequential) -> nn.Sequential:
    """The same MLP with a LayerNorm after every hidden linear layer (RLPD's critic: it
    keeps Q from extrapolating wildly to actions the data never took)."""
    layers: list[nn.Module] = []
    linears = [m for m in q_net if isinstance(m, nn.Linear)]
    for module in q_net:
        layers.append(module)
        if isinstance(module, nn.Linear) and module is not linears[-1]:
            layers.append(nn.LayerNorm(module.out_features))
    return nn.Sequential(*layers)


class MultiRobotSACPolicy(SACPolicy):
    """SB3's :class:`SACPolicy` whose actor is a :class:`MultiRobotActor`; MLP 64x64;
    ``critic_layer_norm`` adds LayerNorm to the critic's hidden layers."""

    def __init__(self, *args: Any, critic_layer_norm: bool = False, **kwargs: Any) -> None:
        kwargs.setdefault("net_arch", [64, 64])
        self.critic_layer_norm = critic_layer_norm
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["critic_layer_norm"] = self.critic_layer_norm
        return data

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return MultiRobotActor(**actor_kwargs).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> Any:
        critic = super().make_critic(features_extractor)
        if self.critic_layer_norm:
            for idx, q_net in enumerate(critic.q_networks):
                normed = with_layer_norm(q_net)  # type: ignore[arg-type]
                critic.add_module(f"qf{idx}", normed)
                critic.q_networks[idx] = normed
            critic.to(self.device)
        return critic


__all__ = ["MultiRobotActor", "MultiRobotSACPolicy", "PerRobotLinear"]
