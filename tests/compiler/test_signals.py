"""Debounce and hysteresis: jitter makes no interactions."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from lfdc.compiler.keypoints import _changes, find_keypoints
from lfdc.compiler.segments import robot_segments
from lfdc.compiler.signals import (
    angular_speed,
    compute_signals,
    debounce,
    hold_through,
    hysteresis,
    point_polygon_gap,
    speed,
)
from lfdc.compiler.tracks import FrameQuality, ObjectTrack, RobotTrack, Tracks
from lfdc.dsl.header import CompileSettings


def test_hysteresis_ignores_jitter_around_one_threshold() -> None:
    rng = np.random.default_rng(0)
    gap = np.concatenate(
        [np.linspace(0.05, 0.004, 50), np.full(50, 0.006), np.linspace(0.006, 0.05, 50)]
    )
    noisy = gap + rng.normal(0, 0.0015, gap.shape)
    contact = hysteresis(noisy, 0.006, 0.012)
    assert len(_changes(contact)) == 2  # one begin, one end


def test_debounce_removes_short_runs_only() -> None:
    mask = np.array([0] * 10 + [1] * 2 + [0] * 10 + [1] * 20 + [0] * 1 + [1] * 10, dtype=bool)
    out = debounce(mask, 4)
    assert not out[10:12].any()  # a 2-frame blip is gone
    assert out[22:52].all()  # a 1-frame dropout inside a long contact is bridged
    assert len(_changes(out)) == 1


def test_polygon_gap_is_zero_inside_and_euclidean_outside() -> None:
    square = np.array([[[1, 1], [-1, 1], [-1, -1], [1, -1]]], dtype=float).repeat(3, axis=0)
    px, py = np.array([0.0, 2.0, 2.0]), np.array([0.0, 0.0, 2.0])
    np.testing.assert_allclose(point_polygon_gap(px, py, square), [0.0, 1.0, np.sqrt(2)])


def test_hold_through_keeps_only_changes_seen_across_a_hide() -> None:
    contact = np.array([1] * 10 + [0] * 5 + [1] * 10 + [0] * 20, dtype=bool)
    hidden = np.zeros(45, dtype=bool)
    hidden[8:20] = True  # the end and the new begin both fell under the hand
    out = hold_through(contact, hidden)
    assert out[:25].all() and len(_changes(out)) == 2  # begin at 0, one end at 25
    hidden[:] = False
    hidden[20:30] = True  # the contact ends under the hand: that change stays
    assert len(_changes(hold_through(contact, hidden))) == len(_changes(contact))


def test_an_outline_jumping_for_half_a_second_is_not_a_turn() -> None:
    """A still box's outline joined by its zone's border reads 18 degrees off for 16 frames,
    twice; a box pivoting on a corner turns 22 degrees in 5 frames. Only the pivot turns."""
    cfg = CompileSettings()
    theta = np.full(120, math.radians(-20.0))
    theta[30:46] = theta[60:76] = math.radians(-0.1)
    assert angular_speed(theta, 30.0, cfg.max_turn_rad_s).max() < cfg.object_turning_rad_s
    pivot = np.full(120, math.radians(-3.0))
    pivot[60:] = math.radians(-25.0)
    pivot[60:65] = np.radians(np.linspace(-7.0, -25.0, 5))
    assert angular_speed(pivot, 30.0, cfg.max_turn_rad_s)[62] > cfg.object_turning_rad_s


def test_a_one_frame_glitch_is_not_motion() -> None:
    x = np.full(60, 0.3)
    x[0] += 0.003  # the first frame of a noisy video, 3 mm off
    assert speed(x, np.zeros(60), 30.0).max() < 0.001
    ramp = 0.3 + 0.05 * np.clip(np.arange(60) - 30, 0, None) / 30  # 5 cm/s from frame 30
    v = speed(ramp, np.zeros(60), 30.0)
    assert v[:26].max() < 0.005 and abs(v[45] - 0.05) < 0.002


def _one_robot_one_box(
    box_x: np.ndarray, robot_x: float, box_theta: np.ndarray | None = None
) -> Tracks:
    n = len(box_x)
    ones, zeros = np.ones(n, bool), np.zeros(n, bool)
    robot = RobotTrack(0, np.full(n, robot_x), np.full(n, 0.3), np.zeros(n), ones, ones)
    box = ObjectTrack(
        0,
        "object",
        "red",
        "box",
        (0.05, 0.05),
        math.pi / 2,
        box_x,
        np.full(n, 0.3),
        np.zeros(n) if box_theta is None else box_theta,
        ones,
        zeros,
        ones,
    )
    q = FrameQuality(ones, np.full(n, 4), ones.astype(int), ones.astype(int), zeros, zeros)
    return Tracks("t.mp4", 30.0, n, (640, 480), (0.8, 0.6), np.eye(3), (robot,), (box,), q)


def test_a_slow_drift_is_motion_only_with_a_robot_by_the_object() -> None:
    n = 120
    creep = 0.4 + 0.008 * np.clip((np.arange(n) - 40) / 40, 0, 1)  # 8 mm in 40 frames: 6 mm/s
    far = compute_signals(_one_robot_one_box(creep, 0.1), CompileSettings())
    assert not far.object_moving.any()  # a hand's doing, not a push
    by = compute_signals(_one_robot_one_box(creep, 0.4 - 0.025 - 0.02 - 0.01), CompileSettings())
    assert by.object_moving[50:70, 0].all()  # a robot 1 cm off its side: pushed
    fast = 0.4 + 0.1 * np.clip((np.arange(n) - 40) / 60, 0, 1)  # 5 cm/s: a leader drives itself
    alone = compute_signals(_one_robot_one_box(fast, 0.1), CompileSettings())
    assert alone.object_moving[50:90, 0].all()


def test_a_slow_sustained_turn_gives_under_a_push() -> None:
    """Two robots turning a heavy box at 3 degrees a second: far below a push's usual turn,
    so no motion with a start and a stop, but the box gives. The outline's jitter, as big
    from frame to frame, does not."""
    n, fps = 300, 30.0
    t = np.arange(n) / fps
    turn = np.clip(t - 3.0, 0.0, 4.0) * math.radians(3.0)  # frames 90-210
    jitter = np.random.default_rng(0).normal(0.0, math.radians(1.0), n)
    box_x = np.full(n, 0.4)
    by = 0.4 - 0.025 - 0.02  # the robot's front on the box's left side
    pushed = compute_signals(_one_robot_one_box(box_x, by, turn + jitter), CompileSettings())
    assert pushed.object_giving[110:190, 0].all() and not pushed.object_moving.any()
    assert not pushed.object_giving[:60, 0].any() and not pushed.object_giving[240:, 0].any()
    # The pusher's timeline is cut where the box starts and stops giving, though no
    # keypoint marks either, and the piece between says the box moved all along.
    settings = CompileSettings()
    pieces = robot_segments(pushed, find_keypoints(pushed), settings.min_event_frames)
    turning = [p for p in pieces if abs(p.start - 90) <= 10 and abs(p.end - 210) <= 10]
    assert len(turning) == 1 and turning[0].feature("object_moving_frac") == 1.0
    alone = compute_signals(_one_robot_one_box(box_x, 0.1, turn + jitter), CompileSettings())
    assert not alone.object_giving.any()  # no robot by it: the outline's doing
    still = compute_signals(_one_robot_one_box(box_x, by, jitter), CompileSettings())
    assert not still.object_giving.any()


def test_a_contact_is_held_through_frames_only_interpolated() -> None:
    """Frames of a partial view, bridged from the whole sightings around them, are the
    interpolation's: a contact on both sides of them stays on through them."""
    n = 60
    robot_x = 0.3 - 0.025 - 0.02  # the robot's front touches the box's left side
    box_x = np.full(n, 0.3)
    box_x[25:35] += 0.004  # the bridge of a push seen in part drifts 4 mm off the robot
    tracks = _one_robot_one_box(box_x, robot_x)
    assert compute_signals(tracks, CompileSettings()).contact[25:35, 0, 0].sum() < 10
    box = tracks.objects[0]
    seen = box.observed.copy()
    seen[25:35] = False
    bridged = replace(box, observed=seen, partial=~seen)
    held = compute_signals(replace(tracks, objects=(bridged,)), CompileSettings())
    assert held.contact[:, 0, 0].all()


