"""Occluders: a hand over the table is found where it is, and what it hides is held."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from lfdc.compiler.vision import default_profile, track_video
from lfdc.compiler.vision.filters import bridge_gaps
from lfdc.compiler.vision.occluders import OccluderMap
from lfdc.compiler.vision.profile import OccluderSpec, TrackingSpec
from lfdc.sim.camera import OverheadCamera
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import EffectsSpec
from lfdc.sim.scripted import ScriptedObject, ScriptedScene
from lfdc.sim.world import World

FPS = 30.0


def _occluders_of(scene, effects: EffectsSpec, frames: int) -> tuple[OccluderMap, OverheadCamera]:
    """Film a still world for ``frames`` frames through the simulator's camera."""
    world = World(scene)
    camera = OverheadCamera(scene.camera.model_copy(update={"effects": effects}), scene.table)
    profile = default_profile()
    occ = OccluderMap(
        profile.tracking.occluders,
        (scene.table.width_m, scene.table.height_m),
        profile.object_profile(),
    )
    to_table = np.linalg.inv(camera.homography_table_to_pixel)
    state = world.state()
    robots = [(float(x), float(y)) for x, y, _ in state.robot_poses]
    for i in range(frames):
        occ.update(i, camera.render(replace(state, time_s=i / FPS)), to_table, robots)
    occ.finish()
    return occ, camera


def _cells_inside(occ: OccluderMap, outline_m: np.ndarray) -> np.ndarray:
    """Grid cells whose centre lies inside a table-metre outline."""
    mask = np.zeros((occ.rows, occ.cols), np.uint8)
    pts = np.round(outline_m / occ.cell - 0.5).astype(np.int32)
    cv2.fillPoly(mask, [pts], 1)
    return mask > 0


@pytest.mark.parametrize("task", ["colour_sorting", "object_transport"])
def test_simulated_hand_is_found_where_it_is(task: str) -> None:
    """The camera's hand, against its true outline: zones, objects and robots are not hands."""
    scene = generate_scene(task, 11)
    frames = 150  # five seconds: most of a sweep across the table and back
    occ, camera = _occluders_of(scene, EffectsSpec.strong(11, hand=True), frames)
    w, h = scene.table.width_m, scene.table.height_m
    ious = []
    for i in range(frames):
        outline = camera.hand_outline(i / FPS)
        assert outline is not None
        on_table = (outline.min(axis=0) > 0.03).all() and (
            outline.max(axis=0) < (w - 0.03, h - 0.03)
        ).all()
        if not on_table:
            continue
        truth = _cells_inside(occ, outline)
        found = occ.masks.get(i, np.zeros_like(truth))
        ious.append((truth & found).sum() / (truth | found).sum())
    assert len(ious) > 30
    assert np.median(ious) >= 0.7, f"median IoU {np.median(ious):.2f}"
    assert min(ious) >= 0.4


@pytest.mark.parametrize("task", ["colour_sorting", "object_transport"])
def test_no_hand_no_occluder(task: str) -> None:
    scene = generate_scene(task, 11)
    occ, _ = _occluders_of(scene, EffectsSpec.strong(11), 60)
    assert not occ.masks


def _box_scene(hand: bool, n: int = 150) -> ScriptedScene:
    """A box hidden for 2.5 s (75 frames, past the profile's 45-frame bridge) and found
    5 cm further on: under a hand, or simply gone (drawn off the table) without one."""
    x = np.full(n, 0.40)
    x[105:] = 0.45  # it moved while hidden
    if not hand:
        x[30:105] = 5.0
    box = ScriptedObject("yellow", "box", 0.05, x, np.full(n, 0.30), np.full(n, 0.2))
    path: list[tuple[float, float] | None] = [
        (0.40 if i < 70 else 0.45, 0.30) if hand and 26 <= i < 109 else None for i in range(n)
    ]
    robots = {0: np.tile([0.15, 0.15, 0.0], (n, 1))}
    return ScriptedScene(
        n_frames=n,
        robots=robots,
        objects=[box],
        effects=EffectsSpec(noise_sigma=3.0, blur_sigma_px=0.8),
        hand_path=path,
    )


