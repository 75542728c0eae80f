"""One demonstration as the goal classifier reads it: compiled from its video, pixels only.

The compiler's tracks and keypoints say where the learned segment starts and ends, where the
goal is (the zone the goal names, or the object's own pose at the segment's start) and where
every body was in every frame. Nothing here reads a demo's ``.truth.json``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfdc.angles import wrap_angle
from lfdc.compiler.tracks import ObjectTrack, Tracks
from lfdc.dsl.goals import ObjectPoseGoal
from lfdc.dsl.graph import Segment, TaskGraph
from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.goal_view import table_to_pixel_from_tracks

# A demo whose tracked end pose misses its goal by more than this many tolerances is left
# out: its "goal reached" frames would teach the classifier a wrong goal. Tracking error
# (a few mm, ~1 degree) is what the slack is for.
GOAL_CHECK_SLACK = 2.0
# A painted mark makes an object's heading unique: its track's symmetry is a full turn.
FULL_TURN_RAD = 2 * math.pi


class GoalDataError(LfdcError):
    """Demos cannot make a goal-classifier dataset (none given, no such segment, no goal)."""


@dataclass(frozen=True)
class GoalDemo:
    """What one compiled demo says about the learned segment's goal (table metres, radians)."""

    video: Path
    segment_id: str
    start_frame: int  # the segment's start keypoint
    end_frame: int  # its end keypoint: frames after it show the goal reached
    frame_count: int
    table_size_m: tuple[float, float]
    table_to_pixel: np.ndarray  # 3x3, from the compiler's corner-marker fit
    view_centre_xy: tuple[float, float]
    view_heading_rad: float
    goal_xy: tuple[float, float]  # the goal of the object's centre
    goal_theta: float | None  # the goal heading (rotate), None when any heading will do
    position_tolerance_m: float
    rotation_tolerance_rad: float
    object_track: ObjectTrack
    zone_track: ObjectTrack | None
    tracks: Tracks

    def object_pose(self, frame: int) -> np.ndarray:
        """The tracked (x, y, theta) of the object in ``frame`` (NaN where not tracked)."""
        o = self.object_track
        return np.array([o.x[frame], o.y[frame], o.theta[frame]])

    def meets_goal(
        self, pose: np.ndarray, slack: float = 1.0, turn_slack: float | None = None
    ) -> bool:
        """Whether ``pose`` meets the goal within ``slack`` times its position tolerance and
        ``turn_slack`` (default ``slack``) times its rotation tolerance."""
        if not np.all(np.isfinite(pose[:2])):
            return False
        dist = math.hypot(pose[0] - self.goal_xy[0], pose[1] - self.goal_xy[1])
        if dist > slack * self.position_tolerance_m:
            return False
        if self.goal_theta is None:
            return True
        turn_err = abs(float(wrap_angle(pose[2] - self.goal_theta)))
        turn_slack = slack if turn_slack is None else turn_slack
        return math.isfinite(turn_err) and turn_err <= turn_slack * self.rotation_tolerance_rad

    @property
    def marked(self) -> bool:
        """The object carries a heading mark (its track tells a full turn from none)."""
        return self.object_track.symmetry_rad >= FULL_TURN_RAD - 1e-6


def learned_segment(task: TaskGraph, segment_id: str | None = None) -> Segment:
    """The segment ``segment_id`` of ``task`` (default: the first one its ``learn:`` names)."""
    if segment_id is None:
        if not task.learn:
            raise GoalDataError(f"task '{task.task}' has no 'learn:' entry naming a segment")
        segment_id = task.learn[0].segments[0]
    for seg in task.segments:
        if seg.id == segment_id:
            if not isinstance(seg.goal, ObjectPoseGoal):
                raise GoalDataError(
                    f"segment '{segment_id}': a goal classifier needs an 'object_pose' goal, "
                    f"got '{seg.goal.type}'"
                )
            return seg
    ids = ", ".join(s.id for s in task.segments)
    raise GoalDataError(f"task '{task.task}' has no segment '{segment_id}' (segments: {ids})")


def _match_segment(demo_task: TaskGraph, seg: Segment, video: Path) -> Segment:
    """The demo's segment for ``seg``: the same id, else the only one with its label."""
    for s in demo_task.segments:
        if s.id == seg.id and isinstance(s.goal, ObjectPoseGoal):
            return s
    same = [s for s in demo_task.segments if s.label == seg.label]
    if len(same) == 1 and isinstance(same[0].goal, ObjectPoseGoal):
        return same[0]
    raise GoalDataError(f"{video}: compiled demo has no '{seg.id}' ({seg.label}) segment")


