"""Where a task came from: the source demonstration and the settings it was compiled with."""

from __future__ import annotations

from pydantic import Field

from lfdc.dsl.vocab import StrictModel
from lfdc.robot import DEFAULT_ROBOT

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


class SourceDemo(StrictModel):
    """The demonstration video a task was compiled from (``null`` for hand-written tasks)."""

    video: str
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    fps: float = Field(gt=0)
    frame_count: int = Field(ge=0)
    image_size: tuple[int, int] = Field(description="(width, height) in pixels")
    homography: Matrix3 = Field(description="pixel -> table metres")
    camera_profile: str = "sim_overhead"


class CompileSettings(StrictModel):
    """Thresholds the compiler used, kept so a compile can be reproduced and explained."""

    lfdc_version: str = "0.1.0"
    robot_size_m: float = Field(
        default=DEFAULT_ROBOT.size_m,
        gt=0,
        description="side of a robot's square body (the camera profile's robots.body_size_m)",
    )
    contact_distance_m: float = Field(
        default=0.0015, ge=0, description="a gap below this starts a contact (about a pixel)"
    )
    contact_release_m: float = Field(
        default=0.003, ge=0, description="a contact ends when the gap grows past this"
    )
    proximity_distance_m: float = Field(default=0.08, gt=0)
    motion_speed_mps: float = Field(default=0.01, gt=0)
    min_event_frames: int = Field(default=4, ge=1)
    velocity_half_window_frames: int = Field(
        default=3, ge=0, description="a robot's velocity: positions averaged over 2n+1 frames"
    )
    robot_turning_rad_s: float = Field(
        default=0.5, gt=0, description="a robot turning faster than this is moving"
    )
    near_distance_m: float = Field(
        default=0.04, gt=0, description="a gap below this is the approach zone of an object"
    )
    near_release_m: float = Field(
        default=0.01, ge=0, description="the approach zone is left this far past its edge"
    )
    proximity_release_ratio: float = Field(
        default=1.2, ge=1, description="two robots stop being near past this times the distance"
    )
    pushed_speed_ratio: float = Field(
        default=0.5, gt=0, description="with a robot by it, this share of the motion speed moves"
    )
    push_reach_m: float = Field(
        default=0.05, gt=0, description="a robot this close to an object can be pushing it"
    )
    object_turning_rad_s: float = Field(
        default=0.25, gt=0, description="an object turning faster than this, pushed, is moving"
    )
    slow_turn_rad_s: float = Field(
        default=0.025, gt=0, description="a pushed object turning faster over 2 s is giving"
    )
    max_turn_rad_s: float = Field(
        default=7.5, gt=0, description="no push turns an object faster (its outline jumped)"
    )
    hide_margin_frames: int = Field(
        default=3, ge=0, description="frames either side of a hide whose sightings are suspect"
    )
    classifier: str | None = Field(default=None, description="segment classifier name@version")