def test_an_object_pushed_under_a_hand_waits_for_its_pusher() -> None:
    """A box hidden in frames 20-59 and found 3 cm on; the robot, 1 cm short of it when
    the hand came, drove on at 1 mm a frame. The box stood until the robot reached it
    (frame 30): the contact begins then, not when a chord's drift lets the robot catch up."""
    n = 90
    f = np.arange(n)
    robot_x = 0.245 + 0.001 * np.clip(f - 20, 0, 40)
    box_x = 0.30 + 0.001 * np.clip(f - 30, 0, 30)  # the truth: pushed from frame 30
    hidden = (f >= 20) & (f < 60)
    chord = box_x.copy()
    chord[hidden] = np.interp(f[hidden], [19, 60], [box_x[19], box_x[60]])
    tracks = _one_robot_one_box(chord, 0.0)
    robot = replace(tracks.robots[0], x=robot_x)
    box = replace(tracks.objects[0], observed=~hidden, occluded=hidden)
    sig = compute_signals(replace(tracks, robots=(robot,), objects=(box,)), CompileSettings())
    begin = int(np.argmax(sig.contact[:, 0, 0]))
    assert 27 <= begin <= 30
    np.testing.assert_allclose(sig.object_xy[:, 0, 0], box_x, atol=1e-3)