def _track(tracks: Tracks, track_id: int | None, what: str, video: Path) -> ObjectTrack:
    for o in tracks.objects:
        if o.track_id == track_id:
            return o
    raise GoalDataError(f"{video}: compiled demo has no track for {what} (track {track_id})")


def goal_demo_from_compile(
    video: Path, demo_task: TaskGraph, tracks: Tracks, seg: Segment
) -> GoalDemo:
    """Read the learned segment's frames, goal and view out of one compiled demo."""
    s = _match_segment(demo_task, seg, video)
    # The demo names the frames and the tracks; the task file names the goal itself (a demo
    # compiled alone estimates its own turn, e.g. 165 degrees for a half turn).
    goal, seen = seg.goal, s.goal
    assert isinstance(goal, ObjectPoseGoal) and isinstance(seen, ObjectPoseGoal)
    frames = {k.id: k.frame for k in demo_task.keypoints}
    start, end = frames[s.start], frames[s.end]
    ents = demo_task.entities
    obj_ent = next((o for o in ents.objects if o.id == seen.object), None)
    obj = _track(tracks, obj_ent.demo_track if obj_ent else None, f"object '{seen.object}'", video)
    zone_ent = next((z for z in ents.zones if z.id == seen.reference), None)
    zone = None
    if zone_ent is not None:
        zone = _track(tracks, zone_ent.demo_track, f"zone '{seen.reference}'", video)
        centre, heading = (float(zone.x[0]), float(zone.y[0])), 0.0
    elif seen.reference == seen.object:
        pose = (float(obj.x[start]), float(obj.y[start]), float(obj.theta[start]))
        if not all(math.isfinite(v) for v in pose):
            raise GoalDataError(f"{video}: '{seen.object}' not tracked at frame {start}")
        centre, heading = (pose[0], pose[1]), pose[2]
    else:
        raise GoalDataError(
            f"{video}: goal reference '{seen.reference}' is neither a zone nor '{seen.object}'"
        )
    ox, oy = goal.offset_m
    co, si = math.cos(heading), math.sin(heading)
    goal_xy = (centre[0] + co * ox - si * oy, centre[1] + si * ox + co * oy)
    goal_theta = None if goal.rotation_rad is None else heading + goal.rotation_rad
    return GoalDemo(
        video=video,
        segment_id=s.id,
        start_frame=start,
        end_frame=end,
        frame_count=tracks.frame_count,
        table_size_m=tracks.table_size_m,
        table_to_pixel=table_to_pixel_from_tracks(tracks.homography),
        view_centre_xy=centre,
        view_heading_rad=heading,
        goal_xy=goal_xy,
        goal_theta=goal_theta,
        position_tolerance_m=goal.position_tolerance_m,
        rotation_tolerance_rad=goal.rotation_tolerance_rad,
        object_track=obj,
        zone_track=zone,
        tracks=tracks,
    )


def compile_goal_demo(
    video: str | os.PathLike[str], seg: Segment, compile_cache: Path | None = None
) -> GoalDemo:
    """Compile ``video`` (pixels only) and read the goal of its segment like ``seg``."""
    from lfdc.skills_lib.learned.compiled import compile_demo

    path = Path(video)
    result = compile_demo(path, compile_cache)
    return goal_demo_from_compile(path, result.task, result.tracks, seg)


def check_demo_goal(demo: GoalDemo) -> str | None:
    """Why the demo cannot teach its goal (its tracked end misses it), or None when it can."""
    last = demo.frame_count - 1
    pose = demo.object_pose(last)
    if demo.end_frame >= last:
        return "the segment ends at the video's last frame: no goal frames"
    if not demo.meets_goal(pose, GOAL_CHECK_SLACK):
        return f"the tracked end pose {np.round(pose, 3).tolist()} misses the goal"
    return None


def demo_videos(demos_dir: Path) -> list[Path]:
    """The demo videos (``*.mp4``) in ``demos_dir``, sorted by name."""
    if not demos_dir.is_dir():
        raise GoalDataError(f"{demos_dir}: no such demos folder")
    from lfdc.skills_lib.learned.compiled import demo_video_files

    videos = demo_video_files(demos_dir)
    if not videos:
        raise GoalDataError(
            f"{demos_dir}: no demo videos (*.mp4); record some with `lfdc demo record`"
        )
    return videos