@pytest.mark.parametrize("hand", [True, False])
def test_a_box_under_a_hand_is_held_and_a_gone_one_is_not(tmp_path: Path, hand: bool) -> None:
    scene = _box_scene(hand)
    tracks = track_video(scene.write(tmp_path / "box.mp4"))
    boxes = [o for o in tracks.objects if o.colour == "yellow"]
    if not hand:
        assert not tracks.quality.occluder_cells.any()
        assert all(not b.valid[40:95].any() for b in boxes), "gone, so not tracked"
        return
    assert tracks.quality.occluder_cells[35:100].all()
    (box,) = boxes  # one track through the hide, not one before and one after
    assert box.valid.all()
    assert box.occluded[35:100].all() and not box.observed[35:100].any()
    truth_x = scene.objects[0].x
    assert np.abs(box.x[:26] - truth_x[:26]).max() < 0.003
    assert np.abs(box.x[112:] - truth_x[112:]).max() < 0.003


def test_without_occluder_detection_the_hidden_box_is_lost(tmp_path: Path) -> None:
    """The same hand-hidden box with occluders switched off in the profile: what holds it
    above is the occluder, not the gap bridging."""
    profile = default_profile()
    off = profile.tracking.model_copy(update={"occluders": OccluderSpec(enabled=False)})
    profile = profile.model_copy(update={"tracking": off})
    scene = _box_scene(hand=True)
    tracks = track_video(scene.write(tmp_path / "box.mp4"), profile)
    assert not tracks.quality.occluder_cells.any()
    boxes = [o for o in tracks.objects if o.colour == "yellow"]
    assert len(boxes) > 1 or not boxes[0].valid.all()


def test_covered_frames_do_not_count_towards_a_gap() -> None:
    n = 100
    x = np.where(np.arange(n) < 50, 0.2, 0.3)
    y, th = np.zeros(n), np.zeros(n)
    have = np.ones(n, bool)
    have[20:80] = False  # 60 frames, and it moved 10 cm
    assert not bridge_gaps(x.copy(), y.copy(), th.copy(), have, 45, 0.01)[20:80].any()
    excused = np.zeros(n, bool)
    excused[30:70] = True  # 40 of them covered: 20 unexplained
    valid = bridge_gaps(x.copy(), y.copy(), th.copy(), have, 45, 0.01, excused=excused)
    assert valid.all()


def test_a_hide_is_bridged_by_its_chord_without_rates_across_hides() -> None:
    # Still until frame 20, hidden 20..60, then pushed off at 1 mm a frame.
    n = 80
    f = np.arange(n)
    x = 0.2 + np.where(f > 60, (f - 60) * 0.001, 0.0)
    y, th = np.zeros(n), np.zeros(n)
    have = (f < 20) | (f > 60)
    excused = ~have
    swung = x.copy()
    bridge_gaps(swung, y.copy(), th.copy(), have, 10, 0.01, excused=excused)
    chord = x.copy()
    bridge_gaps(
        chord, y.copy(), th.copy(), have, 10, 0.01, excused=excused, rates_across_hides=False
    )
    # The end rate bends the bridge back behind where the box stood: it seems to move early.
    assert swung[20:61].min() < 0.2 - 0.003
    np.testing.assert_allclose(chord[19:62], np.linspace(chord[19], chord[61], 43), atol=1e-12)
    assert chord[20:61].min() >= 0.2 and chord[20:61].max() <= x[61]


@pytest.mark.parametrize(("end_rate_deg", "turn_deg"), [(1.4, 184.2), (0.0, -175.8)])
def test_a_half_turn_under_a_hand_goes_the_way_the_ends_turn(
    end_rate_deg: float, turn_deg: float
) -> None:
    # Still at 140 deg until frame 20, hidden 20..60, seen again at -35.8 deg and turning
    # on at end_rate_deg a frame: either way round is about half a turn.
    n = 80
    f = np.arange(n)
    th = np.where(f < 20, np.radians(140.0), np.radians(-35.8 + end_rate_deg * (f - 61)))
    x, y = np.full(n, 0.3), np.full(n, 0.3)
    have = (f < 20) | (f > 60)
    bridge_gaps(x, y, th, have, 10, 0.01, excused=~have)
    turned = np.diff(np.unwrap(th[19:62]))
    assert np.degrees(turned.sum()) == pytest.approx(turn_deg)
    assert (np.sign(turned) == np.sign(turn_deg)).all()  # one way round, no doubling back


