"""What every naive-SAC baseline env shares: one agent driving every robot of a scene.

The action is the (left, right) wheel speeds of all N robots in [-1, 1], scaled to each
robot's top wheel speed; control runs at 10 Hz, six 1/60 s physics steps per action. The
episode is recorded at the control rate so the shared success checks
(:mod:`lfdc.sim.success`) judge it exactly as they judge the runtime's trials. A task's env
says what it records of the objects, its reward, its observation, when it is done early
and how it is judged.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from lfdc.runtime.baseline.rewards import RewardTerms, RewardWeights
from lfdc.sim.scene import Scene
from lfdc.sim.success import Rollout, Verdict
from lfdc.sim.world import World

CONTROL_HZ = 10
SUBSTEPS = 6  # 60 Hz physics / 10 Hz control
CONTROL_DT_S = SUBSTEPS / 60.0


class CentralisedEnv(gym.Env[np.ndarray, np.ndarray]):
    """The stepping, recording and judging of a baseline env; see the module docstring."""

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)
    path_features = 0  # observation entries for the leader's path (the behaviour env's)

    def __init__(
        self, robots: int, n_obs: int, scale: np.ndarray, weights: RewardWeights | None
    ) -> None:
        self.robots = robots
        self.weights = weights or RewardWeights()
        self.scale = scale  # typical size of each observation feature (ScaledObservation)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2 * robots,), np.float32)
        self.world: World | None = None
        self.scene: Scene | None = None
        self._robot_hist: list[np.ndarray] = []
        self._steps = 0
        self._max_steps = 0

    def _start(self, scene: Scene, max_steps: int) -> World:
        """A new episode on ``scene``, at most ``max_steps`` control steps long."""
        self.scene = scene
        self.world = World(scene)
        self._robot_names = {f"robot:{r}" for r in self.world.robot_ids}
        self._max_wheel = np.array(
            [scene.robot_params(r).max_wheel_speed_mps for r in scene.robots]
        )[:, None]
        self._max_steps = max_steps
        self._steps = 0
        self._robot_hist = [self.world.robot_poses()]
        return self.world

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        world = self._require_world()
        a = np.clip(np.asarray(action, dtype=float).reshape(self.robots, 2), -1.0, 1.0)
        world.set_wheel_speeds(a * self._max_wheel)
        world.step(SUBSTEPS)
        self._steps += 1
        self._robot_hist.append(world.robot_poses())
        self._record()
        terms = self._reward()
        terminated = self._done(terms)
        truncated = not terminated and self._steps >= self._max_steps
        info: dict[str, Any] = {
            "mean_error_m": terms.mean_error_m,
            "all_within": terms.all_within,
            "contact_fraction": terms.contact_fraction,
        }
        if terminated or truncated:
            verdict = self.judge()
            info["is_success"] = verdict.success
            info["verdict"] = verdict.reason
        return self._observation(), terms.reward, terminated, truncated, info

    @property
    def max_steps(self) -> int:
        """Control steps in the current episode, at most."""
        return self._max_steps

    def _require_world(self) -> World:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        return self.world

    # --- what each task's env says ---------------------------------------------------------

    def rollout(self) -> Rollout:
        """The episode so far, sampled at the control rate, in the success checks' format."""
        world = self._require_world()
        return Rollout(
            dt_s=CONTROL_DT_S,
            robot_ids=tuple(world.robot_ids),
            robot_poses=np.stack(self._robot_hist),
            **self._recorded_objects(),
        )

    def _recorded_objects(self) -> dict[str, Any]:
        """The rollout's object fields, as :meth:`_record` kept them: ``object_ids``,
        ``object_poses`` (T, M, 3), ``object_kinds`` and, where the check reads them,
        ``object_colours`` and ``zones``."""
        raise NotImplementedError

    def judge(self) -> Verdict:
        """The shared success check on the episode so far."""
        raise NotImplementedError

    def _record(self) -> None:
        """After each step: record what the task's check and reward read of the objects."""

    def _done(self, terms: RewardTerms) -> bool:
        """Whether the task is done before its time is up (the episode then ends)."""
        return False

    def _reward(self) -> RewardTerms:
        raise NotImplementedError

    def _observation(self) -> np.ndarray:
        raise NotImplementedError


__all__ = ["CONTROL_DT_S", "CONTROL_HZ", "SUBSTEPS", "CentralisedEnv"]
