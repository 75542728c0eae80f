"""Tracking scripted footage with exact ground truth: the simulator's camera films poses
given per frame into real mp4v files, decoded back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler.tracks import ObjectTrack, Tracks
from lfdc.compiler.vision import ObjectDetection, default_profile, track_video
from lfdc.compiler.vision.profile import SpecialKind
from lfdc.sim.scene import EffectsSpec
from lfdc.sim.scripted import HEAVY_EFFECTS, ScriptedObject, demo_scene


def _render(tmp: Path, name: str, **kw) -> tuple[Path, object]:
    scene = demo_scene(**kw)
    return scene.write(tmp / f"{name}.mp4"), scene


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> tuple[Tracks, object]:
    path, scene = _render(
        tmp_path_factory.mktemp("clean"),
        "clean",
        n_frames=75,
        n_robots=3,
        effects=EffectsSpec(tilt_px=4.0),
    )
    return track_video(path), scene


@pytest.fixture(scope="module")
def heavy(tmp_path_factory: pytest.TempPathFactory) -> tuple[Tracks, object]:
    path, scene = _render(
        tmp_path_factory.mktemp("heavy"),
        "heavy",
        n_frames=75,
        n_robots=3,
        effects=HEAVY_EFFECTS,
        hand=True,
    )
    return track_video(path), scene


def _robot_errors(tracks: Tracks, scene) -> tuple[float, float, float]:
    """(position RMS m, heading RMS rad, fraction of robot-frames valid)."""
    pos, ang, valid = [], [], []
    for rid, truth in scene.robots.items():
        r = tracks.robot(rid)
        v = r.valid
        pos.append(np.hypot(r.x[v] - truth[v, 0], r.y[v] - truth[v, 1]))
        ang.append(np.angle(np.exp(1j * (r.theta[v] - truth[v, 2]))))
        valid.append(v)
    p, a = np.concatenate(pos), np.concatenate(ang)
    return (
        float(np.sqrt(np.mean(p**2))),
        float(np.sqrt(np.mean(a**2))),
        float(np.mean(np.concatenate(valid))),
    )


def _object_error(tracks: Tracks, scene, colour: str) -> tuple[float, object]:
    truth = next(o for o in scene.objects if o.colour == colour)
    track = next(o for o in tracks.objects if o.colour == colour)
    v = track.valid
    e = np.hypot(track.x[v] - truth.x[v], track.y[v] - truth.y[v])
    return float(np.sqrt(np.mean(e**2))), track


def test_clean_video_meets_accuracy_targets(clean) -> None:
    tracks, scene = clean
    assert tracks.frame_count == 75 and tracks.image_size == (640, 480)
    assert math.isclose(tracks.fps, 30.0, rel_tol=1e-3)
    pos, ang, frac = _robot_errors(tracks, scene)
    assert pos <= 0.005 and math.degrees(ang) <= 2.0 and frac >= 0.99
    assert sorted(r.robot_id for r in tracks.robots) == [0, 1, 2]


@pytest.mark.parametrize(
    ("colour", "shape", "kind"),
    [
        ("yellow", "box", "object"),
        ("blue", "cylinder", "object"),
        ("red", "triangle", "object"),
        ("green", "box", "zone"),
    ],
)
def test_objects_and_zones_classified_and_located(
    clean, colour: str, shape: str, kind: str
) -> None:
    tracks, scene = clean
    matches = [o for o in tracks.objects if o.colour == colour]
    assert len(matches) == 1, f"{colour}: one track expected, got {len(matches)}"
    rms, track = _object_error(tracks, scene, colour)
    assert (track.shape, track.kind) == (shape, kind)
    assert rms <= 0.005
    assert track.valid.mean() >= 0.99


@pytest.mark.parametrize("footage", ["clean", "heavy"])
def test_a_square_box_is_sized_square(footage: str, request) -> None:
    """Its measured sides differ by noise only; split, each face would sit 0.3 mm off."""
    tracks, scene = request.getfixturevalue(footage)
    box = next(o for o in tracks.objects if o.colour == "yellow")
    truth = next(o for o in scene.objects if o.colour == "yellow")
    assert box.size_m[0] == box.size_m[1] == pytest.approx(truth.size_m, abs=0.001)


@pytest.mark.parametrize("footage", ["clean", "heavy"])
def test_zone_is_static_and_sized_to_its_outline(footage: str, request) -> None:
    # Measured to the outer edge of the painted outline, which blur and uneven light do
    # not move (the edge between outline and pale fill they do).
    tracks, _ = request.getfixturevalue(footage)
    (zone,) = tracks.zones
    assert np.all(zone.x == zone.x[0]) and zone.valid.all()
    assert zone.size_m == pytest.approx((0.12, 0.12), abs=0.004)


@pytest.mark.parametrize("footage", ["clean", "heavy"])
def test_pushed_box_heading_follows_truth(footage: str, request) -> None:
    """To a degree, blur and noise included: its edges vote on its angle, not the bounding
    rectangle of its outline, which snaps to the pixel grid (1.2 and 2 degrees RMS here)."""
    tracks, scene = request.getfixturevalue(footage)
    truth = next(o for o in scene.objects if o.colour == "yellow")
    track = next(o for o in tracks.objects if o.colour == "yellow")
    sym = track.symmetry_rad
    assert sym == pytest.approx(math.pi / 2)
    d = (
        np.angle(np.exp(1j * (track.theta - truth.theta) * (2 * math.pi / sym)))
        * sym
        / (2 * math.pi)
    )
    assert math.degrees(float(np.sqrt(np.mean(d**2)))) <= 1.0


def test_heavy_camera_effects_still_tracked(heavy) -> None:
    """Noise, blur, uneven light and a hand-sized occluder sweeping over robots and a box."""
    tracks, scene = heavy
    pos, ang, frac = _robot_errors(tracks, scene)
    assert frac >= 0.95
    assert pos <= 0.005 and math.degrees(ang) <= 2.0
    assert tracks.quality.occluded.any(), "the occluder hid something"
    rms, _ = _object_error(tracks, scene, "yellow")
    assert rms <= 0.005


def test_short_dropout_is_bridged(tmp_path: Path) -> None:
    scene = demo_scene(n_frames=60, n_robots=2)
    scene.hidden = {1: list(range(20, 26))}
    r = track_video(scene.write(tmp_path / "drop.mp4")).robot(1)
    assert not r.observed[20:26].any() and r.valid.all()
    truth = scene.robots[1]
    err = np.hypot(r.x[20:26] - truth[20:26, 0], r.y[20:26] - truth[20:26, 1])
    assert err.max() < 0.01


def test_progress_is_reported(tmp_path: Path) -> None:
    path, _ = _render(tmp_path, "p", n_frames=20, n_robots=1)
    calls: list[tuple[int, int]] = []
    track_video(path, progress=lambda i, n: calls.append((i, n)))
    assert calls[-1][0] == 20 and len(calls) == 20


class _NoObjects:
    """A stand-in for a learned segmenter: the Detector protocol is all the pipeline needs."""

    def detect(
        self, frame_bgr: np.ndarray, pixel_to_table: np.ndarray, *, with_zones: bool = True
    ) -> list[ObjectDetection]:
        return []


def test_detector_is_replaceable(tmp_path: Path) -> None:
    path, _ = _render(tmp_path, "d", n_frames=20, n_robots=1)
    tracks = track_video(path, detector=_NoObjects())
    assert tracks.objects == () and len(tracks.robots) == 1


def test_identities_kept_when_look_alikes_pass(tmp_path: Path) -> None:
    """Two blue cylinders swap sides, passing 6 cm apart: assignment keeps who is who."""
    n = 60
    s = np.linspace(0, 1, n)
    scene = demo_scene(n_frames=n, n_robots=1)
    scene.objects = [
        ScriptedObject("blue", "cylinder", 0.045, 0.3 + 0.3 * s, np.full(n, 0.42), np.zeros(n)),
        ScriptedObject("blue", "cylinder", 0.045, 0.6 - 0.3 * s, np.full(n, 0.48), np.zeros(n)),
    ]
    tracks = track_video(scene.write(tmp_path / "swap.mp4"))
    blue = [o for o in tracks.objects if o.colour == "blue"]
    assert len(blue) == 2
    for truth in scene.objects:
        (mine,) = [o for o in blue if abs(o.y[0] - truth.y[0]) < 0.01]
        assert mine.valid.all()
        assert np.max(np.hypot(mine.x - truth.x, mine.y - truth.y)) < 0.003


def test_default_table_reports_objects_and_zones(clean) -> None:
    tracks, _ = clean
    assert {o.kind for o in tracks.objects} == {"object", "zone"}


def test_profile_row_marks_an_intruder(tmp_path: Path) -> None:
    profile = default_profile()
    table = profile.object_profile()
    table.special = [SpecialKind(colour="red", shape="triangle", kind="intruder")]
    profile.objects = table
    path, _ = _render(tmp_path, "i", n_frames=20, n_robots=1)
    tracks = track_video(path, profile)
    (red,) = [o for o in tracks.objects if o.colour == "red"]
    assert red.kind == "intruder"


def test_robot_over_a_box_corner(tmp_path: Path) -> None:
    """A robot drives across a box's corner: the box stays put, flagged partly hidden."""
    n = 60
    scene = demo_scene(n_frames=n, n_robots=1)
    box = ScriptedObject("yellow", "box", 0.05, np.full(n, 0.4), np.full(n, 0.3), np.full(n, 0.2))
    scene.objects = [box]
    xs = np.linspace(0.3, 0.5, n)
    scene.robots[1] = np.column_stack([xs, np.full(n, 0.27), np.zeros(n)])
    tracks = track_video(scene.write(tmp_path / "corner.mp4"))
    (track,) = [o for o in tracks.objects if o.colour == "yellow"]
    assert track.valid.all() and track.partial.any()
    assert np.max(np.hypot(track.x - 0.4, track.y - 0.3)) < 0.003
    assert tracks.robot(1).valid.mean() >= 0.99


