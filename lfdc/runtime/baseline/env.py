"""A gymnasium env over the simulator for the naive-SAC baseline of the behaviour tasks.

One centralised agent drives every robot (the paper's SAC has a shared critic over all
robots): the action is the (left, right) wheel speeds of all N robots in [-1, 1], scaled to
the robots' top wheel speed; control runs at 10 Hz, six 1/60 s physics steps per action.
Each episode is a fresh random scene from :func:`~lfdc.sim.scene.generate_scene`, as
long as the runtime's trial of that task, and is recorded at the control rate so the shared
success checks (:mod:`lfdc.sim.success`) judge it exactly as they judge the runtime.

Observation (float32, metres, radians, seconds): per robot, the target (intruder or leader)
relative to the robot in the robot's own frame (ahead, left), cos and sin of its heading,
forward speed and yaw rate; then the target's table position, cos and sin of its heading,
its velocity (vx, vy, omega) and whether it is on the table. An intruder that has not
appeared yet is not seen: the table centre stands in for it and the flag is 0 (reward 0).
With ``path_observation`` (the fair baseline's leader follower), the N slots the reward
measures, spaced back along the leader's path, follow as table positions: without them a
policy has to infer the leader's path from one pose.
"""

from __future__ import annotations

import math
from typing import Any, Literal, get_args

import gymnasium as gym
import numpy as np

from lfdc.errors import LfdcError
from lfdc.runtime.baseline.centralised import CONTROL_DT_S, CentralisedEnv
from lfdc.runtime.baseline.rewards import RewardTerms, RewardWeights, line_reward, ring_reward
from lfdc.sim.families import FAMILIES, intruder_attack, leader_follower
from lfdc.sim.generate import TRAIN_SEED_BASE, TRAIN_SEED_SPAN, generate_scene, training_scene_seed
from lfdc.sim.scene import Scene
from lfdc.sim.success import Verdict, path_slots

BehaviourFamily = Literal["intruder_attack", "leader_follower"]
BEHAVIOUR_FAMILIES: tuple[str, ...] = get_args(BehaviourFamily)
# The families with a naive-SAC baseline of their own: the behaviour tasks (this env) and
# colour sorting (sorting_env). Transport's and rotate's is ``lfdc learn --reward naive``.
BASELINE_FAMILIES: tuple[str, ...] = (*BEHAVIOUR_FAMILIES, "colour_sorting")

# The behaviour tasks' goals, as in examples/intruder_attack.yaml and leader_follower.yaml.
RING_RADIUS_M = intruder_attack.RING_RADIUS_M
LINE_SPACING_M = leader_follower.FOLLOW_SPACING_M
# The intruder attack's ring segment has a 30 s timeout in the example task file.
INTRUDER_EPISODE_S = 30.0
# After the leader stops: time for the line to settle plus the success check's 3 s hold.
FOLLOWER_SETTLE_S = 5.0
ROBOT_FEATURES = 6
TARGET_FEATURES = 8
# Scale of a slot's table coordinate, as the target's position.
SLOT_SCALE_M = 0.2


def path_features(family: str, robots: int, path_observation: bool) -> int:
    """Extra observation entries for the leader's path: (x, y) of each slot, or none."""
    return 2 * robots if path_observation and family == "leader_follower" else 0


def observation_scale(robots: int, extra: int = 0) -> np.ndarray:
    """Typical size of each observation feature, to divide by before the policy sees it.

    The env stays in SI units; the network gets inputs of order one (positions in 10 cm,
    speeds as a fraction of the top speed, yaw rates over 10 rad/s, about a robot's top
    rate for 0.15 m/s wheels 3 cm apart), which SB3's MLP learns from much faster.
    """
    robot = [0.1, 0.1, 1.0, 1.0, 0.15, 10.0]
    target = [0.2, 0.2, 1.0, 1.0, 0.05, 0.05, 2.0, 1.0]
    return np.array(robot * robots + target + [SLOT_SCALE_M] * extra, dtype=np.float32)


class ScaledObservation(gym.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray]):
    """A baseline env (:class:`BehaviourEnv`, the sorting env) with its observation divided
    by its ``scale`` (:func:`observation_scale` for the behaviour tasks)."""

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray]) -> None:
        super().__init__(env)
        self.scale: np.ndarray = env.scale  # type: ignore[attr-defined]

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return (observation / self.scale).astype(np.float32)


def check_family(family: str) -> str:
    """``family`` if the baseline covers it, else a user error naming the ones it does."""
    if family not in BASELINE_FAMILIES:
        from lfdc.suggest import did_you_mean

        raise LfdcError(
            f"the naive-SAC baseline covers the behaviour tasks and colour sorting, not "
            f"'{family}'{did_you_mean(family, BASELINE_FAMILIES)}; one of "
            f"{', '.join(BASELINE_FAMILIES)} (transport's and rotate's: lfdc learn --reward naive)"
        )
    return family


def episode_seconds(scene: Scene) -> float:
    """Simulated length of one episode: the runtime trial's span for this scene's task."""
    if scene.task == "intruder_attack":
        return INTRUDER_EPISODE_S
    leader = next(o for o in scene.objects if o.kind == "leader")
    assert leader.path is not None  # a leader without a path fails the scene checks
    return leader.path.start_s + leader.path.length_m() / leader.path.speed_mps + FOLLOWER_SETTLE_S


