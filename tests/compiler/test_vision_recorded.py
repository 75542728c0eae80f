"""Tracking demos recorded by the simulator (lfdc.runtime), against their truth files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler.tracks import Tracks
from lfdc.compiler.vision import default_profile, track_video

demonstrators = pytest.importorskip("lfdc.sim.demonstrators.record")
groundtruth = pytest.importorskip("lfdc.sim.groundtruth")
scene_mod = pytest.importorskip("lfdc.sim.scene")
from lfdc.sim.generate import generate_scene  # noqa: E402

HEAVY = {
    "seed": 3,
    "noise_sigma": 8.0,
    "blur_sigma_px": 1.0,
    "lighting_gradient": 0.4,
    "tilt_px": 8.0,
}


def _record(demo_video, task: str, effects: dict | None, seed: int = 1) -> tuple[Path, object]:
    fx = scene_mod.EffectsSpec(**effects) if effects else None
    video = demo_video(task, seed, None, fx)
    return video, groundtruth.DemoGroundTruth.load(groundtruth.truth_path_for(video))


def _check(tracks: Tracks, truth, min_tracked: float) -> None:
    assert tracks.frame_count == truth.frame_count
    for r in truth.robots:
        t = tracks.robot(r.id)
        v = t.valid
        assert v.mean() >= min_tracked, f"robot {r.id} tracked in {v.mean():.1%} of frames"
        x, y, th = (np.asarray(a) for a in (r.x, r.y, r.theta))
        pos = np.sqrt(np.mean((t.x[v] - x[v]) ** 2 + (t.y[v] - y[v]) ** 2))
        ang = np.sqrt(np.mean(np.angle(np.exp(1j * (t.theta[v] - th[v]))) ** 2))
        assert pos <= 0.005, f"robot {r.id}: {1000 * pos:.2f} mm"
        assert math.degrees(ang) <= 2.0, f"robot {r.id}: {math.degrees(ang):.2f} deg"
    for o in truth.objects:
        vis = np.asarray(o.visible)
        cands = [t for t in tracks.objects if t.colour == o.colour and t.kind != "zone"]
        assert cands, f"{o.id} ({o.colour} {o.shape}) not tracked"
        t = max(cands, key=lambda c: (c.valid & vis).sum())
        v = t.valid & vis
        assert v.sum() >= min_tracked * vis.sum()
        assert t.shape == o.shape
        err = np.sqrt(
            np.mean((t.x[v] - np.asarray(o.x)[v]) ** 2 + (t.y[v] - np.asarray(o.y)[v]) ** 2)
        )
        assert err <= 0.005, f"{o.id}: {1000 * err:.2f} mm"
    for z in truth.zones:
        (found,) = [t for t in tracks.zones if t.colour == z.colour]
        assert math.hypot(found.x[0] - z.x, found.y[0] - z.y) <= 0.005
        # Sized to its painted outline's outer edge: the zone an object enters.
        assert found.size_m == pytest.approx((z.width_m, z.height_m), abs=0.002)


@pytest.mark.parametrize(
    ("task", "effects", "min_tracked"),
    [
        ("intruder_attack", None, 0.99),
        ("intruder_attack", HEAVY, 0.95),
        ("object_transport", None, 0.99),
        ("object_transport", HEAVY, 0.95),
    ],
    ids=["intruder-clean", "intruder-heavy", "transport-clean", "transport-heavy"],
)
def test_recorded_demo_meets_targets(
    tmp_path: Path, task: str, effects: dict | None, min_tracked: float, demo_video
) -> None:
    video, truth = _record(demo_video, task, effects)
    tracks = track_video(video)
    _check(tracks, truth, min_tracked)
    back = Tracks.load(tracks.save(tmp_path / "t.npz"))
    assert back.frame_count == tracks.frame_count and len(back.objects) == len(tracks.objects)


def test_calibration_file_and_per_frame_homography(tmp_path: Path, demo_video) -> None:
    video, truth = _record(demo_video, "intruder_attack", None)
    h_true = np.linalg.inv(np.asarray(truth.homography_table_to_pixel))
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"homography": (h_true / h_true[2, 2]).tolist()}))
    fixed = default_profile()
    fixed.homography.calibration_file = str(cal)
    _check(track_video(video, fixed), truth, 0.99)
    moving = default_profile()
    moving.homography.mode = "per_frame"
    tracks = track_video(video, moving)
    _check(tracks, truth, 0.99)
    assert tracks.meta["homography_mode"] == "per_frame"


def test_marked_box_heading_is_absolute(tmp_path: Path, demo_video) -> None:
    """object_rotate paints a white dot towards +theta: the box's heading loses its pi/2 ambiguity."""
    # Seed 704: a half turn in 443 frames (seed 1 turns 0.76 rad in 2,153), shared with
    # tests/skills_lib/test_goal_classifier.py.
    video, truth = _record(demo_video, "object_rotate", None, seed=704)
    tracks = track_video(video)
    (o,) = truth.objects
    (t,) = [c for c in tracks.objects if c.colour == o.colour and c.kind == "object"]
    assert t.symmetry_rad == pytest.approx(2 * math.pi)
    v = t.valid
    assert np.ptp(np.unwrap(np.asarray(o.theta))) > 3.0  # it turned past any symmetry
    err = np.angle(np.exp(1j * (t.theta[v] - np.asarray(o.theta)[v])))
    assert math.degrees(float(np.sqrt(np.mean(err**2)))) <= 2.0


