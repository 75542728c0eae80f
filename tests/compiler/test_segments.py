"""Segment features on hand-made tracks: what each says about a robot's piece of timeline."""

from __future__ import annotations

import math

import numpy as np

from lfdc.compiler.keypoints import find_keypoints
from lfdc.compiler.segments import RobotSegment, robot_segments
from lfdc.compiler.signals import compute_signals
from lfdc.compiler.tracks import FrameQuality, ObjectTrack, RobotTrack, Tracks
from lfdc.dsl.header import CompileSettings

N, FPS = 150, 30.0
BOX_M = 0.05
ROBOT_HALF_M = 0.02


def _tracks(robots: list[tuple[np.ndarray, np.ndarray, np.ndarray]], box_x: np.ndarray) -> Tracks:
    ones, zeros = np.ones(N, bool), np.zeros(N, bool)
    box = ObjectTrack(
        0,
        "object",
        "red",
        "box",
        (BOX_M, BOX_M),
        math.pi / 2,
        box_x,
        np.full(N, 0.3),
        np.zeros(N),
        ones,
        zeros,
        ones,
    )
    tracked = tuple(RobotTrack(i, x, y, th, ones, ones) for i, (x, y, th) in enumerate(robots))
    q = FrameQuality(ones, np.full(N, 4), np.full(N, len(robots)), zeros.astype(int), zeros, zeros)
    return Tracks("t.mp4", FPS, N, (640, 480), (0.8, 0.6), np.eye(3), tracked, (box,), q)


def _pieces(tracks: Tracks) -> list[RobotSegment]:
    settings = CompileSettings()
    sig = compute_signals(tracks, settings)
    return robot_segments(sig, find_keypoints(sig), settings.min_event_frames)


def _piece_over(pieces: list[RobotSegment], robot: int, frame: int) -> RobotSegment:
    return next(p for p in pieces if p.robot == robot and p.start <= frame < p.end)


def test_a_partner_pushing_the_box_ahead_of_a_robot_is_seen_in_that_robots_piece() -> None:
    """Robot 0 pushes the box along x from frame 30; robot 1 drives behind it at a 2 cm
    gap, never touching. To robot 1 the box is pushed by another (it trails, moving to
    contact); to robot 0 it is not: it does the pushing itself."""
    t = np.arange(N)
    box_x = 0.4 + 0.04 / FPS * np.clip(t - 30, 0, None)  # 4 cm/s
    side = np.zeros(N)
    pusher = (box_x - BOX_M / 2 - ROBOT_HALF_M - 0.001, np.full(N, 0.3), side)
    # Behind the box's back face, beside the pusher's path (y 0.3 + 4.5 cm is past both).
    trailer = (box_x - BOX_M / 2 - ROBOT_HALF_M - 0.02, np.full(N, 0.3 + 0.045), side)
    pieces = _pieces(_tracks([pusher, trailer], box_x))
    trailing = _piece_over(pieces, 1, 90)
    assert trailing.feature("contact_frac") == 0.0
    assert trailing.feature("pushed_by_other_frac") > 0.9
    pushing = _piece_over(pieces, 0, 90)
    assert pushing.feature("contact_frac") == 1.0
    assert pushing.feature("pushed_by_other_frac") == 0.0


def test_a_demonstrated_half_turn_is_a_half_turn() -> None:
    import math

    from lfdc.compiler.segments import turn_snapped

    assert turn_snapped(math.radians(166)) == math.pi  # a measured half turn, short of pi
    assert turn_snapped(math.radians(-193)) == -math.pi
    assert turn_snapped(math.radians(88)) == math.pi / 2
    assert turn_snapped(math.radians(62)) == math.radians(60)  # 15-degree grid beyond 17 deg
    assert turn_snapped(math.radians(68)) == math.radians(68)  # nowhere near either