class BehaviourEnv(CentralisedEnv):
    """Centralised control of N robots for the intruder attack or the leader follower.

    ``reset(options={"scene_seed": k})`` plays scene ``k``; without it the scene seed is drawn
    from the env's generator inside the training range (see :data:`TRAIN_SEED_BASE`).
    """

    def __init__(
        self,
        family: str,
        robots: int,
        *,
        weights: RewardWeights | None = None,
        path_observation: bool = False,
    ) -> None:
        if check_family(family) not in BEHAVIOUR_FAMILIES:
            raise LfdcError(f"'{family}' is not a behaviour task: its baseline env is SortingEnv")
        self.family: BehaviourFamily = family  # type: ignore[assignment]
        if not 2 <= robots <= 10:
            raise LfdcError(f"the baseline needs 2..10 robots, got {robots}")
        self.target_kind = FAMILIES.get(self.family).reference_kind
        self.path_features = path_features(self.family, robots, path_observation)
        n_obs = ROBOT_FEATURES * robots + TARGET_FEATURES + self.path_features
        super().__init__(robots, n_obs, observation_scale(robots, self.path_features), weights)
        self._target_hist: list[np.ndarray] = []

    # --- gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        scene_seed = training_scene_seed(self.np_random, options)
        scene = generate_scene(self.family, scene_seed, self.robots)
        world = self._start(scene, round(episode_seconds(scene) / CONTROL_DT_S))
        self._target_id = next(o.id for o in scene.objects if o.kind == self.target_kind)
        self._target_hist = [world.object_poses()[self._target_id]]
        return self._observation(), {"scene_seed": scene_seed}

    def _record(self) -> None:
        self._target_hist.append(self._require_world().object_poses()[self._target_id])

    # --- recording and judging -------------------------------------------------------------

    def _recorded_objects(self) -> dict[str, Any]:
        return {
            "object_ids": (self._target_id,),
            "object_poses": np.stack(self._target_hist)[:, None, :],
            "object_kinds": (self.target_kind,),
        }

    def judge(self) -> Verdict:
        """The shared success check on the episode so far (ring radius / line spacing)."""
        family = FAMILIES.get(self.family)
        if self.family == "intruder_attack":
            return family.judge(self.rollout(), radius_m=RING_RADIUS_M)
        return family.judge(self.rollout(), spacing_m=LINE_SPACING_M)

    # --- internals -------------------------------------------------------------------------

    def _target_visible(self) -> bool:
        return self._require_world().object_visible()[self._target_id]

    def _contact_fraction(self) -> float:
        touching: set[str] = set()
        for pair in self._require_world().contacts():
            touching |= pair & self._robot_names
        return len(touching) / self.robots

    def _reward(self) -> RewardTerms:
        if not self._target_visible():
            return RewardTerms(0.0, 0.0, 0.0, False, 0.0)
        xy = self._robot_hist[-1][:, :2]
        contact = self._contact_fraction()
        target = self._target_hist[-1]
        if self.family == "intruder_attack":
            return ring_reward(
                xy, target[:2], RING_RADIUS_M, contact_fraction=contact, weights=self.weights
            )
        leader_xy = np.stack(self._target_hist[:-1])[:, :2]
        slots = path_slots(leader_xy, target, self.robots, LINE_SPACING_M)
        return line_reward(xy, slots, contact_fraction=contact, weights=self.weights)

    def _observation(self) -> np.ndarray:
        world = self._require_world()
        poses = self._robot_hist[-1]
        vel = world.robot_velocities()
        if self._target_visible():
            target = self._target_hist[-1]
            tv = world.object_velocities()[self._target_id]
            ref = target[:2]
            target_feat = [*ref, math.cos(target[2]), math.sin(target[2]), *tv, 1.0]
        else:
            t = world.scene.table
            ref = np.array([t.width_m / 2, t.height_m / 2])
            target_feat = [*ref, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        d = ref - poses[:, :2]
        # Where the target lies as each robot sees it (x forward, y left): a differential
        # drive steers by that, and an MLP otherwise has to learn the rotation itself.
        ahead, left = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        robot_feat = np.column_stack([ahead, left, c, s, vel])
        parts = [robot_feat.ravel(), np.asarray(target_feat, dtype=float)]
        if self.path_features:
            leader = self._target_hist[-1]
            path = np.stack(self._target_hist[:-1])[:, :2] if len(self._target_hist) > 1 else None
            slots = path_slots(
                path if path is not None else np.empty((0, 2)), leader, self.robots, LINE_SPACING_M
            )
            parts.append(slots.ravel())
        return np.concatenate(parts).astype(np.float32)


__all__ = [
    "BASELINE_FAMILIES",
    "BEHAVIOUR_FAMILIES",
    "CONTROL_DT_S",
    "LINE_SPACING_M",
    "RING_RADIUS_M",
    "TRAIN_SEED_BASE",
    "TRAIN_SEED_SPAN",
    "BehaviourEnv",
    "BehaviourFamily",
    "ScaledObservation",
    "check_family",
    "episode_seconds",
    "observation_scale",
    "path_features",
]