def test_a_contact_is_held_through_a_robots_hide_and_the_sightings_beside_it() -> None:
    """A robot pushing a box goes under a hand for frames 25-39; its bridge drifts 4 mm
    off the box, and the box's first sightings after the hide are still 3.5 mm off. The
    contact holds on through both. A robot that only reaches the box while hidden keeps
    that contact: it may truly have got there unseen."""
    n = 70
    f = np.arange(n)
    touching = 0.3 - 0.025 - 0.02
    robot_x = np.full(n, touching)
    robot_x[25:40] -= 0.004 * np.sin(np.linspace(0, math.pi, 15))
    box_x = np.full(n, 0.3)
    box_x[40:42] += 0.0035  # a hand's blurred edge beside the box as it leaves
    tracks = _one_robot_one_box(box_x, 0.0)
    hidden = (f >= 25) & (f < 40)
    robot = replace(tracks.robots[0], x=robot_x, observed=~hidden)
    box_hidden = (f >= 32) & (f < 40)
    box = replace(tracks.objects[0], observed=~box_hidden, partial=box_hidden)
    sig = compute_signals(replace(tracks, robots=(robot,), objects=(box,)), CompileSettings())
    assert sig.contact[:, 0, 0].all()
    seen = replace(tracks, robots=(replace(robot, observed=np.ones(n, bool)),))
    ended = compute_signals(seen, CompileSettings()).contact[:, 0, 0]
    assert not ended[25:40].all() and not ended[40:42].all()  # the same seen: it did end
    reach = np.full(n, touching - 0.01)
    reach[28:37] = touching  # in contact only while hidden
    sig = compute_signals(
        replace(tracks, robots=(replace(robot, x=reach),), objects=(box,)), CompileSettings()
    )
    assert sig.contact[28:37, 0, 0].all() and not sig.contact[:25, 0, 0].any()


def test_a_robot_first_seen_late_came_near_when_first_seen() -> None:
    """Robot 1 is under a hand from the start and first seen at frame 30, beside robot 0:
    they came together unseen, so their proximity begins at frame 30, not at frame 0 (where
    only robot 1's first sighting, carried back, puts it). Within the half-second lead-in,
    a first sighting is where the robot was all along. A robot seen at frames 0-1, then
    hidden until 30, is judged by its bridge across the hide."""
    n = 60
    tracks = _one_robot_one_box(np.full(n, 0.6), 0.2)
    ones = np.ones(n, bool)
    near_x = np.full(n, 0.25)  # 5 cm from robot 0 in every frame it has a position

    def with_robot_1(x: np.ndarray, first_seen: int) -> np.ndarray:
        seen = np.arange(n) >= first_seen
        robot = RobotTrack(1, np.where(seen, x, np.nan), np.full(n, 0.3), np.zeros(n), seen, seen)
        both = replace(tracks, robots=(tracks.robots[0], robot))
        return compute_signals(both, CompileSettings()).robot_near[:, 0, 1]

    late = with_robot_1(near_x, 30)
    assert not late[:30].any() and late[30:].all()
    assert with_robot_1(near_x, 10).all()  # seen within the lead-in: near all along
    # Seen far at frames 0-1, hidden, found near at 30: the bridge closes in across the
    # hide, and the proximity begins where it does, not at frame 0.
    x = np.where(np.arange(n) < 30, 0.4 - 0.15 * np.arange(n) / 30, 0.25)
    seen = (np.arange(n) < 2) | (np.arange(n) >= 30)
    bridged = RobotTrack(1, x, np.full(n, 0.3), np.zeros(n), seen, ones)
    near = compute_signals(
        replace(tracks, robots=(tracks.robots[0], bridged)), CompileSettings()
    ).robot_near[:, 0, 1]
    assert not near[:10].any() and near[30:].all()
