"""What really happened in a demonstration video, frame by frame.

Saved beside each video as ``<video>.truth.json``. It exists to *measure* the compiler
(tracking error, keypoint timing, segment labels); the compiler must never read it. Per-frame
arrays are stored in columns of rounded floats to keep the file small.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from lfdc.dsl.vocab import StrictModel
from lfdc.errors import LfdcError
from lfdc.files import atomic_write_text

SkillName = Literal["approach", "move_to_contact", "detach", "retreat", "transport", "rotate"]
ContactKind = Literal["object_robot", "object_object", "robot_robot"]


class RobotTrack(StrictModel):
    """One robot's pose in every frame (m, m, rad)."""

    id: int
    x: list[float]
    y: list[float]
    theta: list[float]


class ObjectTrack(StrictModel):
    """One object's description and pose in every frame; ``visible`` is False before it appears."""

    id: str
    kind: str
    shape: str
    colour: str
    size_m: float
    x: list[float]
    y: list[float]
    theta: list[float]
    visible: list[bool]


class ContactEvent(StrictModel):
    """Two bodies started (``begin``) or stopped (``end``) touching at ``frame``."""

    frame: int
    kind: ContactKind
    a: str
    b: str
    event: Literal["begin", "end"]


class SkillInterval(StrictModel):
    """A robot executed ``skill`` over frames ``start_frame..end_frame`` (inclusive)."""

    robot: int
    skill: SkillName
    start_frame: int
    end_frame: int
    target: str | None = None


class ZoneTruth(StrictModel):
    """A goal zone as painted on the table."""

    id: str
    colour: str
    x: float
    y: float
    width_m: float
    height_m: float


class DemoGroundTruth(StrictModel):
    """Ground truth of one recorded demonstration."""

    version: Literal[1] = 1
    task: str
    seed: int
    fps: float
    frame_count: int
    width_px: int
    height_px: int
    table_width_m: float
    table_height_m: float
    homography_table_to_pixel: list[list[float]]
    robots: list[RobotTrack]
    objects: list[ObjectTrack]
    zones: list[ZoneTruth] = Field(default_factory=list)
    contacts: list[ContactEvent] = Field(default_factory=list)
    skills: list[SkillInterval] = Field(default_factory=list)
    success: bool = False

    @model_validator(mode="after")
    def _one_pose_per_frame(self) -> DemoGroundTruth:
        if self.frame_count < 0 or self.fps <= 0:
            raise ValueError(f"frame_count {self.frame_count} and fps {self.fps} must be positive")
        tracks: list[RobotTrack | ObjectTrack] = [*self.robots, *self.objects]
        for track in tracks:
            series = [track.x, track.y, track.theta]
            if isinstance(track, ObjectTrack):
                series.append(track.visible)  # type: ignore[arg-type]
            if any(len(s) != self.frame_count for s in series):
                raise ValueError(f"track of '{track.id}' does not have {self.frame_count} frames")
        return self

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write atomically as compact JSON."""
        atomic_write_text(path, json.dumps(self.model_dump(mode="json"), separators=(",", ":")))
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> DemoGroundTruth:
        """Read a truth file written by :meth:`save`; a bad one is one located line."""
        from lfdc.jsonfile import load_json_model

        return load_json_model(
            cls, path, lambda message: LfdcError(f"{message} (a ground-truth file)")
        )

    def robot_poses(self, frame: int) -> dict[int, np.ndarray]:
        """Robot id -> (x, y, theta) at ``frame``."""
        return {r.id: np.array([r.x[frame], r.y[frame], r.theta[frame]]) for r in self.robots}


def truth_path_for(video: str | os.PathLike[str]) -> Path:
    """``demo.mp4`` -> ``demo.mp4.truth.json``."""
    p = Path(video)
    return p.with_name(p.name + ".truth.json")


def contact_kind(a: str, b: str) -> ContactKind | None:
    """Classify a touching pair by its names; wall contacts are not recorded."""
    if a == "wall" or b == "wall":
        return None
    ra, rb = a.startswith("robot:"), b.startswith("robot:")
    if ra and rb:
        return "robot_robot"
    if ra or rb:
        return "object_robot"
    return "object_object"
