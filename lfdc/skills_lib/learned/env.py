"""The contact-skill env: robots at contact, an object to push to its goal or turn in place.

Built from a :class:`~lfdc.skills_lib.learned.spec.ContactSpec` (a task file's ``learn:``
entry and its segment). Each episode is a fresh random scene of the family with the robots
at the contact planner's contact poses (:mod:`~lfdc.skills_lib.learned.episode`). Control
runs at 10 Hz (six 1/60 s physics steps); one action is held for ``action_repeat`` control
ticks. An action is each robot's (left, right) wheel speeds in [-1, 1] of the top speed, or,
with the prior on, a residual of ``residual_scale`` of the top speed added to the PD
prior's command, recomputed every tick. Observations are
:func:`~lfdc.skills_lib.learned.observation.contact_observation`.

Episodes end on the goal held for :data:`HOLD_S` (the goal check on the tracked pose for
``ik`` and ``naive``, the classifier above its threshold for ``full`` and ``classifier``),
on a failure, or at the time limit. ``info["is_success"]`` at the end is always the
family's own success check on the recorded rollout, whatever the reward saw.
"""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from lfdc.errors import LfdcError
from lfdc.sim.families import FAMILIES
from lfdc.sim.generate import TRAIN_SEED_BASE, TRAIN_SEED_SPAN, training_scene_seed
from lfdc.sim.success import Rollout, Verdict
from lfdc.sim.world import World, WorldState
from lfdc.skills_lib.learned.episode import FAMILY_OF_MODE, EpisodeStart, contact_start
from lfdc.skills_lib.learned.observation import (
    contact_observation,
    goal_error,
    goal_met,
    observation_size,
)
from lfdc.skills_lib.learned.prior import PushPrior
from lfdc.skills_lib.learned.reward import (
    CONTACT_LOST_ALONE_S,
    CONTACT_LOST_S,
    ROBOTS_PRESSED_S,
    StepEvents,
    step_reward,
)
from lfdc.skills_lib.learned.spec import ContactSpec, RewardMode

SUBSTEPS = 6  # 60 Hz physics / 10 Hz control
CONTROL_DT_S = SUBSTEPS / 60.0
HOLD_S = 0.5  # the goal must hold this long to end an episode
# Observations are of order one; a robot 2 m from the box (off an 0.8 m table) is not.
OBSERVATION_BOUND = 20.0
DEFAULT_RESIDUAL_SCALE = 0.2  # of the top wheel speed: 0.5 let SAC undo the prior (bench, commits)


class GoalScorer(Protocol):
    """C(I): the probability that a rendered frame shows the goal reached."""

    threshold: float

    def start(self, episode: EpisodeStart) -> None:
        """A new episode (a new scene and camera, a new goal view)."""

    def __call__(self, state: WorldState) -> float:
        """The classifier's probability for the frame the camera renders of ``state``."""


