"""A gymnasium env over the simulator for the naive-SAC baseline of colour sorting.

As every baseline env (:mod:`~lfdc.runtime.baseline.centralised`): one agent drives every
robot, the action is the (left, right) wheel speeds of all N robots in [-1, 1], control
runs at 10 Hz, each episode is a fresh random scene of the family (four objects, four zones
of their colours), and the shared success check judges it exactly as it judges the
runtime's trials. The episode ends when every object is in the zone of its colour (then
judged) or after the demonstrator's own time limit.

Observation (float32, metres, radians): per robot, each object relative to the robot in its
own frame (ahead, left), its table position, cos and sin of its heading, forward speed and
yaw rate; per object, its table position, its zone's centre relative to it, and whether it
is in its zone. The reward (:func:`~lfdc.runtime.baseline.rewards.sorting_reward`) is what
a plain engineer writes: objects towards their zones, a robot towards the nearest object
still to sort, a bonus per sorted object, a charge for bumping into walls and each other.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfdc.errors import LfdcError
from lfdc.runtime.baseline.centralised import CONTROL_DT_S, CentralisedEnv
from lfdc.runtime.baseline.rewards import RewardTerms, RewardWeights, sorting_reward
from lfdc.sim.families import FAMILIES
from lfdc.sim.families.colour_sorting import ColourSorting
from lfdc.sim.generate import generate_scene, training_scene_seed
from lfdc.sim.success import Verdict

FAMILY = "colour_sorting"
OBJECTS = 4  # the family's scenes: four objects, four zones
EPISODE_S = ColourSorting.max_time_s  # the demonstrator's limit; the method's trials take ~60 s
EPISODE_STEPS = round(EPISODE_S / CONTROL_DT_S)
ROBOT_FEATURES = 6  # x, y, cos, sin, forward speed, yaw rate
OBJECT_FEATURES = 5  # x, y, zone dx, zone dy, in its zone


def sorting_observation_scale(robots: int) -> np.ndarray:
    """Typical size of each observation feature (as the behaviour env's: positions in 10 cm
    or 20 cm, speeds as a fraction of the top speed, yaw rates over 10 rad/s)."""
    robot = [0.1, 0.1] * OBJECTS + [0.2, 0.2, 1.0, 1.0, 0.15, 10.0]
    obj = [0.2, 0.2, 0.2, 0.2, 1.0]
    return np.array(robot * robots + obj * OBJECTS, dtype=np.float32)


class SortingEnv(CentralisedEnv):
    """Centralised control of N robots pushing four objects into the zones of their colours.

    ``reset(options={"scene_seed": k})`` plays scene ``k``; without it the scene seed is drawn
    from the env's generator inside the training range.
    """

    def __init__(self, robots: int, *, weights: RewardWeights | None = None) -> None:
        if not 1 <= robots <= 4:
            raise LfdcError(f"the colour-sorting baseline needs 1..4 robots, got {robots}")
        self.family = FAMILY
        n_obs = (ROBOT_FEATURES + 2 * OBJECTS) * robots + OBJECT_FEATURES * OBJECTS
        super().__init__(robots, n_obs, sorting_observation_scale(robots), weights)
        self._object_hist: list[np.ndarray] = []
        self._max_steps = EPISODE_STEPS

    # --- gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        scene_seed = training_scene_seed(self.np_random, options)
        scene = generate_scene(FAMILY, scene_seed, self.robots)
        objects = [o for o in scene.objects if o.kind == "object"]
        if len(objects) != OBJECTS:
            raise LfdcError(f"scene {scene_seed}: {len(objects)} objects, the baseline wants 4")
        self._start(scene, EPISODE_STEPS)
        self._object_ids = tuple(o.id for o in objects)
        self._colours = tuple(str(o.colour) for o in objects)
        zone_of = {z.colour: z for z in scene.zones}
        self._zones = tuple(
            (str(z.colour), (z.x, z.y), (z.width_m, z.height_m)) for z in scene.zones
        )
        self._zone_xy = np.array([[zone_of[c].x, zone_of[c].y] for c in self._colours])
        self._zone_half = np.array(
            [[zone_of[c].width_m / 2, zone_of[c].height_m / 2] for c in self._colours]
        )
        self._object_hist = [self._object_poses()]
        return self._observation(), {"scene_seed": scene_seed}

    def _record(self) -> None:
        self._object_hist.append(self._object_poses())

    def _done(self, terms: RewardTerms) -> bool:
        return terms.all_within  # every object sorted: the task is done

    # --- recording and judging -------------------------------------------------------------

    def _recorded_objects(self) -> dict[str, Any]:
        return {
            "object_ids": self._object_ids,
            "object_poses": np.stack(self._object_hist),
            "object_kinds": ("object",) * OBJECTS,
            "object_colours": self._colours,
            "zones": self._zones,
        }

    def judge(self) -> Verdict:
        """The family's own success check on the episode so far."""
        return FAMILIES.get(FAMILY).judge(self.rollout())

    # --- internals -------------------------------------------------------------------------

    def _object_poses(self) -> np.ndarray:
        poses = self._require_world().object_poses()
        return np.stack([poses[oid] for oid in self._object_ids])

    def _sorted(self, object_xy: np.ndarray) -> np.ndarray:
        return np.all(np.abs(object_xy - self._zone_xy) <= self._zone_half, axis=1)

    def _bump_fraction(self) -> float:
        """Robots touching a wall or another robot (pushing objects is the task)."""
        bumped: set[str] = set()
        for pair in self._require_world().contacts():
            robots = pair & self._robot_names
            if robots and (len(robots) == 2 or "wall" in pair):
                bumped |= robots
        return len(bumped) / self.robots

    def _reward(self) -> RewardTerms:
        xy = self._object_hist[-1][:, :2]
        return sorting_reward(
            xy,
            self._zone_xy,
            self._robot_hist[-1][:, :2],
            self._sorted(xy),
            contact_fraction=self._bump_fraction(),
            weights=self.weights,
        )

    def _observation(self) -> np.ndarray:
        world = self._require_world()
        poses = self._robot_hist[-1]
        vel = world.robot_velocities()
        obj_xy = self._object_hist[-1][:, :2]
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        d = obj_xy[None, :, :] - poses[:, None, :2]  # (robot, object, xy)
        # Each object as each robot sees it (x forward, y left), as the behaviour env's target.
        ahead = c[:, None] * d[..., 0] + s[:, None] * d[..., 1]
        left = -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]
        relative = np.stack([ahead, left], axis=2).reshape(self.robots, -1)
        robot_feat = np.column_stack([relative, poses[:, :2], c, s, vel])
        sorted_ = self._sorted(obj_xy).astype(float)
        object_feat = np.column_stack([obj_xy, self._zone_xy - obj_xy, sorted_])
        return np.concatenate([robot_feat.ravel(), object_feat.ravel()]).astype(np.float32)


__all__ = ["EPISODE_S", "EPISODE_STEPS", "FAMILY", "SortingEnv", "sorting_observation_scale"]
