"""The learned contact skill at run time: the stored SAC policy on top of the PD prior.

Follows the skill lifecycle (:mod:`lfdc.skills_lib.base`): ``setup`` loads the stored
folder (every file's sha256 checked first), ``initialise`` takes the object_pose targets
the runtime's resolver planned (``target.object_id`` and ``target.params``:
``object_goal_xy``, ``object_goal_theta``, ``object_size_m``, ``object_shape``,
``position_tolerance_m``, ``rotation_tolerance_rad``, ``table_size``), ``update`` builds the same observation the env
built and acts every control period of the training env (10 Hz times the action repeat),
returning SUCCESS once the object has met its goal for the env's hold time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfdc.errors import LfdcError
from lfdc.robot import DEFAULT_ROBOT
from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand
from lfdc.skills_lib.learned.env import CONTROL_DT_S, HOLD_S
from lfdc.skills_lib.learned.observation import ContactGoal, contact_observation, goal_met
from lfdc.skills_lib.learned.prior import PushPrior
from lfdc.skills_lib.learned.skill_folder import POLICY_FILE, details_of
from lfdc.skills_lib.manifest import verify_skill_folder

# When the resolver does not say how big the object is: the middle of the boxes the
# contact families draw (8-10 cm); only the prior's aim points use it.
DEFAULT_OBJECT_SIZE_M = 0.09


class LearnedSkill(Skill):
    """A stored learned contact skill (made by the registry for ``kind="learned"``)."""

    skill_id = "learned"

    def __init__(self) -> None:
        self.folder: Path | None = None
        self.policy: Any = None

    def setup(self, spec: Any = None, path: str | Path | None = None, **resources: Any) -> None:
        """Load the stored folder (``spec.metadata["path"]``, or ``path``), every file checked."""
        from lfdc.skills_lib.learned.policy import MultiRobotSACPolicy

        folder = path if path is not None else (spec.metadata.get("path") if spec else None)
        if folder is None:
            raise LfdcError("a learned skill needs its folder (the registry's metadata 'path')")
        self.folder = Path(folder)
        manifest = verify_skill_folder(self.folder)
        details = details_of(manifest)
        if not details or manifest.action is None:
            raise LfdcError(f"{self.folder}: not a learned contact skill (no contact details)")
        self.prior_on = bool(details["prior"])
        self.residual_scale = float(details["residual_scale"])
        self.period_s = CONTROL_DT_S * int(details["action_repeat"])
        self.robots_n = int(manifest.signature.robots_min)
        policy_path = self.folder / POLICY_FILE
        try:
            self.policy = MultiRobotSACPolicy.load(str(policy_path), device="cpu")
        except Exception as exc:  # the hash matched, so this is a library version mismatch
            raise LfdcError(f"{policy_path}: cannot load the policy ({exc})") from exc
        shape = list(self.policy.action_space.shape)
        if shape != manifest.action.shape:
            raise LfdcError(
                f"{policy_path}: the policy acts on {shape}, the manifest says {manifest.action.shape}"
            )

    def initialise(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        if len(robots) != self.robots_n:
            raise LfdcError(
                f"skill {self.folder.name} drives {self.robots_n} robots, got {len(robots)}"
            )
        self.robots = list(robots)
        self.targets = dict(targets)
        target = targets[self.robots[0]]
        if target.object_id is None:
            raise LfdcError(f"skill {self.name}: the target names no object")
        p = target.params
        theta = p.get("object_goal_theta")
        self.object_id = target.object_id
        self.goal = ContactGoal(
            goal_xy=tuple(float(v) for v in p["object_goal_xy"]),  # type: ignore[arg-type]
            goal_theta=None if theta is None else float(theta),
            object_size_m=float(p.get("object_size_m", DEFAULT_OBJECT_SIZE_M)),
            table_size_m=tuple(float(v) for v in p["table_size"]),  # type: ignore[arg-type]
            position_tolerance_m=float(p.get("position_tolerance_m", 0.05)),
            rotation_tolerance_rad=float(p.get("rotation_tolerance_rad", np.radians(2.0))),
            object_shape=str(p.get("object_shape", "box")),
        )
        self.prior = PushPrior(self.goal, DEFAULT_ROBOT)
        self._action = np.zeros(2 * self.robots_n, dtype=np.float32)
        self._next_decision_s: float | None = None
        self._held_since: float | None = None

    @property
    def name(self) -> str:
        return self.folder.name if self.folder is not None else "learned"

    def update(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        now = float(observation.time_s)
        poses = np.array([observation.robot_poses[r] for r in self.robots], dtype=float)
        obj = np.asarray(observation.object_poses[self.object_id], dtype=float)
        if goal_met(obj, self.goal):
            self._held_since = now if self._held_since is None else self._held_since
            if now - self._held_since >= HOLD_S:
                return Status.SUCCESS, {r: (0.0, 0.0) for r in self.robots}
        else:
            self._held_since = None
        if self._next_decision_s is None or now >= self._next_decision_s - 1e-9:
            obs = contact_observation(poses, obj, self.goal)
            action, _ = self.policy.predict(obs, deterministic=True)
            self._action = np.asarray(action, dtype=float).reshape(-1)
            self._next_decision_s = now + self.period_s
        top = DEFAULT_ROBOT.max_wheel_speed_mps
        a = self._action.reshape(self.robots_n, 2)
        if self.prior_on:
            wheels = self.prior.wheels(poses, obj) + self.residual_scale * a * top
        else:
            wheels = a * top
        wheels = np.clip(wheels, -top, top)
        return Status.RUNNING, {
            r: (float(w[0]), float(w[1])) for r, w in zip(self.robots, wheels, strict=True)
        }


__all__ = ["LearnedSkill"]
