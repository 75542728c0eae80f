"""Right of way between robots (the executor's last safety layer over wheel commands)."""

from __future__ import annotations

import math

import numpy as np

from lfdc.runtime.avoidance import give_way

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