def _track(rows: dict[int, tuple[float, float, bool]], area: float = 0.0064):
    from lfdc.compiler.vision.filters import ConstantVelocityKalman
    from lfdc.compiler.vision.tracker import _Track

    t = _Track(0, "yellow", ConstantVelocityKalman(0.3, 0.3, dt=1 / FPS), min(rows))
    for f, (x, y, partial) in rows.items():
        t.rows[f] = (x, y, 0.0, partial)
        if not partial:
            t.areas.append(area)
            t.row_area[f] = area
    return t


def test_an_object_seen_by_turns_is_one_track_and_two_objects_are_two() -> None:
    from lfdc.compiler.vision.tracker import _rejoin

    # An 8 cm box, whole until a hand comes over it at frame 20; the piece showing beside
    # the hand began a track of its own 4 cm off, and the box's own track took it back
    # (whole) at frame 60. Both tracks span frames 0-99.
    box = {f: (0.30, 0.30, 20 <= f < 60) for f in range(100)}
    piece = {f: (0.34, 0.30, False) for f in range(20, 60)}
    (one,) = _rejoin([_track(box), _track(piece)], TrackingSpec(gate_m=0.06))
    assert sorted(one.rows) == list(range(100))
    assert not any(partial for *_, partial in one.rows.values())  # whole beats partial
    assert one.rows[40][0] == 0.34
    # A second box of the colour, seen whole beside the first at the same time.
    other = {f: (0.34, 0.30, False) for f in range(15, 60)}
    assert len(_rejoin([_track(box), _track(other)], TrackingSpec(gate_m=0.06))) == 2


def test_small_sightings_are_judged_against_the_nearest_ones() -> None:
    from lfdc.compiler.vision.tracker import _flag_small_sightings

    # Uneven light: the outline reads 16 % small in one corner of the table, where the box
    # stands for the first 300 frames, then whole; a sliver at frame 450 is 40 % of it.
    t = _track({f: (0.3, 0.3, False) for f in range(600)})
    for f in range(300):
        t.row_area[f] = 0.84 * 0.0064
    t.row_area[450] = 0.4 * 0.0064
    # A track born of a sliver: the first six sightings grow to whole as a hand the
    # occluder map missed slides off it.
    for f, share in enumerate((0.2, 0.35, 0.5, 0.6, 0.7, 0.8)):
        t.row_area[f] = share * 0.84 * 0.0064
    _flag_small_sightings(t, TrackingSpec(partial_area_ratio=0.85), None)
    assert [f for f, row in t.rows.items() if row[3]] == [0, 1, 2, 3, 4, 5, 450]


def test_seen_in_part_from_the_first_frame_it_stood_where_it_is_first_seen_whole() -> None:
    from lfdc.compiler.vision.tracker import _hold_ends

    n = 30
    x = np.full(n, 0.30)
    x[:6] = np.linspace(0.27, 0.295, 6)  # the filter following the visible part
    y, th = np.zeros(n), np.zeros(n)
    partial = np.zeros(n, bool)
    partial[:6] = True
    valid = ~partial
    _hold_ends(x, y, th, valid, np.zeros(n, bool), partial, lead_in=6)
    assert valid.all() and np.all(x == 0.30)


@pytest.mark.parametrize(("first_seen", "held"), [(2, True), (5, True), (6, False), (12, False)])
def test_first_seen_in_the_lead_in_it_was_there_from_the_start(first_seen: int, held: bool) -> None:
    """Unseen for a few frames, then partial, then whole: within the lead-in (a hand the
    occluder map missed lifting off it) it is held back to frame 0; later it appears."""
    from lfdc.compiler.vision.tracker import _hold_ends

    n = 40
    x = np.full(n, 0.30)
    y, th = np.zeros(n), np.zeros(n)
    partial = np.zeros(n, bool)
    partial[first_seen : first_seen + 4] = True
    valid = np.arange(n) >= first_seen + 4
    _hold_ends(x, y, th, valid, np.zeros(n, bool), partial, lead_in=6)
    assert bool(valid[0]) is held
    assert valid[first_seen + 4 :].all()
