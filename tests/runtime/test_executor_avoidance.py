"""Right of way between robots (the executor's last safety layer over wheel commands), and
waiting robots keeping out of the working robots' way."""

from __future__ import annotations

import math

import numpy as np

from lfdc.runtime.avoidance import give_way
from lfdc.runtime.keep_clear import keep_clear, lane_points
from lfdc.skills_lib.drive import DriveLimits

WB = 0.03


def test_a_robot_waits_for_one_in_its_way() -> None:
    poses = np.array([[0.10, 0.10, 0.0], [0.15, 0.10, math.pi / 2]])  # 1 is in front of 0
    wheels = np.array([[0.1, 0.1], [0.1, 0.1]])
    out = give_way(poses, wheels, WB)
    assert out[0].sum() == 0.0  # stops its forward motion
    np.testing.assert_allclose(out[1], wheels[1])  # the other drives on (0 is not ahead of it)


def test_head_on_the_first_passes_on_its_right_and_the_second_waits() -> None:
    poses = np.array([[0.10, 0.10, 0.0], [0.15, 0.10, math.pi]])
    wheels = np.array([[0.1, 0.1], [0.1, 0.1]])
    out = give_way(poses, wheels, WB)
    assert out[1].sum() == 0.0
    v0 = out[0].mean()
    assert 0.0 < v0 < 0.1 and out[0, 0] > out[0, 1]  # slower, veering right


def test_far_apart_or_reversing_away_is_untouched() -> None:
    poses = np.array([[0.10, 0.10, 0.0], [0.30, 0.10, math.pi]])
    wheels = np.array([[0.1, 0.1], [0.1, 0.1]])
    np.testing.assert_allclose(give_way(poses, wheels, WB), wheels)
    near = np.array([[0.10, 0.10, 0.0], [0.15, 0.10, 0.0]])
    backing = np.array([[-0.05, -0.05], [0.0, 0.0]])  # 0 reverses away from 1
    np.testing.assert_allclose(give_way(near, backing, WB), backing)


def test_a_robot_standing_still_is_passed_on_the_right_not_waited_for() -> None:
    # A robot waiting for its turn (colour sorting) never moves off by itself: waiting for
    # it stalled the approach for good.
    poses = np.array([[0.10, 0.10, 0.0], [0.15, 0.10, math.pi / 2]])
    wheels = np.array([[0.1, 0.1], [0.0, 0.0]])
    out = give_way(poses, wheels, WB)
    assert 0.0 < out[0].mean() < 0.1 and out[0, 0] > out[0, 1]  # slower, veering right
    np.testing.assert_allclose(out[1], 0.0)


LIMITS = DriveLimits(max_wheel_speed_mps=0.2, wheel_base_m=WB)


def test_a_waiting_robot_drives_away_from_the_work_and_the_others_stay() -> None:
    poses = np.array([[0.30, 0.30, 0.0], [0.36, 0.30, 0.0], [0.60, 0.30, 0.0]])
    waiting = np.array([True, False, True])
    lane = lane_points(np.array([0.36, 0.30]), np.array([0.36, 0.50]))  # robot 1 works up
    out = keep_clear(poses, waiting, lane, (0.8, 0.6), LIMITS)
    assert out[0].mean() < 0.0  # its back faces away from the lane: it reverses (-x)
    np.testing.assert_allclose(out[1:], 0.0)  # working, and far enough away
    # Pressed against the table's edge, it slides along it instead of into it.
    edge = np.array([[0.02, 0.30, math.pi / 2]])
    out = keep_clear(edge, np.array([True]), np.array([[0.07, 0.28]]), (0.8, 0.6), LIMITS)
    assert out[0].mean() > 0.0  # along +y, the way it faces, away from the point below it


def test_lane_points_are_evenly_spaced_and_include_both_ends() -> None:
    points = lane_points(np.array([0.0, 0.0]), np.array([0.1, 0.0]), step_m=0.02)
    assert len(points) == 6
    np.testing.assert_allclose(points[[0, -1]], [[0.0, 0.0], [0.1, 0.0]])