@pytest.mark.parametrize("colour", ["orange", "red", "yellow", "blue"])
def test_zone_of_the_table_frames_hue_is_found(colour: str) -> None:
    # The table's brown frame shares orange's hue: its ring encloses every zone, which must
    # still count as an outer boundary.
    from lfdc.compiler.vision.objects import ColourShapeDetector
    from lfdc.sim.camera import OverheadCamera
    from lfdc.sim.world import World

    scene = generate_scene("object_transport", 1)
    zone = scene.zones[0].model_copy(update={"colour": colour})
    scene = scene.model_copy(update={"zones": [zone]})
    cam = OverheadCamera(scene.camera, scene.table)
    frame = cam.render(World(scene).state())
    detector = ColourShapeDetector(default_profile().object_profile())
    zones = [
        d
        for d in detector.detect(frame, np.linalg.inv(cam.homography_table_to_pixel))
        if d.kind == "zone"
    ]
    assert [d.colour for d in zones] == [colour]
    assert math.hypot(zones[0].x - zone.x, zones[0].y - zone.y) <= 0.005


@pytest.mark.parametrize("strong", [False, True], ids=["clean", "strong-effects"])
@pytest.mark.parametrize("shape", ["box", "cylinder", "triangle"])
def test_object_sizes_are_true_for_every_colour(shape: str, strong: bool) -> None:
    # Sizes set contact gaps: a colour threshold cut dim colours (purple, green) 2 mm small
    # on the light table; the half-contrast edge is right for all of them.
    from lfdc.compiler.vision.objects import ColourShapeDetector
    from lfdc.dsl.vocab import PALETTE_BGR
    from lfdc.sim.camera import OverheadCamera
    from lfdc.sim.world import World

    scene = generate_scene("colour_sorting", 2)
    template = scene.objects[0]
    objects = [
        template.model_copy(
            update={
                "id": f"o{k}",
                "colour": colour,
                "shape": shape,
                "size_m": 0.04 + 0.003 * k,
                "x": 0.15 + 0.17 * (k % 4),
                "y": 0.15 + 0.2 * (k // 4),
                "theta": 0.3 * k,
                "marked": False,
            }
        )
        for k, colour in enumerate(sorted(PALETTE_BGR))
    ]
    scene = scene.model_copy(update={"objects": objects, "zones": [], "robots": scene.robots[:1]})
    robot = scene.robots[0].model_copy(update={"x": 0.75, "y": 0.55})
    scene = scene.model_copy(update={"robots": [robot]})
    camera = scene.camera
    if strong:
        camera = camera.model_copy(update={"effects": scene_mod.EffectsSpec.strong(5)})
    cam = OverheadCamera(camera, scene.table)
    frame = cam.render(World(scene).state())
    detector = ColourShapeDetector(default_profile().object_profile())
    found = {
        d.colour: d for d in detector.detect(frame, np.linalg.inv(cam.homography_table_to_pixel))
    }
    errors = {}
    for o in objects:
        d = found[o.colour]
        assert d.shape == shape
        errors[o.colour] = round(1000 * (d.size_m[0] - o.size_m), 2)
    limit = 1.0 if strong else 0.5  # mm; one frame, before the tracker's median
    assert all(abs(e) <= limit for e in errors.values()), errors
