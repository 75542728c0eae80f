"""The contact reward R = w1*C(I) + w2*IK_reward - w3*IK_fail_penalty, term by term.

IK reward (the demo's keypoints reached in order): contact held (a small bonus per robot
touching the object), the object moving toward its goal (progress in metres or radians,
scaled to order one), and the segment's end keypoint reached (the goal met, once).
IK failure: no robot touching the object for a while, the object against the table's wall,
the robots pressed together for a while. C(I) comes from a goal classifier looking at the
rendered frame; the ``naive`` reward is the paper's baseline: a hand-made dense progress
term, nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from lfdc.skills_lib.learned.observation import ContactMode

if TYPE_CHECKING:
    from lfdc.skills_lib.learned.spec import ContactSpec, RewardMode

CONTACT_BONUS = 0.02  # per robot touching, per control tick: small beside progress
PROGRESS_SCALE: dict[ContactMode, float] = {"transport": 0.1, "rotate": 1.0}  # m, rad per unit
KEYPOINT_BONUS = 1.0  # the segment's end keypoint reached
NAIVE_SCALE = 0.1  # naive reward: the w2 weight's size, so returns compare across rewards
CONTACT_LOST_S = 2.0  # no robot touching the object this long: the push has failed
CONTACT_LOST_ALONE_S = 6.0  # ... for one pusher, which may go round the object to re-push
ROBOTS_PRESSED_S = 1.0  # robots touching each other this long: colliding, not brushing


@dataclass(frozen=True)
class StepEvents:
    """What happened in one control step (measured by the env)."""

    progress: float  # decrease of the goal error (m or rad) over the step
    error: float  # goal error after the step
    touching: int  # robots touching the object
    keypoint_reached: bool  # the goal met for the first time this episode
    failure: str | None  # why the episode failed, if it did


def ik_reward(events: StepEvents, mode: ContactMode) -> float:
    """The keypoint reward of one control step (before the w2 weight)."""
    reward = events.progress / PROGRESS_SCALE[mode] + CONTACT_BONUS * events.touching
    if events.keypoint_reached:
        reward += KEYPOINT_BONUS
    return reward


def naive_reward(events: StepEvents, mode: ContactMode) -> float:
    """The naive baseline's hand-made dense reward: progress toward the goal, nothing else
    (no keypoints, no classifier). Progress, not minus the distance: a reward that is
    negative every step teaches a policy to end episodes early by failing."""
    return NAIVE_SCALE * events.progress / PROGRESS_SCALE[mode]


def step_reward(
    mode: RewardMode, spec: ContactSpec, events: StepEvents, probability: float = 0.0
) -> float:
    """R of one control step: ``full`` w1*C + w2*IK - w3*fail, ``ik`` without C,
    ``classifier`` without IK (C and the failure penalty), ``naive`` the dense distance term
    and the failure penalty."""
    if mode == "naive":
        reward = naive_reward(events, spec.mode)
    else:
        reward = 0.0 if mode == "classifier" else spec.w2_keypoint * ik_reward(events, spec.mode)
        if mode in ("full", "classifier"):
            reward += spec.w1_classifier * probability
    if events.failure is not None:
        reward -= spec.w3_failure
    return reward


__all__ = [
    "CONTACT_LOST_ALONE_S",
    "CONTACT_LOST_S",
    "ROBOTS_PRESSED_S",
    "StepEvents",
    "ik_reward",
    "naive_reward",
    "step_reward",
]
