"""The task graph: interaction keypoints, segments between them, and their ordering.

This is the paper's task policy Pi = {(C_m, g_m, Theta_mt)}: each segment carries its class
label C_m (``label`` and the ``skill`` that executes it), its goal g_m (``goal``) and the
segment vectors Theta at its keypoints (``Keypoint.features``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from lfdc.dsl.entities import Entities
from lfdc.dsl.goals import Goal, Vec2
from lfdc.dsl.header import CompileSettings, SourceDemo
from lfdc.dsl.vocab import StrictModel

FORMAT_VERSION: Literal[1] = 1

Identifier = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")]
SkillRef = Annotated[
    str,
    Field(pattern=r"^[a-z][a-z0-9_]*@[0-9]+$", description="skill name@version, e.g. approach@1"),
]
# What a segment runs: name@version, or a bare name meaning the newest version in the library
# (``lfdc validate`` says which version that is; run and eval resolve it the same way).
SegmentSkillRef = Annotated[
    str,
    Field(
        pattern=r"^[a-z][a-z0-9_]*(@[0-9]+)?$",
        description="skill name@version (e.g. approach@1), or a bare name for the newest version",
    ),
]
# A task family's name (lfdc.sim.families); `lfdc validate` checks it is registered.
FamilyName = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
KeypointType = Literal[
    "object_robot", "object_object", "robot_robot", "behaviour_trigger", "boundary"
]
KeypointEvent = Literal["begin", "end", "appear", "leave", "start_moving", "stop_moving", "start"]


class RobotFeatures(StrictModel):
    """theta_r of the paper for one demo robot at a keypoint.

    theta_r = (phi, Ro, f(Ro), Ao, psi, omega, Rr, f(Rr), Ar): contact with an object, the
    object's position relative to the robot and whether it moves, its absolute position,
    object-object contact, robot-robot proximity, the nearest robot's relative position and
    motion, and the robot's own absolute position.
    """

    robot: int = Field(ge=0, description="marker id in the demo")
    role: str | None = None
    object: str | None = Field(default=None, description="entity id of the nearest object")
    object_contact: bool = False  # phi
    object_rel_m: Vec2 = (0.0, 0.0)  # Ro, in the robot's frame
    object_moving: bool = False  # f(Ro)
    object_abs_m: Vec2 = (0.0, 0.0)  # Ao
    object_object_contact: bool = False  # psi
    robot_near: bool = False  # omega
    robot_rel_m: Vec2 = (0.0, 0.0)  # Rr, nearest robot in this robot's frame
    robot_moving: bool = False  # f(Rr)
    robot_abs_m: Vec2 = (0.0, 0.0)  # Ar


class Keypoint(StrictModel):
    """An interaction keypoint: a moment where an interaction begins, ends or is triggered."""

    id: Identifier
    frame: int = Field(ge=0)
    time_s: float = Field(ge=0.0)
    type: KeypointType
    event: KeypointEvent = "begin"
    participants: list[str] = Field(default_factory=list, description="entity ids")
    features: list[RobotFeatures] = Field(default_factory=list)


class Provenance(StrictModel):
    """Which part of the demo a segment was compiled from."""

    frames: tuple[int, int] | None = None
    robots: list[int] = Field(default_factory=list)


class Segment(StrictModel):
    """One skill run by one or more roles between two keypoints, towards a goal."""

    id: Identifier
    roles: list[str] = Field(min_length=1)
    label: str = Field(description="class label C_m from the segment classifier")
    skill: SegmentSkillRef
    start: str = Field(description="keypoint id the segment starts at")
    end: str = Field(description="keypoint id the segment ends at")
    goal: Goal
    params: dict[str, float | int | bool | str] = Field(default_factory=dict)
    timeout_s: float = Field(default=30.0, gt=0)
    provenance: Provenance | None = None


class Edge(StrictModel):
    """``order``: target starts once source has ended. ``sync``: both start together."""

    source: str
    target: str
    kind: Literal["order", "sync"] = "order"
    at: str | None = Field(default=None, description="keypoint id the edge was inferred at")


class RewardSpec(StrictModel):
    """R = w1 * C(I) + w2 * IK_reward - w3 * IK_fail_penalty (the paper's reward)."""

    w1_classifier: float = Field(default=1.0, ge=0)
    w2_keypoint: float = Field(default=0.1, ge=0)
    w3_failure: float = Field(default=1.0, ge=0)
    keypoints: list[str] = Field(default_factory=list, description="keypoints that earn w2")


class LearnSpec(StrictModel):
    """A skill the task needs that is not in the library yet: learn it with SAC."""

    skill: SkillRef
    segments: list[str] = Field(min_length=1)
    reward: RewardSpec = RewardSpec()
    classifier_demos: int = Field(default=50, ge=1)
    budget_steps: int = Field(default=200_000, ge=1)


class TaskGraph(StrictModel):
    """A whole task file."""

    format_version: Literal[1] = FORMAT_VERSION
    task: Identifier
    family: FamilyName | None = None
    description: str = ""
    source: SourceDemo | None = None
    compiled_with: CompileSettings | None = None
    entities: Entities
    keypoints: list[Keypoint] = Field(default_factory=list)
    segments: list[Segment] = Field(min_length=1)
    edges: list[Edge] = Field(default_factory=list)
    learn: list[LearnSpec] = Field(default_factory=list)
