"""What to learn, read from a task file's ``learn:`` entry and the segment it names.

A :class:`ContactSpec` is the one record the env, the trainer and the stored skill share: the
mode (transport or rotate, from the segment's ``object_pose`` goal), the tolerances, the
segment's timeout and the reward weights of R = w1*C(I) + w2*IK_reward - w3*IK_fail.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Literal, get_args

from lfdc.dsl.goals import ObjectPoseGoal, ZoneByAttributeGoal
from lfdc.dsl.graph import LearnSpec, RewardSpec, TaskGraph
from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.observation import ContactMode
from lfdc.suggest import did_you_mean

RewardMode = Literal["full", "ik", "classifier", "naive"]
REWARD_MODES: tuple[str, ...] = get_args(RewardMode)
# Training episodes are shorter than the segment's 60 s timeout: the prior pushes a box its
# 25-40 cm in about 10 s and turns it half round in about 8 s; longer episodes only add
# stuck tails to the replay buffer.
EPISODE_S: dict[ContactMode, float] = {"transport": 25.0, "rotate": 25.0}
# How many robots a learned skill of each mode can drive: a push by one robot (colour
# sorting's small objects) or two side by side; a turn by a couple on opposite faces.
ROBOT_COUNTS: dict[ContactMode, tuple[int, ...]] = {"transport": (1, 2), "rotate": (2,)}


@dataclass(frozen=True)
class ContactSpec:
    """One learned contact skill: its goal's shape, tolerances and reward weights."""

    skill: str
    segment_id: str
    mode: ContactMode
    robots: int
    position_tolerance_m: float
    rotation_tolerance_rad: float
    rotation_rad: float
    episode_s: float
    w1_classifier: float
    w2_keypoint: float
    w3_failure: float
    # The task family whose randomised scenes the episodes play ("" in skills stored before
    # it was recorded: the mode's own family, object_transport or object_rotate).
    family: str = ""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ContactSpec:
        return cls(**data)


def check_reward_mode(reward: str) -> RewardMode:
    """``reward`` if it is one of the four, else a user error naming them."""
    if reward not in REWARD_MODES:
        raise LfdcError(
            f"--reward: unknown reward '{reward}'{did_you_mean(reward, REWARD_MODES)}; "
            f"one of {', '.join(REWARD_MODES)}"
        )
    return reward  # type: ignore[return-value]


def learn_entries(task: TaskGraph, skill: str | None = None) -> list[LearnSpec]:
    """The task's ``learn:`` entries, or the one for ``skill`` (a user error if absent)."""
    entries = list(task.learn)
    if skill is None:
        if not entries:
            raise LfdcError(f"task '{task.task}' has no learn: entries, nothing to learn")
        return entries
    names = [e.skill for e in entries]
    for entry in entries:
        if skill in (entry.skill, entry.skill.split("@", 1)[0]):
            return [entry]
    raise LfdcError(
        f"--skill: task '{task.task}' does not learn '{skill}'{did_you_mean(skill, names)}; "
        f"it learns {', '.join(names) or 'nothing'}"
    )


def contact_spec(task: TaskGraph, entry: LearnSpec) -> ContactSpec:
    """The :class:`ContactSpec` of ``entry``'s first segment (an ``object_pose`` goal, or a
    ``zone_by_attribute`` push into the zone of the object's colour)."""
    segments = {s.id: s for s in task.segments}
    seg_id = entry.segments[0]
    if seg_id not in segments:
        raise LfdcError(f"learn[{entry.skill}]: segment '{seg_id}' is not in the task")
    seg = segments[seg_id]
    goal = seg.goal
    if not isinstance(goal, ObjectPoseGoal | ZoneByAttributeGoal):
        raise LfdcError(
            f"segments[{seg_id}].goal: a learned contact skill needs an object_pose or "
            f"zone_by_attribute goal, got '{goal.type}'"
        )
    rotation = getattr(goal, "rotation_rad", None)
    mode: ContactMode = "transport" if rotation is None else "rotate"
    roles = {r.id: r for r in task.entities.roles}
    robots = sum(roles[r].robots.min for r in seg.roles if r in roles)
    if robots not in ROBOT_COUNTS[mode]:
        counts = " or ".join(map(str, ROBOT_COUNTS[mode]))
        raise LfdcError(
            f"segments[{seg_id}].roles: learned {mode} skills drive {counts} robots, "
            f"the roles need {robots}"
        )
    weights: RewardSpec = entry.reward
    return ContactSpec(
        skill=entry.skill,
        segment_id=seg_id,
        mode=mode,
        robots=robots,
        position_tolerance_m=goal.position_tolerance_m,
        rotation_tolerance_rad=getattr(goal, "rotation_tolerance_rad", math.radians(2.0)),
        rotation_rad=rotation if rotation is not None else 0.0,
        episode_s=min(seg.timeout_s, EPISODE_S[mode]),
        w1_classifier=weights.w1_classifier,
        w2_keypoint=weights.w2_keypoint,
        w3_failure=weights.w3_failure,
        family=task.family or "",
    )


def default_rotation_ok(spec: ContactSpec) -> bool:
    """Rotate skills are trained for a CCW half turn (what the rotate family asks)."""
    return spec.mode != "rotate" or math.isclose(abs(spec.rotation_rad), math.pi, abs_tol=0.01)


__all__ = [
    "REWARD_MODES",
    "ROBOT_COUNTS",
    "ContactSpec",
    "RewardMode",
    "check_reward_mode",
    "contact_spec",
    "default_rotation_ok",
    "learn_entries",
]
