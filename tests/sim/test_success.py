"""Success checks on hand-made arrays: each check says yes and no, with a reason."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.sim.families import FAMILIES, UnknownFamilyError
from lfdc.sim.success import (
    Rollout,
    Verdict,
    all_sorted,
    encircled,
    line_held,
    object_at,
    object_turned,
    path_slots,
)


def ring(n: int, radius: float, centre=(0.4, 0.3), phase: float = 0.3) -> np.ndarray:
    a = phase + 2 * math.pi * np.arange(n) / n
    return np.asarray(centre) + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


@pytest.mark.parametrize("n", [3, 5])
def test_encircled_even_ring_passes(n: int) -> None:
    v = encircled(ring(n, 0.12), np.array([0.4, 0.3]), 0.12)
    assert isinstance(v, Verdict) and v.success, v.reason
    assert v.metrics["max_radius_error_m"] < 1e-9


def test_encircled_robot_off_ring_fails() -> None:
    xy = ring(3, 0.12)
    xy[1] += 0.05 * (xy[1] - [0.4, 0.3]) / 0.12
    v = encircled(xy, np.array([0.4, 0.3]), 0.12)
    assert not v.success and "robot row 1" in v.reason


def test_encircled_bunched_robots_fail() -> None:
    a = np.array([0.0, 0.5, 1.0])  # all on one side: uneven, target outside the hull
    xy = np.array([0.4, 0.3]) + 0.12 * np.stack([np.cos(a), np.sin(a)], axis=1)
    v = encircled(xy, np.array([0.4, 0.3]), 0.12)
    assert not v.success and "uneven" in v.reason


def test_encircled_frozen() -> None:
    v = encircled(ring(3, 0.12), np.array([0.4, 0.3]), 0.12)
    with pytest.raises(AttributeError):
        v.success = False  # type: ignore[misc]


def _straight_line_run(n: int, spacing: float, error: float = 0.0):
    t = 120
    leader = np.zeros((t, 3))
    leader[:, 0] = 0.3 + np.minimum(np.arange(t), 60) * 0.002  # moves, then stops
    leader[:, 1] = 0.3
    robots = np.zeros((t, n, 2))
    for k in range(t):
        robots[k] = path_slots(leader[:k, :2], leader[k], n, spacing)
    robots[-10:, -1, 1] += error
    return robots, leader


def test_line_held_passes_on_the_slots() -> None:
    robots, leader = _straight_line_run(3, 0.08)
    v = line_held(robots, leader, 0.08, dt_s=1 / 15)
    assert v.success, v.reason


def test_line_held_fails_when_a_robot_strays() -> None:
    robots, leader = _straight_line_run(3, 0.08, error=0.06)
    v = line_held(robots, leader, 0.08, dt_s=1 / 15)
    assert not v.success and "strayed" in v.reason


def test_line_held_needs_hold_time() -> None:
    robots, leader = _straight_line_run(2, 0.08)
    v = line_held(robots[:10], leader[:10], 0.08, dt_s=1 / 15, hold_s=3.0)
    assert not v.success and "recorded" in v.reason


def test_path_slots_follow_a_bend() -> None:
    path = np.array([[0.1, 0.1], [0.3, 0.1], [0.3, 0.2]])
    slots = path_slots(path[:-1], np.array([0.3, 0.2, math.pi / 2]), 2, 0.08)
    np.testing.assert_allclose(slots, [[0.3, 0.12], [0.24, 0.1]], atol=1e-9)


def test_object_at() -> None:
    assert object_at(np.array([0.5, 0.5]), np.array([0.52, 0.5])).success
    v = object_at(np.array([0.5, 0.5]), np.array([0.6, 0.5]))
    assert not v.success and v.metrics["distance_m"] == pytest.approx(0.1)


def test_object_turned() -> None:
    assert object_turned(0.1, 0.1 + math.pi - 0.01).success
    assert object_turned(0.1, 0.1 - math.pi + 0.01).success  # a half turn either way
    assert not object_turned(0.0, 2.0).success
    assert object_turned(0.0, 1.0, target_rad=1.0).success


def test_all_sorted() -> None:
    zones = [("red", (0.2, 0.1), (0.14, 0.12)), ("blue", (0.6, 0.1), (0.14, 0.12))]
    ok = all_sorted(np.array([[0.21, 0.12], [0.58, 0.09]]), ["red", "blue"], zones)
    assert ok.success
    bad = all_sorted(np.array([[0.58, 0.09], [0.21, 0.12]]), ["red", "blue"], zones)
    assert not bad.success and "red" in bad.reason


def test_judge_intruder_uses_the_intruder() -> None:
    xy = ring(3, 0.12)
    held = 15  # samples: the ring must hold for RING_HOLD_S (1 s at 15 Hz)
    robots = np.repeat(np.concatenate([xy, np.zeros((3, 1))], axis=1)[None], held, axis=0)
    rollout = Rollout(
        dt_s=1 / 15,
        robot_ids=(0, 1, 2),
        robot_poses=robots,
        object_ids=("x",),
        object_poses=np.repeat(np.array([[[0.4, 0.3, 0.0]]]), held, axis=0),
        object_kinds=("intruder",),
    )
    assert FAMILIES.get("intruder_attack").judge(rollout, radius_m=0.12).success
    assert not FAMILIES.get("intruder_attack").judge(rollout, radius_m=0.2).success
    with pytest.raises(UnknownFamilyError, match="unknown task family 'juggling'"):
        FAMILIES.get("juggling")