def _zone(colour: str, x: float, y: float, side: float) -> ObjectTrack:
    n = 3
    return ObjectTrack(
        0, "zone", colour, "box", (side, side), math.pi / 2,
        np.full(n, x), np.full(n, y), np.zeros(n), np.ones(n, bool), np.zeros(n, bool), np.ones(n, bool),
    )  # fmt: skip


def test_shape_and_size_ignore_sightings_merged_with_their_zones_outline() -> None:
    from lfdc.compiler.vision.filters import ConstantVelocityKalman
    from lfdc.compiler.vision.tracker import _shape_and_size, _Track

    t = _Track(0, "yellow", ConstantVelocityKalman(0.3, 0.3, dt=1 / 30), 0)
    t.sightings += [(0.30, 0.30, "cylinder", (0.050, 0.050))] * 10  # out in the open
    # Pushed onto its zone's border (zone 0.5..0.64 x): read larger and squarer, 30 times.
    t.sightings += [(0.50, 0.30, "box", (0.056, 0.053))] * 30
    yellow_zone, blue_zone = _zone("yellow", 0.57, 0.30, 0.14), _zone("blue", 0.57, 0.30, 0.14)
    spec = default_profile().tracking
    assert _shape_and_size(t, (yellow_zone,), spec) == ("cylinder", (0.05, 0.05))
    assert _shape_and_size(t, (blue_zone,), spec) == (
        "box",
        (0.056, 0.053),
    )  # other colour: all count
    assert _shape_and_size(t, (), spec) == ("box", (0.056, 0.053))