class ContactEnv(gym.Env[np.ndarray, np.ndarray]):
    """Learn a contact skill from contact; see the module docstring.

    ``reset(options={"scene_seed": k})`` plays scene ``k``; without it the seed is drawn
    from the env's generator in the training range, or, ``pool_fraction`` of the time,
    from ``scene_pool`` (training scenes where the prior fails: scenes.py).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(
        self,
        spec: ContactSpec,
        *,
        reward: RewardMode = "ik",
        prior: bool = True,
        residual_scale: float = DEFAULT_RESIDUAL_SCALE,
        action_repeat: int = 1,
        scorer: GoalScorer | None = None,
        scene_pool: tuple[int, ...] = (),
        pool_fraction: float = 0.0,
    ) -> None:
        if reward in ("full", "classifier") and scorer is None:
            raise LfdcError(f"--reward {reward} needs the goal classifier C(I); none was given")
        if action_repeat < 1:
            raise LfdcError(f"action_repeat must be at least 1, got {action_repeat}")
        self.contact = spec
        self.reward_mode = reward
        self.prior_on = prior
        self.residual_scale = residual_scale
        self.action_repeat = action_repeat
        self.scorer = scorer
        self.scene_pool = tuple(scene_pool)
        self.pool_fraction = pool_fraction if self.scene_pool else 0.0
        n = spec.robots
        self.observation_space = gym.spaces.Box(
            -OBSERVATION_BOUND, OBSERVATION_BOUND, (observation_size(n),), np.float32
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2 * n,), np.float32)
        self.episode: EpisodeStart | None = None
        self.world: World | None = None
        self._max_steps = max(1, round(spec.episode_s / (CONTROL_DT_S * action_repeat)))
        self._hold_ticks = max(1, round(HOLD_S / CONTROL_DT_S))
        self._lost_limit_s = CONTACT_LOST_S if n > 1 else CONTACT_LOST_ALONE_S

    # --- gymnasium API -------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        scene_seed = training_scene_seed(self.np_random, options)
        chosen = bool(options and "scene_seed" in options)
        if not chosen and self.pool_fraction and self.np_random.random() < self.pool_fraction:
            scene_seed = self.scene_pool[int(self.np_random.integers(len(self.scene_pool)))]
        episode = contact_start(
            self.contact.mode,
            scene_seed,
            np.random.default_rng(scene_seed),
            position_tolerance_m=self.contact.position_tolerance_m,
            rotation_tolerance_rad=self.contact.rotation_tolerance_rad,
            rotation_rad=self.contact.rotation_rad or np.pi,
            robots=self.contact.robots,
            family=self.contact.family,
        )
        self.episode = episode
        self.world = World(episode.scene)
        self.prior = PushPrior(episode.goal, episode.scene.robot_params(episode.scene.robots[0]))
        self._max_wheel = np.array(
            [episode.scene.robot_params(r).max_wheel_speed_mps for r in episode.scene.robots]
        )[:, None]
        self._robot_names = [f"robot:{r}" for r in self.world.robot_ids]
        self._steps = 0
        self._held = 0
        self._lost_ticks = 0
        self._pressed_ticks = 0
        self._reached = False
        self._object_hist = [self._object_pose()]
        self._robot_hist = [self.world.robot_poses()]
        if self.scorer is not None:
            self.scorer.start(episode)
        return self._observation(), {"scene_seed": scene_seed}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        world = self._require_world()
        a = np.clip(np.asarray(action, dtype=float).reshape(self.contact.robots, 2), -1.0, 1.0)
        total = 0.0
        terminated = False
        info: dict[str, Any] = {}
        for _ in range(self.action_repeat):
            world.set_wheel_speeds(self.wheel_command(a))
            before = goal_error(self._object_hist[-1], self.episode_start.goal)
            world.step(SUBSTEPS)
            self._object_hist.append(self._object_pose())
            self._robot_hist.append(world.robot_poses())
            reward, terminated, why = self._tick_reward(before)
            total += reward
            if terminated:
                info["end"] = why
                break
        self._steps += 1
        truncated = not terminated and self._steps >= self._max_steps
        if terminated or truncated:
            verdict = self.judge()
            info["is_success"] = verdict.success
            info["verdict"] = verdict.reason
        return self._observation(), float(total), terminated, truncated, info

    # --- control, reward, judging ------------------------------------------------------

    def wheel_command(self, action: np.ndarray) -> np.ndarray:
        """(N, 2) wheel speeds (m/s) for a normalised action: prior + residual, or direct."""
        world = self._require_world()
        a = np.asarray(action, dtype=float).reshape(self.contact.robots, 2)
        if not self.prior_on:
            return a * self._max_wheel
        base = self.prior.wheels(world.robot_poses(), self._object_pose())
        return np.clip(
            base + self.residual_scale * a * self._max_wheel, -self._max_wheel, self._max_wheel
        )

    def _tick_reward(self, error_before: float) -> tuple[float, bool, str | None]:
        world = self._require_world()
        goal = self.episode_start.goal
        obj = self._object_hist[-1]
        error = goal_error(obj, goal)
        contacts = world.contacts()
        oid = self.episode_start.object_id
        touching = sum(frozenset((r, oid)) in contacts for r in self._robot_names)
        pressed = len(self._robot_names) > 1 and frozenset(self._robot_names[:2]) in contacts
        self._lost_ticks = 0 if touching else self._lost_ticks + 1
        self._pressed_ticks = self._pressed_ticks + 1 if pressed else 0
        failure = None
        if frozenset((oid, "wall")) in contacts:
            failure = "the object hit the table's edge"
        elif self._lost_ticks * CONTROL_DT_S >= self._lost_limit_s:
            failure = f"no robot touched the object for {self._lost_limit_s:.0f} s"
        elif self._pressed_ticks * CONTROL_DT_S >= ROBOTS_PRESSED_S:
            failure = "the robots collided"
        probability = 0.0
        if self.reward_mode in ("full", "classifier"):
            assert self.scorer is not None  # checked in __init__
            probability = float(self.scorer(world.state()))
            at_goal = probability >= self.scorer.threshold
        else:
            at_goal = goal_met(obj, goal)
        first = at_goal and not self._reached
        self._reached = self._reached or at_goal
        events = StepEvents(error_before - error, error, touching, first, failure)
        reward = step_reward(self.reward_mode, self.contact, events, probability)
        if failure is not None:
            return reward, True, failure
        self._held = self._held + 1 if at_goal else 0
        if self._held >= self._hold_ticks:
            return reward, True, "goal held"
        return reward, False, None

    def rollout(self) -> Rollout:
        """The episode so far at the control rate, in the success checks' format."""
        world = self._require_world()
        scene = self.episode_start.scene
        return Rollout(
            dt_s=CONTROL_DT_S,
            robot_ids=tuple(world.robot_ids),
            robot_poses=np.stack(self._robot_hist),
            object_ids=(self.episode_start.object_id,),
            object_poses=np.stack(self._object_hist)[:, None, :],
            object_kinds=("object",),
            zones=tuple((z.colour, (z.x, z.y), (z.width_m, z.height_m)) for z in scene.zones),
        )

    def judge(self) -> Verdict:
        """The family's success check on the episode so far, with the segment's tolerances."""
        family = FAMILIES.get(FAMILY_OF_MODE[self.contact.mode])
        goal = self.episode_start.goal
        if self.contact.mode == "transport":
            return family.judge(
                self.rollout(), goal_xy=goal.goal_xy, tol_m=self.contact.position_tolerance_m
            )
        return family.judge(
            self.rollout(),
            target_rad=self.contact.rotation_rad,
            tol_rad=self.contact.rotation_tolerance_rad,
        )

    @property
    def max_steps(self) -> int:
        """Actions per episode at most."""
        return self._max_steps

    @property
    def episode_start(self) -> EpisodeStart:
        if self.episode is None:
            raise RuntimeError("call reset() before step()")
        return self.episode

    # --- internals -------------------------------------------------------------------------

    def _require_world(self) -> World:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        return self.world

    def _object_pose(self) -> np.ndarray:
        return self._require_world().object_poses()[self.episode_start.object_id]

    def _observation(self) -> np.ndarray:
        obs = contact_observation(
            self._robot_hist[-1], self._object_hist[-1], self.episode_start.goal
        )
        return np.clip(obs, -OBSERVATION_BOUND, OBSERVATION_BOUND)


__all__ = [
    "CONTROL_DT_S",
    "TRAIN_SEED_BASE",
    "TRAIN_SEED_SPAN",
    "ContactEnv",
    "GoalScorer",
]
