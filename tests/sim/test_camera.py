"""The overhead camera: exact marker geometry, corner markers, effects from a seed."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from lfdc.markers import aruco_dictionary
from lfdc.sim.camera import OverheadCamera, project
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import CORNER_MARKER_IDS
from lfdc.sim.world import World


def detector() -> cv2.aruco.ArucoDetector:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_CONTOUR
    params.perspectiveRemoveIgnoredMarginPerCell = 0.3
    params.errorCorrectionRate = 1.0
    return cv2.aruco.ArucoDetector(aruco_dictionary("DICT_4X4_50"), params)


@pytest.fixture(scope="module")
def setup() -> tuple[World, OverheadCamera]:
    scene = generate_scene("intruder_attack", 4, robots=6)
    world = World(scene)
    world.set_wheel_speeds(np.tile([0.05, 0.08], (6, 1)))
    world.step(90)
    return world, OverheadCamera(scene.camera, scene.table)


@pytest.mark.parametrize("effects", [False, True], ids=["clean", "effects"])
def test_markers_give_ground_truth_poses(
    setup: tuple[World, OverheadCamera], effects: bool
) -> None:
    world, cam = setup
    state = world.state()
    img = cam.render(state) if effects else cam.render_clean(state)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    corners, ids, _ = detector().detectMarkers(img)
    found = {int(i): c[0] for c, i in zip(corners, ids.ravel(), strict=True)}
    assert set(found) == set(world.robot_ids) | set(CORNER_MARKER_IDS.values())
    to_table = np.linalg.inv(cam.homography_table_to_pixel)
    for k, rid in enumerate(state.robot_ids):
        c = project(to_table, found[rid])
        centre = c.mean(axis=0)
        mid = (c[0] + c[1]) / 2
        heading = math.atan2(mid[1] - centre[1], mid[0] - centre[0])
        x, y, th = state.robot_poses[k]
        assert np.hypot(centre[0] - x, centre[1] - y) < 0.002
        assert abs((heading - th + math.pi) % (2 * math.pi) - math.pi) < math.radians(2)


def test_corner_markers_fix_the_homography(setup: tuple[World, OverheadCamera]) -> None:
    world, cam = setup
    corners, ids, _ = detector().detectMarkers(cam.render(world.state()))
    found = {int(i): c[0].mean(axis=0) for c, i in zip(corners, ids.ravel(), strict=True)}
    table_pts = {46: (0.035, 0.035), 47: (0.765, 0.035), 48: (0.765, 0.565), 49: (0.035, 0.565)}
    src = np.array([table_pts[i] for i in (46, 47, 48, 49)], np.float32)
    dst = np.array([found[i] for i in (46, 47, 48, 49)], np.float32)
    h = cv2.getPerspectiveTransform(src, dst)
    probe = np.array([[0.1, 0.1], [0.4, 0.3], [0.7, 0.5]])
    assert np.abs(project(h, probe) - project(cam.homography_table_to_pixel, probe)).max() < 0.5
    # Upright markers: corner 0 -> 1 edge runs along +x, marker top towards +y (up the image).
    c46 = corners[list(ids.ravel()).index(46)][0]
    assert c46[1, 0] > c46[0, 0] and abs(c46[1, 1] - c46[0, 1]) < 3


def test_effects_are_seeded_and_tilt_is_small(setup: tuple[World, OverheadCamera]) -> None:
    world, cam = setup
    scene = world.scene
    state = world.state()
    a = OverheadCamera(scene.camera, scene.table, seed=9)
    b = OverheadCamera(scene.camera, scene.table, seed=9)
    assert np.array_equal(a.render(state), b.render(state))
    assert not np.array_equal(a.render_clean(state), a.render(state))
    straight = OverheadCamera(
        scene.camera.model_copy(
            update={"effects": scene.camera.effects.model_copy(update={"tilt_px": 0})}
        ),
        scene.table,
    )
    grid = np.array([[0, 0], [0.8, 0], [0.8, 0.6], [0, 0.6]])
    shift = np.abs(
        project(cam.homography_table_to_pixel, grid)
        - project(straight.homography_table_to_pixel, grid)
    )
    assert 0 < shift.max() < 4


def test_render_small_is_a_clean_top_view(setup: tuple[World, OverheadCamera]) -> None:
    world, cam = setup
    small = cam.render_small(world.state())
    assert small.shape == (64, 64, 3)
    assert np.array_equal(small, cam.render_small(world.state()))
    assert cam.render_small(world.state(), size=(96, 72)).shape == (72, 96, 3)


def test_local_effects_equal_whole_frame_effects(setup: tuple[World, OverheadCamera]) -> None:
    world, _ = setup
    scene = world.scene
    a = OverheadCamera(scene.camera, scene.table, seed=3)
    b = OverheadCamera(scene.camera, scene.table, seed=3)
    state = world.state()
    assert np.array_equal(a.render(state), b.render_reference(state))


def test_hand_occluder_is_seeded_covers_the_scene_and_keeps_the_fast_path(
    setup: tuple[World, OverheadCamera],
) -> None:
    from dataclasses import replace

    from lfdc.sim.scene import EffectsSpec

    world, plain = setup
    spec = world.scene.camera.model_copy(update={"effects": EffectsSpec.strong(5, hand=True)})
    cam, again = OverheadCamera(spec, world.scene.table), OverheadCamera(spec, world.scene.table)
    without = OverheadCamera(
        spec.model_copy(update={"effects": EffectsSpec.strong(5)}), world.scene.table
    )
    state = world.state()
    frame = cam.render(state)
    assert np.array_equal(frame, again.render(state))  # seeded
    assert np.array_equal(OverheadCamera(spec, world.scene.table).render_reference(state), frame)
    # The hand is a 9 x 14 cm patch of skin colour that the same camera without it lacks.
    diff = np.abs(frame.astype(int) - without.render(state).astype(int)).max(axis=2) > 40
    area_m2 = diff.sum() / cam.px_per_m**2
    assert 0.5 * math.pi * 0.045 * 0.07 < area_m2 < 1.2 * math.pi * 0.045 * 0.07
    # It sweeps: a few seconds later it is somewhere else.
    later = replace(state, time_s=state.time_s + 1.5)
    assert not np.array_equal(cam.render_clean(later), cam.render_clean(state))
    assert plain.spec.effects.hand_occluder is False


def test_a_scripted_hand_is_drawn_where_it_is_told_on_the_fast_path(
    setup: tuple[World, OverheadCamera],
) -> None:
    from lfdc.sim.camera import hand_polygon
    from lfdc.sim.scene import EffectsSpec

    world, _ = setup
    spec = world.scene.camera.model_copy(update={"effects": EffectsSpec.strong(5)})
    cam, ref = OverheadCamera(spec, world.scene.table), OverheadCamera(spec, world.scene.table)
    plain = OverheadCamera(spec, world.scene.table)
    state = world.state()
    hand = hand_polygon(np.array([0.40, 0.30]), 0.5)
    frame = cam.render(state, hand)
    assert np.array_equal(frame, ref.render_reference(state, hand))
    diff = np.abs(frame.astype(int) - plain.render(state).astype(int)).max(axis=2) > 40
    ys, xs = np.nonzero(diff)
    centre = project(np.linalg.inv(cam.homography_table_to_pixel), [[xs.mean(), ys.mean()]])[0]
    assert np.hypot(*(centre - [0.40, 0.30])) < 0.01


def test_scripted_scenes_film_their_poses_and_leave_out_hidden_robots() -> None:
    from lfdc.sim.scripted import demo_scene

    scene = demo_scene(n_frames=4, n_robots=2)
    scene.hidden = {1: [2]}
    states = list(scene.states())
    assert [s.robot_ids for s in states] == [(0, 1), (0, 1), (0,), (0, 1)]
    np.testing.assert_array_equal(states[3].robot_poses, [scene.robots[0][3], scene.robots[1][3]])
    assert len(states[0].zones) == 1 and len(states[0].objects) == 3
    cam = scene.camera()
    found = detector().detectMarkers(cv2.cvtColor(cam.render(states[2]), cv2.COLOR_BGR2GRAY))[1]
    assert sorted(found.ravel().tolist()) == [0, *CORNER_MARKER_IDS.values()]
